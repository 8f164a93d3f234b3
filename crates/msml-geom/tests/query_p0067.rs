//! Queries and checks on the shared P0067 patient data (docs/mvr-algorithms.md §10).

use std::path::Path;

use msml_geom::io::{read_surface, read_tet_mesh};
use msml_geom::query::{
    component_mean_normals, orient_towards, triangle_normals, PointIndex, SurfaceLocator, WindingNumber,
};
use msml_geom::topology::*;
use msml_geom::validate::{validate_surface, validate_tet_mesh};
use msml_geom::{P3, V3};

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067");

fn segmentation() -> msml_geom::TriSurface {
    read_surface(Path::new(&format!("{SHARED}/segmentation.vtp"))).unwrap()
}

#[test]
fn segmentation_topology_matches_documented_facts() {
    let s = segmentation();
    assert_eq!((s.points.len(), s.triangles.len()), (4950, 9408));
    let rep = validate_surface(&s);
    eprintln!("{rep}");
    assert!(rep.is_ok(), "{rep}");
    assert_eq!(rep.stats.boundary, 488);
    assert_eq!(rep.stats.non_manifold, 0);
    assert_eq!(rep.stats.components, 2);
    assert_eq!(rep.count("G109"), 0, "windings are consistent within each leaflet");
    let area = surface_area(&s);
    assert!((area - 2084.5).abs() < 0.05, "area {area}");
    // Two unwelded components of 2,475 points each, also when joined through vertices.
    let (comp, n) = components_by_vertices(&s.triangles, s.points.len());
    assert_eq!(n, 2);
    let mut pts_per = [std::collections::BTreeSet::new(), std::collections::BTreeSet::new()];
    for (t, tri) in s.triangles.iter().enumerate() {
        pts_per[comp[t] as usize].extend(tri.iter().copied());
    }
    assert_eq!((pts_per[0].len(), pts_per[1].len()), (2475, 2475));
    let em = EdgeMap::new(&s.triangles);
    let st = edge_length_stats(&s).unwrap();
    eprintln!("edges {}, length min {:.4} mean {:.4} max {:.4} mm", em.len(), st.min, st.mean, st.max);
    assert_eq!(st.count, em.len());
}

#[test]
fn segmentation_coincident_vertices_between_leaflets() {
    let s = segmentation();
    // Do the two unwelded leaflets share coincident vertices (commissures)? Weld at 1 µm and see.
    let (welded, w) = weld_surface(&s, 1e-3).unwrap();
    let merged = s.points.len() - w.num_new();
    let (_, n_edge) = components_by_edges(&welded.triangles);
    let (_, n_vert) = components_by_vertices(&welded.triangles, welded.points.len());
    let n_bnd = EdgeMap::new(&welded.triangles).boundary_edges().len();
    eprintln!("weld 1e-3 mm: {merged} points merged; components by edges {n_edge}, by vertices {n_vert}; {n_bnd} boundary edges");
    // The closest pair of points across the two leaflets.
    let (comp, _) = components_by_vertices(&s.triangles, s.points.len());
    let mut of_point = vec![u32::MAX; s.points.len()];
    for (t, tri) in s.triangles.iter().enumerate() {
        for &v in tri {
            of_point[v as usize] = comp[t];
        }
    }
    let (a, b): (Vec<u32>, Vec<u32>) = (0..s.points.len() as u32).partition(|&i| of_point[i as usize] == 0);
    let bp: Vec<P3> = b.iter().map(|&i| s.points[i as usize]).collect();
    let idx = PointIndex::new(&bp).unwrap();
    let dmin = a.iter().map(|&i| idx.nearest(&s.points[i as usize]).unwrap().1).fold(f64::INFINITY, f64::min);
    eprintln!("closest cross-leaflet point distance {dmin:.6} mm");
    // Each point of leaflet A with a coincident partner in leaflet B disappears in the weld (no point has two
    // partners: the leaflets are individually welded).
    let partners = a.iter().filter(|&&i| !idx.within_radius(&s.points[i as usize], 1e-3).is_empty()).count();
    eprintln!("points of leaflet 0 with a partner in leaflet 1 within 1e-3 mm: {partners}");
    assert_eq!(partners, merged);
    assert!(merged > 0 && dmin == 0.0, "the leaflets share exactly coincident seam vertices");
    // Welded, the seam joins the leaflets into one manifold surface with a shorter boundary.
    assert_eq!((n_edge, n_vert), (1, 1));
    let rep = validate_surface(&welded);
    eprintln!("welded: {rep}");
    assert_eq!(rep.stats.non_manifold, 0);
    assert_eq!(rep.stats.boundary, n_bnd);
    assert!(n_bnd < 488);
}

