//! Registered operators: `vonMisesStressComputation_mvrPostProcessingAnalytics` (original name and ports) and
//! `RenderValve`.

use std::path::{Path, PathBuf};

use msml_core::stream::SeriesWriter;
use msml_core::{Operator, OperatorError, TaskContext, Value};
use msml_geom::io::read_grid;
use msml_geom::series::{SeriesIndex, SeriesStep};
use msml_geom::V3;

use crate::picture::{boundary_faces, plot_panels, render_valve, standard_views, Curve, DrawMesh, Panel, ValvePicture};
use crate::process::{deformed_with_stress, displacement_of, percentile};
use crate::stress::Lame;

/// Von Mises post-processing of a simulation's result series, step by step as the files appear.
#[derive(Default)]
pub struct VonMisesStressComputation;

msml_core::register_operator!(
    "vonMisesStressComputation_mvrPostProcessingAnalytics",
    "1.0.0",
    VonMisesStressComputation,
    &["path_to_sim_results"]
);

/// The material: explicit parameters win; otherwise the producer's `series.json` sidecar.
fn material(ctx: &TaskContext<'_>, index: Option<&Path>) -> Result<Lame, OperatorError> {
    let l = ctx.param("matParam_Lambda").map(|_| ctx.param_f64("matParam_Lambda")).transpose()?;
    let m = ctx.param("matParam_Mu").map(|_| ctx.param_f64("matParam_Mu")).transpose()?;
    if let (Some(lambda), Some(mu)) = (l, m) {
        return Ok(Lame { lambda, mu });
    }
    if let Some(idx) = index {
        let side = SeriesIndex::sidecar_path(idx);
        if side.exists() {
            let s = SeriesIndex::read(&side).map_err(|e| OperatorError::file(&side, e))?;
            if let Some(mat) = s.material {
                return Ok(Lame { lambda: l.unwrap_or(mat.lambda_kpa), mu: m.unwrap_or(mat.mu_kpa) });
            }
        }
    }
    Err(OperatorError::domain(
        "E406",
        "no material for the stress: set matParam_Lambda and matParam_Mu [kPa], or post-process a series written by \
         the msml solver (its .series.json sidecar carries λ and μ)",
    ))
}

/// Step number from a HiFlow3-style name (`…Tstep.0045.vtu`, `step_0045.vtu`), else the position.
fn step_number(path: &Path, position: usize) -> u32 {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let digits: String = stem.chars().rev().take_while(|c| c.is_ascii_digit()).collect::<Vec<_>>().into_iter().rev().collect();
    digits.parse().unwrap_or(position as u32)
}

impl Operator for VonMisesStressComputation {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let input = ctx.input("path_to_sim_results")?.clone();
        let index: Option<PathBuf> = match &input {
            Value::File(p) if p.extension().is_some_and(|e| e == "pvd") => Some(p.clone()),
            _ => None,
        };
        let producer_meta = index.as_deref().map(SeriesIndex::sidecar_path).filter(|p| p.exists());
        let lame = material(ctx, index.as_deref())?;
        ctx.info(&format!("material λ = {} kPa, μ = {} kPa", lame.lambda, lame.mu));

