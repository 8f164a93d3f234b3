//! Every shared P0067 file reads with the documented counts and value ranges (mvr-algorithms.md §4, §10,
//! hiflow3-formats.md §4).

use std::collections::BTreeMap;
use std::path::PathBuf;

use msml_geom::io::{self, inp, GeomError};
use msml_geom::*;

fn shared(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/")).join(rel)
}

fn bounds(p: &[P3]) -> [f64; 6] {
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    for q in p {
        for a in 0..3 {
            b[2 * a] = b[2 * a].min(q[a]);
            b[2 * a + 1] = b[2 * a + 1].max(q[a]);
        }
    }
    b
}

fn assert_bounds(p: &[P3], want: [f64; 6], tol: f64) {
    let b = bounds(p);
    for i in 0..6 {
        assert!((b[i] - want[i]).abs() <= tol, "bound {i}: {} vs {}", b[i], want[i]);
    }
}

#[test]
fn segmentation_vtp() {
    let s = io::read_surface(&shared("segmentation.vtp")).unwrap();
    assert_eq!(s.points.len(), 4950);
    assert_eq!(s.triangles.len(), 9408);
    assert!(s.lines.is_empty() && s.verts.is_empty());
    assert_eq!(s.coord_type, CoordType::Float32);
    assert_bounds(&s.points, [64.2489, 106.0977, 61.7272, 104.6045, 89.5931, 118.6220], 1e-4);
    let ids = s.point_data.get("VertexIDs").expect("VertexIDs");
    let ArrayValues::Int32(v) = &ids.values else {
        panic!("VertexIDs must stay Int32, got {:?}", ids.values.scalar_type())
    };
    let mut h = BTreeMap::new();
    for &x in v {
        *h.entry(x).or_insert(0usize) += 1;
    }
    let mut want: BTreeMap<i32, usize> = (1..=15).map(|i| (i, 1)).collect();
    want.insert(0, 2);
    want.insert(8, 2);
    want.insert(16, 32);
    want.insert(17, 2352);
    want.insert(18, 2548);
    assert_eq!(h, want);
}

#[test]
fn ring_vtp() {
    let s = io::read_surface(&shared("ring_physio2_34.vtp")).unwrap();
    assert_eq!(s.points.len(), 513);
    assert_eq!(s.lines.len(), 1);
    assert_eq!(s.lines[0].len(), 513);
    assert_eq!(s.lines[0], (0..513).collect::<Vec<u32>>());
    assert!(s.triangles.is_empty());
    assert_eq!(s.points[512], s.points[0]);
    assert_bounds(&s.points, [67.8365, 96.2918, 66.6390, 101.0841, 111.6375, 116.9567], 1e-4);
    let ids = s.point_data.get("VertexIDs").unwrap();
    assert_eq!(ids.values.scalar_type(), ScalarType::Int32);
    let v = ids.values.to_i64_vec();
    assert_eq!(*v.iter().min().unwrap(), 0);
    assert_eq!(*v.iter().max().unwrap(), 16);
    for id in 0..16 {
        assert!(v.contains(&id), "ring landmark {id}");
    }
}

#[test]
fn cgal_legacy_vtk() {
    let path = shared("msml-reference/mvVolumeMesh3D_CGAL.vtk");
    let m = io::read_tet_mesh(&path).unwrap();
    assert_eq!(m.points.len(), 22142);
    assert_eq!(m.tets.len(), 69168);
    assert_eq!(m.coord_type, CoordType::Float32);
    assert_bounds(&m.points, [64.1278, 106.2312, 61.5840, 104.7027, 89.4827, 118.7741], 1e-4);
    let mat = m.cell_data.get("Materials").unwrap();
    assert_eq!(mat.values, ArrayValues::Int32(vec![1; 69168]));
    // All tets positively oriented, total volume 1,080.1 mm³ (mvr-algorithms.md §4).
    let mut vol = 0.0;
    for t in &m.tets {
        let [a, b, c, d] = t.map(|i| m.points[i as usize]);
        let v = (b - a).cross(&(c - a)).dot(&(d - a)) / 6.0;
        assert!(v > 0.0);
        vol += v;
    }
    assert!((vol - 1080.1).abs() < 0.1, "volume {vol}");
}

