//! The facet-angle relocation on a real mesh: spoil one boundary facet of a meshed sphere by sliding a vertex
//! along the sphere towards a neighbour, then let `relocate_for_facet_angles` repair it under the mesher's
//! constraints (stay within the offset band of the surface, keep every tet positive, never push a star's
//! smallest dihedral angle below the floor).

mod tetmesh_support;

use msml_meshing::tetmesh::quality::{min_dihedral_deg, tet_volume};
use msml_meshing::tetmesh::relocate::{min_triangle_angle_deg, relocate_for_facet_angles};
use msml_meshing::tetmesh::{boundary_faces, mesh_volume, MeshingParams};
use tetmesh_support::sphere;

#[test]
fn repairs_a_spoiled_boundary_facet_within_the_constraints() {
    let shape = sphere(5.0, [0.0; 3], 5);
    let (mesh, _) = mesh_volume(&shape.surface, &MeshingParams::cgal(20.0, 0.5, 0.3, 3.0, 0.5)).unwrap();
    let mut pts: Vec<[f64; 3]> = mesh.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let faces = boundary_faces(&mesh.tets);
    let on_sphere = |p: &[f64; 3]| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 5.0).abs();
    let min_dihedral = |pts: &[[f64; 3]]| {
        mesh.tets.iter().map(|t| min_dihedral_deg(&t.map(|v| pts[v as usize]))).fold(f64::INFINITY, f64::min)
    };
    let facet_min = |pts: &[[f64; 3]]| {
        faces.iter().map(|f| min_triangle_angle_deg(&f.map(|v| pts[v as usize]))).fold(f64::INFINITY, f64::min)
    };
    // Slide the first facet's vertex a 70% of the way towards its second vertex, staying on the sphere, as long
    // as every tet stays positive (shorter slides otherwise).
    let [a, b, _] = faces[0];
    let (pa, pb) = (pts[a as usize], pts[b as usize]);
    let mut spoiled = None;
    for frac in [0.7, 0.6, 0.5, 0.4] {
        let mut q = [0.0; 3];
        for k in 0..3 {
            q[k] = pa[k] + frac * (pb[k] - pa[k]);
        }
        let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        let q = q.map(|x| x * 5.0 / r);
        let mut trial = pts.clone();
        trial[a as usize] = q;
        if mesh.tets.iter().all(|t| tet_volume(&t.map(|v| trial[v as usize])) > 0.0) {
            spoiled = Some(trial);
            break;
        }
    }
    pts = spoiled.expect("a positive spoiled configuration");
    let (facet_before, dihedral_before) = (facet_min(&pts), min_dihedral(&pts));
    assert!(facet_before < 15.0, "the slide must spoil a facet: {facet_before}");
    let stats = relocate_for_facet_angles(&mut pts, &mesh.tets, &faces, &on_sphere, 0.03, 6.0, 20.0, 8);
    let (facet_after, dihedral_after) = (facet_min(&pts), min_dihedral(&pts));
    eprintln!("facet {facet_before:.2}° → {facet_after:.2}°, dihedral {dihedral_before:.2}° → {dihedral_after:.2}°, {stats:?}");
    assert!(stats.moves >= 1);
    assert!(facet_after > facet_before + 5.0, "facet {facet_before} → {facet_after}");
    assert!(dihedral_after >= dihedral_before.min(6.0) - 1e-9, "dihedral {dihedral_before} → {dihedral_after}");
    assert!(mesh.tets.iter().all(|t| tet_volume(&t.map(|v| pts[v as usize])) > 0.0));
    let offset = faces.iter().flatten().map(|&v| on_sphere(&pts[v as usize])).fold(0.0, f64::max);
    // Every boundary vertex ends inside the offset band around the sphere (the constraint the mesher relies on).
    assert!(offset <= 0.03 + 1e-12, "offset {offset}");
}
