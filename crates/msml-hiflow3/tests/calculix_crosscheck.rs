//! Cross-check of our P1 solver against CalculiX (`ccx`, C3D4) on static problems: nodal displacements must agree
//! to 1e-6 relative. CI installs `calculix-ccx`; without it these tests fail with a message saying so.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use msml_fem::{FemMesh, Material, NodeConstraint, PointForce, PointTarget, Problem, RunOptions, TimeProfile};
use msml_hiflow3::calculix::{read_dat_displacements, CcxDeck};

fn run_ccx(dir: &Path, deck: &CcxDeck) -> BTreeMap<usize, [f64; 3]> {
    std::fs::write(dir.join("job.inp"), deck.to_inp()).unwrap();
    let out = Command::new("ccx")
        .arg("-i")
        .arg("job")
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "2")
        .output()
        .expect("CalculiX `ccx` must be on PATH (Debian package calculix-ccx; .ci/run installs it)");
    assert!(out.status.success(), "ccx failed: {}", String::from_utf8_lossy(&out.stdout));
    let dat = std::fs::read_to_string(dir.join("job.dat")).expect("ccx wrote job.dat");
    read_dat_displacements(&dat).unwrap()
}

fn compare(ours: &[[f64; 3]], theirs: &BTreeMap<usize, [f64; 3]>) -> f64 {
    assert_eq!(ours.len(), theirs.len());
    let scale = ours.iter().flat_map(|u| u.iter()).fold(0.0f64, |a, &x| a.max(x.abs()));
    assert!(scale > 0.0);
    let mut worst = 0.0f64;
    for (i, u) in ours.iter().enumerate() {
        let v = theirs[&i];
        for k in 0..3 {
            worst = worst.max((u[k] - v[k]).abs() / scale);
        }
    }
    worst
}

#[test]
fn cantilever_p1_matches_calculix_c3d4() {
    let g = msml_fem::generate::box_mesh([12, 2, 3], [12.0, 2.0, 3.0]);
    let (e, nu) = (3.0e4, 0.3);
    let mesh = FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap();
    let mut problem = Problem::new(mesh, Material::from_young_poisson(e, nu, 1e-6));
    let mut deck = CcxDeck { nodes: g.nodes.clone(), young: e, poisson: nu, density: 1e-6, ..Default::default() };
    deck.elements = g.tets.iter().map(|t| t.to_vec()).collect();
    let tip: Vec<usize> = (0..g.nodes.len()).filter(|&i| (g.nodes[i][0] - 12.0).abs() < 1e-12).collect();
    for (i, p) in g.nodes.iter().enumerate() {
        if p[0] == 0.0 {
            problem.constraints.push(NodeConstraint::fixed(i));
            deck.displacements.insert(i, [0.0; 3]);
        }
    }
    let f = [0.0, 0.3, -1.0];
    for &i in &tip {
        problem.point_forces.push(PointForce {
            target: PointTarget::Node(i),
            force: f,
            profile: TimeProfile::constant(1.0),
        });
        deck.forces.insert(i, f);
    }
    let ours = msml_fem::solve_static(&problem, 1.0, &RunOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let theirs = run_ccx(dir.path(), &deck);
    let err = compare(&ours, &theirs);
    assert!(err <= 1e-6, "relative difference {err:e}");
    // And it is a real bending problem: the tip deflects along −z the most.
    let tip_w = tip.iter().map(|&i| ours[i][2]).fold(0.0, f64::min);
    assert!(tip_w < -1e-3, "{tip_w}");
}

#[test]
fn p0067_cgal_mesh_under_ring_displacements_matches_calculix() {
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/msml-reference/");
    let tm = msml_geom::io::read_tet_mesh(&Path::new(base).join("mvVolumeMesh3D_CGAL.vtk")).unwrap();
    assert_eq!((tm.points.len(), tm.tets.len()), (22_142, 69_168));
    let bc = msml_hiflow3::bcdata::BcData::read(&Path::new(base).join("bcdata.xml")).unwrap();
    let nodes: Vec<[f64; 3]> = tm.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let tets: Vec<[usize; 4]> = tm.tets.iter().map(|t| t.map(|i| i as usize)).collect();
    let mesh = FemMesh::new_p1(&nodes, &tets, &[]).unwrap();
    assert_eq!(mesh.reoriented_tets(), 0);
    let (sutures, _) = msml_hiflow3::solve::suture_nodes(&mesh, &bc.displaced);
    assert!(sutures.len() >= 30, "{}", sutures.len());
    let (e, nu) = (2350.0, 0.488);
    let mut problem = Problem::new(mesh, Material::from_young_poisson(e, nu, 1.0));
    let mut deck = CcxDeck { nodes: nodes.clone(), young: e, poisson: nu, density: 1.0, ..Default::default() };
    deck.elements = tets.iter().map(|t| t.to_vec()).collect();
    for &(n, d) in &sutures {
        problem.constraints.push(NodeConstraint::ramped(n, d));
        deck.displacements.insert(n, d);
    }
    // t = 1 s: the end of the ramp, i.e. the full ring displacements.
    let ours = msml_fem::solve_static(&problem, 1.0, &RunOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let theirs = run_ccx(dir.path(), &deck);
    let err = compare(&ours, &theirs);
    assert!(err <= 1e-6, "relative difference {err:e}");
    let max = ours.iter().map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()).fold(0.0, f64::max);
    assert!(max > 10.0 && max < 13.0, "largest displacement {max} mm (ring sutures reach 11.6 mm)");
}
