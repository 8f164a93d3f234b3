mod common;
use msml_geom::io::{self, Encoding, WriteOptions};
use msml_geom::*;
use std::time::Instant;
#[test]
fn timing() {
    let p = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/msml-reference/mvVolumeMesh3D_CGAL.vtk"));
    for _ in 0..3 { let t = Instant::now(); let m = io::read_tet_mesh(p).unwrap(); println!("cgal read {:?} {}", t.elapsed(), m.tets.len()); }
    let p = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/segmentation.vtp"));
    let t = Instant::now(); let _s = io::read_surface(p).unwrap(); println!("seg read {:?}", t.elapsed());
    let p = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/msml-reference/mvVolumeMesh3D_hf3inp_apr10.inp"));
    let t = Instant::now(); let _s = io::read(p).unwrap(); println!("inp read {:?}", t.elapsed());
    let mut r = common::Rng::new(1);
    let n = 300_000;
    let mut s = TriSurface { points: common::random_points(&mut r, n, CoordType::Float32), coord_type: CoordType::Float32, ..Default::default() };
    s.triangles = (0..600_000u32).map(|i| [i % n as u32, (i * 7 + 1) % n as u32, (i * 13 + 2) % n as u32]).collect();
    s.point_data.arrays.push(DataArray::int32("VertexIDs", vec![17; n]));
    let dir = tempfile::tempdir().unwrap();
    for (name, o) in [("default", WriteOptions::default()), ("raw", WriteOptions::with_encoding(Encoding::AppendedRaw)), ("ascii", WriteOptions::ascii())] {
        let f = dir.path().join("big.vtp");
        let t = Instant::now(); io::write_surface(&f, &s, &o).unwrap(); let w = t.elapsed();
        let len = std::fs::metadata(&f).unwrap().len();
        let t = Instant::now(); let back = io::read_surface(&f).unwrap(); let rd = t.elapsed();
        assert_eq!(back.triangles.len(), 600_000);
        println!("600k tris {name}: write {w:?} read {rd:?} size {len}");
    }
    let f = dir.path().join("big.vtk");
    let t = Instant::now(); io::write_surface(&f, &s, &WriteOptions::default()).unwrap(); println!("legacy write {:?}", t.elapsed());
}
