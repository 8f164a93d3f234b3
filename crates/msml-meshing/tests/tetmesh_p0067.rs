//! P0067 (release only: `cargo test --release -p msml-meshing --test tetmesh_p0067`): remesh the boundary of the
//! shared CGAL mesh (44,284 triangles, volume 1,080.1 mm³, area 4,299.0 mm², a leaflet shell ≈ 0.5 mm thick) at the
//! original parameters and check counts, fidelity and quality against the bounds.
#![cfg(not(debug_assertions))]

mod tetmesh_support;

use std::path::Path;

use msml_geom::io::read_tet_mesh;
use msml_geom::TriSurface;
use msml_meshing::tetmesh::{boundary_faces, mesh_volume, MeshingParams};
use tetmesh_support::mesh_facts;

const CGAL_MESH: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/msml-reference/mvVolumeMesh3D_CGAL.vtk");

fn cgal_boundary() -> TriSurface {
    let m = read_tet_mesh(Path::new(CGAL_MESH)).expect("shared CGAL mesh");
    assert_eq!(m.tets.len(), 69_168);
    let faces = boundary_faces(&m.tets);
    let mut id = vec![u32::MAX; m.points.len()];
    let mut points = Vec::new();
    let triangles = faces
        .iter()
        .map(|f| {
            f.map(|v| {
                if id[v as usize] == u32::MAX {
                    id[v as usize] = points.len() as u32;
                    points.push(m.points[v as usize]);
                }
                id[v as usize]
            })
        })
        .collect();
    TriSurface { points, triangles, ..Default::default() }
}

#[test]
fn remesh_cgal_boundary_at_original_parameters() {
    let s = cgal_boundary();
    assert_eq!(s.triangles.len(), 44_284);
    for (params, cgal_tets) in [
        (MeshingParams::cgal(20.0, 0.4, 0.3, 3.0, 0.4), 69_168.0),
        (MeshingParams::cgal(20.0, 0.5, 0.4, 3.0, 0.5), 35_978.0),
    ] {
        let (mesh, r) = mesh_volume(&s, &params).expect("P0067 meshes");
        eprintln!("facetSize {}:\n{r}", params.facet_size);
        let f = mesh_facts(&mesh);
        assert!(f.min_signed_volume > 0.0);
        assert!(f.closed_oriented);
        let ratio = mesh.tets.len() as f64 / cgal_tets;
        assert!((0.5..=3.0).contains(&ratio), "{} tets = {ratio:.2} x CGAL", mesh.tets.len());
        assert!((f.volume - 1080.1).abs() / 1080.1 < 0.03, "volume {}", f.volume);
        assert!((f.area - 4299.0).abs() / 4299.0 < 0.05, "area {}", f.area);
        // Half the marching-cubes voxel (0.14 mm) on top of facetDistance, as in the issue.
        assert!(r.hausdorff_to_input <= params.facet_distance + 0.07, "Hausdorff {}", r.hausdorff_to_input);
        assert_eq!(r.components, 1);
        assert!(r.min_dihedral_deg >= MIN_DIHEDRAL_DEG, "min dihedral {}", r.min_dihedral_deg);
    }
}

/// The quality bound.
const MIN_DIHEDRAL_DEG: f64 = 5.0;