        let out_pvd = ctx
            .final_output_path("stressSeries")
            .map(Path::to_path_buf)
            .ok_or_else(|| OperatorError::Input { port: "stressSeries".into(), message: "no target path".into() })?;
        let stem = out_pvd.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "stress".into());
        ctx.announce_stream("stressSeries", Value::File(out_pvd.clone()));
        let mut writer = SeriesWriter::create(&out_pvd)?;
        let mut meta = SeriesIndex { material: Some(msml_geom::series::SeriesMaterial { lambda_kpa: lame.lambda, mu_kpa: lame.mu }), ..Default::default() };
        let mut last: Option<msml_geom::UnstructuredGrid> = None;
        let mut watcher = ctx.watch_series("path_to_sim_results")?;
        let mut position = 0usize;
        while let Some(step_file) = watcher.next_step()? {
            ctx.check_cancelled()?;
            let grid = read_grid(&step_file).map_err(|e| OperatorError::file(&step_file, e))?;
            let name = step_file.display().to_string();
            let u = displacement_of(&grid).ok_or_else(|| {
                OperatorError::domain("E405", format!("{name}: no displacement: expected point arrays u0, u1, u2 or `displacement`"))
            })?;
            let (out, stats) = deformed_with_stress(&grid, &u, lame, &name).map_err(|e| OperatorError::domain("E402", e.to_string()))?;
            let ts = step_number(&step_file, position);
            // Time and contact figures from the producer's sidecar, when it lists this file.
            let producer = producer_meta.as_deref().and_then(|p| SeriesIndex::read(p).ok());
            let file_name = step_file.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let src_step = producer.as_ref().and_then(|m| m.steps.iter().find(|s| s.file.ends_with(&file_name)).cloned());
            let time = src_step.as_ref().map(|s| s.time).unwrap_or(position as f64);
            let rel = format!("{stem}_steps/step_{ts:04}.vtu");
            writer.add_step(time, &rel, |tmp| {
                msml_geom::io::write_grid(tmp, &out, &msml_geom::io::WriteOptions::default()).map_err(|e| OperatorError::file(tmp, e))
            })?;
            meta.steps.push(SeriesStep {
                step: ts,
                time,
                file: rel,
                contact_area_mm2: src_step.as_ref().and_then(|s| s.contact_area_mm2),
                max_displacement_mm: Some(stats.max_displacement_mm),
                solver_iterations: src_step.as_ref().and_then(|s| s.solver_iterations),
                max_von_mises_kpa: Some(stats.max_von_mises_kpa),
                p95_von_mises_kpa: Some(stats.p95_von_mises_kpa),
                leaflets: stats.leaflets.clone(),
            });
            meta.write_sidecar(&out_pvd).map_err(|e| OperatorError::file(&out_pvd, e))?;
            ctx.info(&format!(
                "step {ts}: max von Mises {:.3} kPa, p95 {:.3} kPa, max |u| {:.3} mm",
                stats.max_von_mises_kpa, stats.p95_von_mises_kpa, stats.max_displacement_mm
            ));
            last = Some(out);
            position += 1;
        }
        let last = last.ok_or_else(|| OperatorError::domain("E407", "the result series holds no step"))?;
        meta.complete = true;
        meta.write_sidecar(&out_pvd).map_err(|e| OperatorError::file(&out_pvd, e))?;
        let files = writer.finish()?;
        let final_vtu = ctx.output_path("mvMeshDeformedWithVonMisesStressData")?;
        msml_geom::io::write_grid(&final_vtu, &last, &msml_geom::io::WriteOptions::default())
            .map_err(|e| OperatorError::file(&final_vtu, e))?;
        ctx.set_output("stressSeries", Value::File(out_pvd));
        ctx.info(&format!("{} steps post-processed", files.len()));
        Ok(())
    }
}

/// Pictures of the deformed valve coloured by von Mises stress, and a plot of coaptation area and peak stress.
#[derive(Default)]
pub struct RenderValve;

msml_core::register_operator!("RenderValve", "1.0.0", RenderValve);

/// Everything needed to draw one step.
struct StepDrawing {
    deformed: DrawMesh,
    undeformed: DrawMesh,
    von_mises: Vec<f64>,
    anterior_direction: Option<V3>,
}

fn load_step(path: &Path) -> Result<StepDrawing, OperatorError> {
    let grid = read_grid(path).map_err(|e| OperatorError::file(path, e))?;
    let u = displacement_of(&grid).ok_or_else(|| OperatorError::domain("E405", format!("{}: no displacement arrays", path.display())))?;
    let vm = grid
        .point_data
        .get("vonMises")
        .map(|a| a.values.to_f64_vec())
        .ok_or_else(|| OperatorError::domain("E408", format!("{}: no `vonMises` point array (run the von Mises post-processing first)", path.display())))?;
    let mut tets = Vec::new();
    for c in 0..grid.num_cells() {
        let cell = grid.cell(c);
        if matches!(grid.kinds[c], msml_geom::CellKind::Tetra | msml_geom::CellKind::QuadraticTetra) {
            tets.push([cell[0], cell[1], cell[2], cell[3]]);
        }
    }
    let faces = boundary_faces(&tets);
    let undeformed_pts: Vec<_> = grid.points.iter().zip(&u).map(|(p, d)| p - d).collect();
    let anterior_direction = grid.point_data.get("LeafletId").and_then(|lid| {
        let (mut a, mut na, mut all) = (V3::zeros(), 0.0, V3::zeros());
        for (i, p) in undeformed_pts.iter().enumerate() {
            all += p.coords;
            if lid.values.get_i64(i) == 17 {
                a += p.coords;
                na += 1.0;
            }
        }
        (na > 0.0).then(|| a / na - all / undeformed_pts.len() as f64)
    });
    Ok(StepDrawing {
        deformed: DrawMesh { points: grid.points.clone(), triangles: faces.clone() },
        undeformed: DrawMesh { points: undeformed_pts, triangles: faces },
        von_mises: vm,
        anterior_direction,
    })
}

