//! Tet meshes of analytic shapes (sphere, torus, 0.5 mm thick spherical-cap shell) checked against exact
//! volumes and areas, validity, quality and determinism across thread counts.

mod tetmesh_support;

use msml_geom::io::{write_tet_mesh, WriteOptions};
use msml_meshing::tetmesh::quality::min_dihedral_deg;
use msml_meshing::tetmesh::{mesh_volume, MeshingParams};
use tetmesh_support::{cap_shell, mesh_facts, sphere, torus, Shape};

fn check_shape(name: &str, shape: &Shape, params: &MeshingParams) -> msml_meshing::tetmesh::MeshQualityReport {
    let (mesh, report) = mesh_volume(&shape.surface, params).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!("{name}:\n{report}");
    let facts = mesh_facts(&mesh);
    assert!(facts.min_signed_volume > 0.0, "{name}: a tet is not positive ({})", facts.min_signed_volume);
    assert!(facts.closed_oriented, "{name}: boundary is not a closed oriented 2-manifold");
    assert_eq!(facts.boundary_faces, report.boundary_faces);
    let dv = (facts.volume - shape.exact_volume) / shape.exact_volume;
    let da = (facts.area - shape.exact_area) / shape.exact_area;
    assert!(dv.abs() < 0.03, "{name}: volume {} vs exact {} ({:+.2}%)", facts.volume, shape.exact_volume, 100.0 * dv);
    assert!(da.abs() < 0.05, "{name}: area {} vs exact {} ({:+.2}%)", facts.area, shape.exact_area, 100.0 * da);
    assert!((report.volume - facts.volume).abs() < 1e-9 * facts.volume);
    let min_dihedral = mesh
        .tets
        .iter()
        .map(|t| {
            min_dihedral_deg(&t.map(|v| {
                let p = mesh.points[v as usize];
                [p.x, p.y, p.z]
            }))
        })
        .fold(f64::INFINITY, f64::min);
    assert!(min_dihedral >= 5.0, "{name}: min dihedral {min_dihedral}");
    assert!((min_dihedral - report.min_dihedral_deg).abs() < 1e-9);
    assert!(
        report.hausdorff_to_input <= params.facet_distance,
        "{name}: Hausdorff {} > facetDistance {}",
        report.hausdorff_to_input,
        params.facet_distance
    );
    assert_eq!(report.components, 1);
    assert!(report.all_positive && report.boundary_closed_manifold);
    let materials = mesh.cell_data.get("Materials").expect("Materials array");
    assert_eq!(materials.values.to_i64_vec(), vec![1; mesh.tets.len()]);
    report
}

/// Mesh and write `shape` in a rayon pool of `threads` threads; returns the file bytes.
fn written_bytes(shape: &Shape, params: &MeshingParams, threads: usize, dir: &std::path::Path) -> Vec<u8> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let (mesh, _) = pool.install(|| mesh_volume(&shape.surface, params)).unwrap();
    let path = dir.join(format!("mesh_{threads}.vtk"));
    write_tet_mesh(&path, &mesh, &WriteOptions::default()).unwrap();
    std::fs::read(&path).unwrap()
}

#[test]
fn sphere_r5() {
    let shape = sphere(5.0, [1.0, -2.0, 3.0], 5);
    let r = check_shape("sphere", &shape, &MeshingParams::cgal(20.0, 0.5, 0.3, 3.0, 0.5));
    // A solid ball gets interior lattice points and a few thousand tets at these sizes.
    assert!(r.interior_points > 500, "{}", r.interior_points);
    assert!(r.tets > 5_000 && r.tets < 50_000, "{}", r.tets);
    assert!(r.max_radius_edge < 3.0, "{}", r.max_radius_edge);
}

#[test]
fn torus_r5_r2() {
    let shape = torus(5.0, 2.0, 240, 96);
    let r = check_shape("torus", &shape, &MeshingParams::cgal(20.0, 0.5, 0.3, 3.0, 0.5));
    assert!(r.tets > 3_000 && r.tets < 50_000, "{}", r.tets);
}

#[test]
fn thin_cap_shell_half_mm() {
    // Spherical cap shell: outer radius 10 mm, thickness 0.5 mm, half-angle 0.9 rad (area ≈ 480 mm²), sampled
    // at ≈ 0.15 mm like a marching-cubes surface.
    let shape = cap_shell(10.0, 0.5, 0.9, 60, 400, 4);
    let r = check_shape("cap shell", &shape, &MeshingParams::cgal(20.0, 0.4, 0.3, 3.0, 0.4));
    // Like CGAL's leaflet mesh: one tet through the thickness, every vertex on the boundary.
    assert_eq!(r.interior_points, 0);
    assert_eq!(r.boundary_points, r.points);
}

#[test]
fn output_is_byte_identical_for_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let shape = cap_shell(10.0, 0.5, 0.9, 40, 240, 3);
    let params = MeshingParams::cgal(20.0, 0.5, 0.3, 3.0, 0.5);
    let a = written_bytes(&shape, &params, 1, dir.path());
    let b = written_bytes(&shape, &params, 2, dir.path());
    assert!(a.len() > 10_000);
    assert!(a == b, "written meshes differ between 1 and 2 threads");
    let shape = sphere(5.0, [0.0; 3], 4);
    let a = written_bytes(&shape, &params, 1, dir.path());
    let b = written_bytes(&shape, &params, 2, dir.path());
    assert!(a == b, "sphere meshes differ between 1 and 2 threads");
}
