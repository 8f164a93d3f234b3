//! Development aid: run the vertex relocation on an existing tet mesh against its input surface.
use msml_geom::io::{read_surface, read_tet_mesh};
use msml_geom::query::SurfaceLocator;
use msml_geom::P3;
use msml_meshing::tetmesh::boundary_faces;
use msml_meshing::tetmesh::quality::min_dihedral_deg;
use msml_meshing::tetmesh::relocate::relocate_sliver_vertices;
use std::path::Path;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = read_tet_mesh(Path::new(&a[1])).unwrap();
    let s = read_surface(Path::new(&a[2])).unwrap();
    let tol: f64 = a.get(3).map(|x| x.parse().unwrap()).unwrap_or(0.075);
    let loc = SurfaceLocator::new(&s).unwrap();
    let mut pts: Vec<[f64; 3]> = m.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let mut onb = vec![false; pts.len()];
    for f in boundary_faces(&m.tets) {
        for v in f {
            onb[v as usize] = true;
        }
    }
    let d = |p: &[f64; 3]| loc.closest_point(&P3::new(p[0], p[1], p[2])).dist2.sqrt();
    let q = |pts: &[[f64; 3]]| {
        m.tets.iter().map(|t| min_dihedral_deg(&t.map(|v| pts[v as usize]))).fold(f64::INFINITY, f64::min)
    };
    println!("before: min {:.3}", q(&pts));
    let t0 = std::time::Instant::now();
    let st = relocate_sliver_vertices(
        &mut pts,
        &m.tets,
        &onb,
        &d,
        tol,
        a.get(4).map(|x| x.parse().unwrap()).unwrap_or(6.0),
        8,
    );
    println!("after: min {:.3} {:?} in {:.2}s", q(&pts), st, t0.elapsed().as_secs_f64());
    let mut h: f64 = 0.0;
    for (i, p) in pts.iter().enumerate() {
        if onb[i] {
            h = h.max(d(p));
        }
    }
    println!("max boundary vertex offset {h:.4}");
}
