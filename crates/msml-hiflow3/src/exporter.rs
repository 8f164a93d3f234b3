//! The `hiflow3` exporter (alias `mitral`, the MVR dialect): scene + environment → HiFlow3 scene XML, BC data XML
//! per step and the mesh reference; then, unless `numParallelProcessesOnCPU="0"` (prepare only; `msml run --solve`
//! lifts it through [`msml_core::scene::SolverSettings::request_solve`]), the in-process solver
//! ([`crate::solve`]) whose result series becomes the value of every scene output id (streamed while it is being
//! written).
//!
//! Environment extensions: any solver attribute `hf3_<Key>` sets the scene key `<Key>` (e.g.
//! `hf3_ChordaePullStrength="60"`, `hf3_NeumannMaterial1Pressure="5"`, `hf3_SolverName="Direct"`);
//! `hf3_chanceOfContactBoolean="1"` is the original's switch for contact and the `mvGeometryConstraint` values.

use std::path::{Path, PathBuf};

use msml_core::exporter::{ExportContext, Exporter, ExporterRegistration, FeatureSet};
use msml_core::{codes, OperatorError, Value};
use msml_mech::{Constraint, Contact, Load, Material, MechModel, MechObject};

use crate::bcdata::BcData;
use crate::scene::Hf3Scene;
use crate::solve::{series_index_path, solve, SolveHooks};

/// The HiFlow3 exporter.
#[derive(Default)]
pub struct Hiflow3Exporter;

/// What the exporter supports, as data for `msml check --exporter hiflow3`.
pub fn hiflow3_features() -> FeatureSet {
    FeatureSet {
        element_tags: &[
            "linearElasticMaterial",
            "mass",
            "materialID",
            "fixedConstraint",
            "displacementConstraint",
            "displacedPointsConstraint",
            "pointwiseForceConstraint",
            "surfacePressure",
            "mvGeometryConstraint",
            "displacement",
        ],
        linear_solvers: &["iterativeCG", "direct"],
        preconditioners: &["NOPRECOND", "JACOBI", "SGAUSS_SEIDEL"],
        processing_units: &["CPU"],
        time_integrations: &["Newmark"],
        structural: &["sets_nodes", "sets_elements", "sets_surfaces"],
    }
}

msml_core::inventory::submit! {
    ExporterRegistration {
        name: "hiflow3",
        aliases: &["mitral", "HiFlow3"],
        // 1.1: f32-preconditioned PCG under contact, loose trial solves (same tolerance, other iterates).
        version: "1.1.0",
        description: "HiFlow3 scene + BC data + .inp mesh; runs the msml elasticity solver in-process",
        features: hiflow3_features,
        make: || Box::new(Hiflow3Exporter),
        // The MVR chain this tool exists for: `msml run FILE` without `--exporter` writes HiFlow3.
        default: true,
        extension_prefix: Some("hf3_"),
    }
}

fn unsupported(item_tag: &str, loc: &msml_mech::Loc, what: &str) -> OperatorError {
    OperatorError::domain(codes::E535, format!("{loc}: <{item_tag}> is not {what} the HiFlow3 exporter writes"))
}

/// BC data of one step from the typed constraint groups for that step, in file order.
fn bc_for_step(
    obj: &MechObject,
    step: &str,
    node_coords: &dyn Fn(&[usize]) -> Result<Vec<[f64; 3]>, OperatorError>,
) -> Result<(BcData, Option<([f64; 3], f64)>), OperatorError> {
    let mut bc = BcData::default();
    let mut geometry = None;
    for g in obj.groups_for(step) {
        for c in &g.constraints {
            match &c.value {
                Constraint::DisplacedPoints { points, values } => {
                    bc.displaced.extend(points.iter().copied().zip(values.iter().copied()))
                }
                Constraint::Displacement { nodes, values } => {
                    bc.displaced.extend(node_coords(nodes)?.into_iter().zip(values.iter().copied()))
                }
                Constraint::Fixed { nodes } => bc.fixed.extend(node_coords(nodes)?.into_iter().map(|p| (p, [0.0; 3]))),
            }
        }
        for l in &g.loads {
            match &l.value {
                Load::PointForces { points, vectors } => {
                    bc.forces.extend(points.iter().copied().zip(vectors.iter().copied()))
                }
                // The MVR pressure acts through the facet materials 17/18/20; a placeholder `surfacePressure`
                // (pressure 0) carries nothing. A non-zero one cannot be expressed in the HiFlow3 scene.
                Load::SurfacePressure { pressure, .. } => {
                    if pressure.iter().any(|&x| x != 0.0) {
                        return Err(OperatorError::domain(
                            codes::E534,
                            format!(
                                "{}:{}: <surfacePressure> with a non-zero pressure is not supported by the HiFlow3 exporter: \
                                 pressure acts on the facet materials (NeumannMaterial*, set them with hf3_NeumannMaterial1Pressure …)",
                                l.loc.file.display(),
                                l.loc.line
                            ),
                        ));
                    }
                }
                Load::NodalForce { .. } => return Err(unsupported(&l.tag, &l.loc, "a load")),
            }
        }
        for c in &g.contacts {
            match &c.value {
                Contact::MvGeometry { center, radius } => geometry = Some((*center, *radius)),
            }
        }
        if let Some(c) = g.cables.first() {
            return Err(unsupported(&c.tag, &c.loc, "a spring"));
        }
    }
    Ok((bc, geometry))
}