#[test]
fn reference_inp() {
    let path = shared("msml-reference/mvVolumeMesh3D_hf3inp_apr10.inp");
    let m = inp::read(&path).unwrap();
    assert_eq!(m.points.len(), 11857);
    assert_eq!(m.cells.len(), 59758);
    let h = m.material_histogram();
    assert_eq!(h, BTreeMap::from([(10, 35978), (17, 5132), (18, 7647), (20, 11001)]));
    let k = m.kind_histogram();
    assert_eq!(k, BTreeMap::from([(inp::UcdCellKind::Tri, 23780), (inp::UcdCellKind::Tet, 35978)]));
    // As a grid: all cells with the material array; as a tet mesh only when asked to drop the facets.
    let Dataset::Unstructured(g) = io::read(&path).unwrap() else { panic!() };
    assert_eq!(g.num_cells(), 59758);
    let mats = g.cell_data.get(inp::MATERIAL_ARRAY).unwrap();
    assert_eq!(mats.values.scalar_type(), ScalarType::Int32);
    let err = io::read_tet_mesh(&path).unwrap_err();
    assert_eq!(err.code(), "geom.io.wrong_kind");
    assert!(
        err.to_string().contains("mvVolumeMesh3D_hf3inp_apr10.inp") && err.to_string().contains("Triangle"),
        "{err}"
    );
    let t = io::read_tet_mesh_lenient(&path).unwrap();
    assert_eq!(t.tets.len(), 35978);
    assert_eq!(t.cell_data.get(inp::MATERIAL_ARRAY).unwrap().values, ArrayValues::Int32(vec![10; 35978]));
    let mut vol = 0.0;
    for tet in &t.tets {
        let [a, b, c, d] = tet.map(|i| t.points[i as usize]);
        vol += (b - a).cross(&(c - a)).dot(&(d - a)) / 6.0;
    }
    assert!((vol - 1061.6).abs() < 0.1, "volume {vol}");
}

#[test]
fn chordae_attachment_points_inp() {
    let m = inp::read(&shared("msml-reference/chordaeAttachmentPoints.inp")).unwrap();
    assert_eq!(m.points.len(), 16);
    assert_eq!(m.cells.len(), 16);
    assert!(m.cells.iter().all(|c| c.kind == inp::UcdCellKind::Pt && c.material == 10));
    assert_eq!(m.cells.iter().map(|c| c.nodes[0]).collect::<Vec<_>>(), (0..16).collect::<Vec<u32>>());
    assert!((m.points[0].x - 79.2237701416).abs() < 1e-12);
    let s = io::read_surface(&shared("msml-reference/chordaeAttachmentPoints.inp")).unwrap();
    assert_eq!(s.verts.len(), 16);
}

#[test]
fn chordae_direction_lines_count_mismatch_is_reported() {
    let path = shared("msml-reference/chordaeDirectionLines.inp");
    let err = inp::read(&path).unwrap_err();
    assert_eq!(err.code(), "geom.io.count_mismatch");
    let msg = err.to_string();
    assert!(msg.contains("chordaeDirectionLines.inp"), "{msg}");
    assert!(msg.contains("declares 16 cells, but 17 follow"), "{msg}");
    assert!(matches!(err, GeomError::CountMismatch { line: Some(36), declared: 16, found: 17, .. }), "{err:?}");
    let m = inp::read_with(&path, &inp::InpReadOptions { lenient_counts: true }).unwrap();
    assert_eq!(m.points.len(), 18);
    assert_eq!(m.cells.len(), 17);
    assert_eq!(m.warnings.len(), 1);
    assert_eq!(m.cells[16].nodes, vec![17, 17]);
}
