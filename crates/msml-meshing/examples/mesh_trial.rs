//! Development aid: mesh a closed surface with CGAL-style parameters and print the quality report.
//! `cargo run --release -p msml-meshing --example mesh_trial -- SURFACE [facetAngle facetSize facetDistance cellRadiusEdgeRatio cellSize]`
use msml_geom::io::read_surface;
use msml_meshing::tetmesh::{mesh_volume, MeshingParams};
use std::path::Path;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let s = read_surface(Path::new(&a[1])).expect("surface");
    let f = |i: usize, d: f64| a.get(i).map(|x| x.parse().expect("number")).unwrap_or(d);
    let p = MeshingParams::cgal(f(2, 30.0), f(3, 0.4), f(4, 0.3), f(5, 3.0), f(6, 0.4));
    let t0 = std::time::Instant::now();
    match mesh_volume(&s, &p) {
        Ok((_, r)) => println!("{r}\nin {:.2} s", t0.elapsed().as_secs_f64()),
        Err(e) => println!("error: {e}"),
    }
}