impl Operator for RenderValve {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let index = ctx.input_path("stressSeries")?.to_path_buf();
        let meta_path = SeriesIndex::sidecar_path(&index);
        let meta = SeriesIndex::read(&meta_path).map_err(|e| OperatorError::file(&meta_path, e))?;
        if meta.steps.is_empty() {
            return Err(OperatorError::domain("E407", format!("{}: the series holds no step", index.display())));
        }
        let width = ctx.param_i64_or("width", 1000)?.clamp(200, 4000) as usize;
        let height = ctx.param_i64_or("height", 720)?.clamp(150, 4000) as usize;
        let axis = match ctx.param("valveAxis") {
            Some(_) => {
                let a = ctx.param_list_f64("valveAxis")?;
                if a.len() != 3 || V3::new(a[0], a[1], a[2]).norm() == 0.0 {
                    return Err(OperatorError::param("valveAxis", "expects three numbers, not all zero"));
                }
                V3::new(a[0], a[1], a[2])
            }
            None => V3::z(),
        };
        let wanted: Vec<i64> = match ctx.param("steps") {
            Some(Value::ListI(v)) => v.clone(),
            Some(Value::Int(i)) => vec![*i],
            Some(_) => return Err(OperatorError::param("steps", "expects a list of step indices (negative counts from the end)")),
            None => vec![-1],
        };
        let n = meta.steps.len() as i64;
        let mut chosen = Vec::new();
        for w in wanted {
            let pos = if w < 0 { n + w } else { meta.steps.iter().position(|s| s.step as i64 == w).map(|p| p as i64).unwrap_or(-1) };
            if pos < 0 || pos >= n {
                return Err(OperatorError::param("steps", format!("step {w} is not in the series (steps {}..{})", meta.steps[0].step, meta.steps[n as usize - 1].step)));
            }
            if !chosen.contains(&(pos as usize)) {
                chosen.push(pos as usize);
            }
        }
        let dir = index.parent().unwrap_or(Path::new("")).to_path_buf();
        let task = ctx.task_id().to_string();
        let mut last_pngs: Vec<PathBuf> = Vec::new();
        for &pos in &chosen {
            let s = &meta.steps[pos];
            let d = load_step(&dir.join(&s.file))?;
            // Colour range: 0 … 99th percentile, so a single suture-point spike does not wash out the leaflets.
            let hi = percentile(&d.von_mises, 0.99).max(1e-12);
            let views = standard_views(axis, d.anterior_direction.unwrap_or(V3::y()));
            last_pngs.clear();
            for v in &views {
                let pic = ValvePicture {
                    deformed: &d.deformed,
                    scalars: &d.von_mises,
                    undeformed: &d.undeformed,
                    range: (0.0, hi),
                    title: format!("von Mises stress, step {} (t = {:.2} s)", s.step, s.time),
                    bar_label: "von Mises [kPa] (0-p99)".into(),
                };
                let canvas = render_valve(&pic, v, width, height);
                let name = format!("{task}_step{:04}_{}.png", s.step, v.name);
                let staged = ctx.side_file(&name)?;
                canvas.save_png(&staged).map_err(|e| OperatorError::file(&staged, e))?;
                last_pngs.push(ctx.out_dir().join(&name));
            }
        }
        // Time plot of coaptation area and peak stress.
        let area: Vec<(f64, f64)> = meta.steps.iter().filter_map(|s| s.contact_area_mm2.map(|a| (s.time, a))).collect();
        let peak: Vec<(f64, f64)> = meta.steps.iter().filter_map(|s| s.max_von_mises_kpa.map(|v| (s.time, v))).collect();
        let p95: Vec<(f64, f64)> = meta.steps.iter().filter_map(|s| s.p95_von_mises_kpa.map(|v| (s.time, v))).collect();
        let mut panels = vec![Panel {
            y_label: "von Mises [kPa]",
            curves: vec![
                Curve { label: "max", colour: [200, 30, 30], points: &peak },
                Curve { label: "95th percentile", colour: [240, 150, 20], points: &p95 },
            ],
        }];
        if !area.is_empty() {
            panels.insert(0, Panel { y_label: "coaptation area [mm2]", curves: vec![Curve { label: "contact", colour: [30, 90, 200], points: &area }] });
        }
        let plot = plot_panels("Coaptation and peak stress over time", "time [s]", &panels, width, height);
        let plot_staged = ctx.output_path("timePlot")?;
        plot.save_png(&plot_staged).map_err(|e| OperatorError::file(&plot_staged, e))?;
        let atrial = ctx.output_path("atrialView")?;
        let side = ctx.output_path("sideView")?;
        // The ports carry the last chosen step's pictures.
        std::fs::copy(stage_of(ctx, &last_pngs[0])?, &atrial).map_err(|e| OperatorError::file(&atrial, e))?;
        std::fs::copy(stage_of(ctx, &last_pngs[1])?, &side).map_err(|e| OperatorError::file(&side, e))?;
        Ok(())
    }
}

/// The staged (not yet renamed) twin of a side file written in this task.
fn stage_of(_ctx: &TaskContext<'_>, fin: &Path) -> Result<PathBuf, OperatorError> {
    Ok(msml_core::operator::stage_path(fin))
}