#[test]
fn segmentation_leaflet_normals_point_to_the_atrium() {
    let mut s = segmentation();
    let (comp, n) = components_by_edges(&s.triangles);
    let means = component_mean_normals(&s, &comp, n);
    // Documented area-weighted mean normals of the file windings: (0.70, −0.34, 0.62) and (−0.71, 0.38, 0.60).
    let doc = [V3::new(0.70, -0.34, 0.62), V3::new(-0.71, 0.38, 0.60)];
    for m in means.iter().map(|m| m.unwrap()) {
        assert!(doc.iter().any(|d| (m - d).norm() < 0.015), "mean normal {m}");
    }
    let before = s.triangles.clone();
    let rep = orient_towards(&mut s, &V3::z());
    assert!(rep.flipped.is_empty(), "file windings already face the atrium (+z)");
    assert_eq!(s.triangles, before);
    let mut down = segmentation();
    let rep = orient_towards(&mut down, &-V3::z());
    assert_eq!(rep.flipped.len(), 9408);
    let tn = triangle_normals(&down);
    let m: V3 = tn.iter().sum();
    assert!(m.z < 0.0);
}

#[test]
fn segmentation_closest_point_of_cgal_nodes() {
    let s = segmentation();
    let m = read_tet_mesh(Path::new(&format!("{SHARED}/msml-reference/mvVolumeMesh3D_CGAL.vtk"))).unwrap();
    let loc = SurfaceLocator::new(&s).unwrap();
    let hits = loc.closest_points(&m.points);
    let dmax = hits.iter().map(|h| h.dist2.sqrt()).fold(0.0, f64::max);
    let mean = hits.iter().map(|h| h.dist2.sqrt()).sum::<f64>() / hits.len() as f64;
    eprintln!("CGAL nodes → segmentation: mean {mean:.4} mm, max {dmax:.4} mm");
    // The volume mesh is a thickened leaflet around the segmentation: every node lies within a few mm.
    assert!(dmax < 3.0, "{dmax}");
    for (p, h) in m.points.iter().zip(&hits).step_by(97) {
        let b = msml_geom::query::closest_point_brute_force(&s, p).unwrap();
        assert_eq!((h.triangle, h.dist2), (b.triangle, b.dist2));
    }
}

#[test]
fn cgal_mesh_boundary_is_closed_and_contains_its_tets() {
    let m = read_tet_mesh(Path::new(&format!("{SHARED}/msml-reference/mvVolumeMesh3D_CGAL.vtk"))).unwrap();
    assert_eq!((m.points.len(), m.tets.len()), (22142, 69168));
    let rep = validate_tet_mesh(&m);
    eprintln!("{rep}");
    let b = tet_boundary(&m);
    let srep = validate_surface(&b.surface);
    eprintln!("{srep}");
    assert_eq!(srep.stats.boundary, 0);
    assert_eq!(srep.count("G109"), 0);
    let vol = surface_signed_volume(&b.surface);
    assert!((vol - rep.stats.signed_volume.abs()).abs() < 1e-6 * vol, "{vol} vs {}", rep.stats.signed_volume);
    eprintln!(
        "CGAL: {} boundary faces, enclosed volume {vol:.3} mm³, surface area {:.3} mm²",
        b.surface.triangles.len(),
        surface_area(&b.surface)
    );
    let w = WindingNumber::new(&b.surface).unwrap();
    let cents: Vec<P3> = m
        .tets
        .iter()
        .step_by(13)
        .map(|t| P3::from(t.iter().map(|&v| m.points[v as usize].coords).sum::<V3>() / 4.0))
        .collect();
    let inside = w.inside_many(&cents);
    assert!(inside.iter().all(|&b| b), "every tet centroid lies inside the boundary surface");
    let q = tet_mesh_quality(&m);
    let min_d = q.iter().map(|q| q.min_dihedral_deg).fold(f64::INFINITY, f64::min);
    let max_d = q.iter().map(|q| q.max_dihedral_deg).fold(0.0, f64::max);
    let max_re = q.iter().map(|q| q.radius_edge_ratio).fold(0.0, f64::max);
    eprintln!("CGAL tet quality: dihedral {min_d:.2}°..{max_d:.2}°, max radius-edge {max_re:.3}");
    assert!(min_d > 0.0 && max_d < 180.0);
}