/// Relative path from `base` to `target` when `target` lies inside `base`.
fn relative_inside(base: &Path, target: &Path) -> Option<PathBuf> {
    target.strip_prefix(base).ok().map(Path::to_path_buf)
}

impl Exporter for Hiflow3Exporter {
    fn export(&self, ctx: &mut ExportContext<'_>) -> Result<(), OperatorError> {
        let model = MechModel::from_scene(ctx.scene, ctx.environment)?;
        let obj = match model.objects.as_slice() {
            [o] => o,
            [] => return Err(OperatorError::domain(codes::E536, "the scene has no object to export")),
            _ => {
                return Err(OperatorError::domain(
                    codes::E536,
                    "the HiFlow3 exporter writes one scene object; this scene has several",
                ))
            }
        };
        let step = model
            .steps
            .first()
            .ok_or_else(|| OperatorError::domain(codes::E537, "the environment has no simulation step"))?;
        let out_dir = ctx.task.out_dir().to_path_buf();
        let mesh_file = obj.mesh.file.clone();
        let mut hf = Hf3Scene::default();
        let mut mesh_rel = relative_inside(&out_dir, &mesh_file);
        if mesh_rel.is_none() {
            // A mesh outside the output folder is copied in, so the scene stays self-contained.
            let ext = mesh_file.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_else(|| "inp".into());
            let name = format!("{}_{}_mesh.{ext}", ctx.namebase, obj.id);
            let staged = ctx.task.side_file(&name)?;
            std::fs::copy(&mesh_file, &staged).map_err(|e| OperatorError::file(&mesh_file, e))?;
            mesh_rel = Some(PathBuf::from(&name));
        }
        let mesh_rel = mesh_rel.expect("set above");
        // The solver reads the mesh before the staged copy is renamed: keep its readable path separately.
        let mesh_for_solver = if mesh_file.starts_with(&out_dir) {
            mesh_file.clone()
        } else {
            msml_core::operator::stage_path(&out_dir.join(&mesh_rel))
        };
        hf.mesh_filename = mesh_rel.to_string_lossy().replace('\\', "/");

        // Material: the first region's law, which must be the linear one (HiFlow3's elasticity).
        let region = &obj.regions[0];
        let Material::LinearElastic { .. } = region.material else {
            return Err(OperatorError::domain(
                codes::E539,
                format!(
                    "{}: region `{}`: the HiFlow3 exporter writes a <linearElasticMaterial> only",
                    region.loc, region.id
                ),
            ));
        };
        if let Some(rho) = region.density {
            hf.density = rho;
        }
        (hf.lambda, hf.mu) = region.material.lame();

        // Environment.
        let s = &model.solver;
        hf.solver_name = match s.linear_solver.as_str() {
            "iterativeCG" => "CG".into(),
            "direct" => "Direct".into(),
            other => {
                return Err(OperatorError::domain(
                    codes::E541,
                    format!("linearSolver `{other}` is not available (use CG or direct)"),
                ))
            }
        };
        hf.preconditioner_name = s.preconditioner.clone();
        hf.platform = s.processing_unit.clone();
        hf.rayleigh_alpha = s.rayleigh_mass;
        hf.rayleigh_beta = s.rayleigh_stiffness;
        hf.delta_t = step.dt;
        hf.max_time_step_its = step.iterations;
        hf.vis_per_x_ts = step.output_every.max(1);
        hf.num_para_proc_cpu = s.num_parallel_processes.unwrap_or(1);
        // MVR template constants (hiflow3-formats.md §1).
        hf.calc_volume_switch = true;
        hf.pressure_start_time = 2.0;
        hf.pressure_end_time = 20.0;
        hf.chordae_pull_strength = s.chordae_pull_strength;
        hf.output_path_and_prefix = "SimResults/hf3_elastsim_".into();
        let contact_switch = s.extensions.get("hf3_chanceOfContactBoolean").map(|v| v.trim() == "1").unwrap_or(false);
        hf.chance_of_contact = contact_switch;

        // Node coordinates for index-based constraints (the mesh is read only when one needs them).
        let grid = std::cell::OnceCell::new();
        let node_coords = |idx: &[usize]| -> Result<Vec<[f64; 3]>, OperatorError> {
            let g = match grid.get() {
                Some(g) => g,
                None => {
                    let g = msml_geom::io::read_grid(&mesh_file).map_err(|e| OperatorError::file(&mesh_file, e))?;
                    obj.check_ranges(g.points.len(), usize::MAX)?;
                    let _ = grid.set(g);
                    grid.get().expect("just set")
                }
            };
            Ok(idx.iter().map(|&i| [g.points[i].x, g.points[i].y, g.points[i].z]).collect())
        };
        let mut first_bc = None;
        for (k, st) in model.steps.iter().enumerate() {
            let (bc, geometry) = bc_for_step(obj, &st.name, &node_coords)?;
            if k == 0 {
                if let (true, Some((center, radius))) = (contact_switch, geometry) {
                    hf.upper_mv_center_point = Some(center);
                    hf.av_annulus_ring_radius = Some(radius);
                }
                let name = format!("{}_{}_{}.bc.xml", ctx.namebase, obj.id, st.name);
                hf.bc_data_filename = name.clone();
                first_bc = Some(bc.clone());
            }
            let name = format!("{}_{}_{}.bc.xml", ctx.namebase, obj.id, st.name);
            let staged = ctx.task.side_file(&name)?;
            std::fs::write(&staged, bc.to_xml()).map_err(|e| OperatorError::file(&staged, e))?;
        }
        for (k, v) in &s.extensions {
            if let Some(key) = k.strip_prefix("hf3_") {
                if key == "chanceOfContactBoolean" {
                    continue;
                }
                hf.set_key(key, v)
                    .map_err(|m| OperatorError::domain(codes::E544, format!("environment attribute `{k}`: {m}")))?;
            }
        }
        let scene_name = format!("{}_{}_hf3.xml", ctx.namebase, obj.id);
        let staged = ctx.task.side_file(&scene_name)?;
        std::fs::write(&staged, hf.to_xml()).map_err(|e| OperatorError::file(&staged, e))?;

        let prepare_only = s.prepare_only();
        let index = series_index_path(&hf, &out_dir)?;
        let output_ids: Vec<String> = obj.outputs.iter().map(|o| o.id.clone()).collect();
        if prepare_only {
            let script = ctx.task.side_file("Hf3Esim_Command_for_Exec.sh")?;
            std::fs::write(&script, format!("#!/bin/sh\n# Run the prepared simulation (written by msml; numParallelProcessesOnCPU=0; `msml run --solve` runs it in-process).\ncd \"$(dirname \"$0\")\" && msml solve {scene_name}\n"))
                .map_err(|e| OperatorError::file(&script, e))?;
            ctx.task.info(&format!("prepared {scene_name} (numParallelProcessesOnCPU=0: not running the solver)"));
            for id in output_ids {
                ctx.task.set_output(&id, Value::Series(Vec::new()));
            }
            return Ok(());
        }
        // Announce only once everything a consumer needs is on disk: the (empty) index and its sidecar with the
        // material, which the post-processor reads first.
        let early = msml_geom::series::SeriesIndex {
            material: Some(msml_geom::series::SeriesMaterial { lambda_kpa: hf.lambda, mu_kpa: hf.mu }),
            ..Default::default()
        };
        drop(msml_core::stream::SeriesWriter::create(&index)?);
        early.write_sidecar(&index).map_err(|e| OperatorError::file(&index, e))?;
        for id in &output_ids {
            ctx.task.announce_stream(id, Value::File(index.clone()));
        }
        let mut solve_scene = hf.clone();
        solve_scene.mesh_filename =
            mesh_for_solver.strip_prefix(&out_dir).map(|p| p.to_string_lossy().into_owned()).unwrap_or_default();
        let bc = first_bc.unwrap_or_default();
        let task = &ctx.task;
        let total = hf.max_time_step_its.max(1) as f64;
        let mut progress = |done: usize, _n: usize| task.progress(done as f64 / total);
        let mut log = |m: &str| task.info(m);
        let cancelled = || task.cancelled();
        let mut hooks = SolveHooks { progress: &mut progress, log: &mut log, cancelled: &cancelled };
        let outcome = solve(&solve_scene, &bc, &out_dir, &mut hooks)?;
        ctx.task.info(&format!(
            "solved {} steps in {:.1} s ({} factorisations, {} linear iterations); {} result files",
            outcome.steps,
            outcome.seconds,
            outcome.factorisations,
            outcome.linear_iterations,
            outcome.files.len()
        ));
        for id in output_ids {
            ctx.task.set_output(&id, Value::File(outcome.index.clone()));
        }
        Ok(())
    }
}
