//! Query benchmark (plain `std::time`, `harness = false`): prints markdown table rows for docs/benchmarks.md.
//!
//! Run: `cargo bench -p msml-geom --bench queries`. Reads the shared P0067 segmentation and CGAL mesh, builds
//! the closest-point locator and runs 1e5 queries per case; also a generated 600k-triangle surface (the size of
//! a marching-cubes surface of a fine segmentation image), k-nearest and winding-number queries.

use std::path::Path;
use std::time::Instant;

use msml_geom::query::{PointIndex, SurfaceLocator, WindingNumber};
use msml_geom::topology::tet_boundary;
use msml_geom::{TriSurface, P3};

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067");
const N: usize = 100_000;

/// SplitMix64: deterministic query points.
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn bbox_points(s: &[P3], pad: f64, n: usize, seed: u64) -> Vec<P3> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in s {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k] - pad);
            hi[k] = hi[k].max(p[k] + pad);
        }
    }
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            P3::new(lo[0] + (hi[0] - lo[0]) * r.f(), lo[1] + (hi[1] - lo[1]) * r.f(), lo[2] + (hi[2] - lo[2]) * r.f())
        })
        .collect()
}

/// A closed, wavy sphere of radius ≈ 20 mm with `2 · n · (n−1)` triangles from a latitude/longitude grid:
/// the size and smoothness of a marching-cubes surface of a fine segmentation image.
fn wavy_sphere(n: usize) -> TriSurface {
    let r = |th: f64, ph: f64| 20.0 + 1.5 * (5.0 * th).sin() * (7.0 * ph).cos();
    let mut pts = vec![P3::new(0.0, 0.0, r(0.0, 0.0))];
    for i in 1..n {
        let th = std::f64::consts::PI * i as f64 / n as f64;
        for j in 0..n {
            let ph = std::f64::consts::TAU * j as f64 / n as f64;
            let rr = r(th, ph);
            pts.push(P3::new(rr * th.sin() * ph.cos(), rr * th.sin() * ph.sin(), rr * th.cos()));
        }
    }
    pts.push(P3::new(0.0, 0.0, -r(std::f64::consts::PI, 0.0)));
    let south = (pts.len() - 1) as u32;
    let id = |i: usize, j: usize| (1 + (i - 1) * n + j % n) as u32;
    let mut tris = Vec::new();
    for j in 0..n {
        tris.push([0, id(1, j), id(1, j + 1)]);
        tris.push([south, id(n - 1, j + 1), id(n - 1, j)]);
    }
    for i in 1..n - 1 {
        for j in 0..n {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriSurface { points: pts, triangles: tris, ..Default::default() }
}

/// Points within ±`d` mm of random surface vertices (where voxel and mesh-node queries actually fall).
fn near_surface(s: &TriSurface, d: f64, n: usize, seed: u64) -> Vec<P3> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let p = s.points[((r.f() * s.points.len() as f64) as usize).min(s.points.len() - 1)];
            P3::new(p.x + d * (2.0 * r.f() - 1.0), p.y + d * (2.0 * r.f() - 1.0), p.z + d * (2.0 * r.f() - 1.0))
        })
        .collect()
}

/// Process CPU time (user + system) in seconds from /proc/self/stat (Linux; 0 elsewhere). The machine is
/// shared with parallel builds, so wall time alone understates throughput; CPU time per query does not.
fn cpu_secs() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15 (1-based).
    let rest = s.rsplit_once(')').map(|x| x.1).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// A timed run: wall seconds and CPU seconds.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let c = cpu_secs();
    let t = Instant::now();
    let out = f();
    (out, t.elapsed().as_secs_f64(), cpu_secs() - c)
}

fn row(case: &str, size: &str, build_ms: f64, n: usize, wall: f64, cpu: f64) {
    let threads = rayon::current_num_threads() as f64;
    println!(
        "| {case} | {size} | {build_ms:.1} | {n} | {:.1} | {:.0} | {:.2} | {:.0} |",
        wall * 1e3,
        n as f64 / wall,
        cpu / n as f64 * 1e6,
        threads * n as f64 / cpu.max(1e-9)
    );
}

fn closest_case(case: &str, s: &TriSurface, qs: &[P3]) {
    let t = Instant::now();
    let loc = SurfaceLocator::new(s).expect("locator");
    let build = t.elapsed().as_secs_f64() * 1e3;
    let (hits, wall, cpu) = timed(|| loc.closest_points(qs));
    std::hint::black_box(&hits);
    row(case, &format!("{} tris", s.triangles.len()), build, qs.len(), wall, cpu);
}

fn main() {
    let threads = rayon::current_num_threads();
    let seg = msml_geom::io::read_surface(Path::new(&format!("{SHARED}/segmentation.vtp"))).expect("segmentation");
    let cgal = msml_geom::io::read_tet_mesh(Path::new(&format!("{SHARED}/msml-reference/mvVolumeMesh3D_CGAL.vtk")))
        .expect("CGAL mesh");
    let cgal_surface = tet_boundary(&cgal).surface;
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load = load.split_whitespace().next().unwrap_or("?").to_string();
    println!("rayon threads: {threads}; release build; 1-min load average at start: {load}");
    println!();
    println!("| case | size | build [ms] | queries | wall [ms] | queries/s (wall) | CPU µs/query | queries/s on {threads} idle cores (from CPU time) |");
    println!("|---|---|---|---|---|---|---|---|");
    closest_case("closest point: segmentation, random points in bbox+5 mm", &seg, &bbox_points(&seg.points, 5.0, N, 1));
    let nodes: Vec<P3> = (0..N).map(|i| cgal.points[i % cgal.points.len()]).collect();
    closest_case("closest point: segmentation, CGAL mesh nodes (cycled)", &seg, &nodes);
    closest_case(
        "closest point: CGAL boundary surface, random points in bbox+5 mm",
        &cgal_surface,
        &bbox_points(&cgal_surface.points, 5.0, N, 2),
    );
    closest_case("closest point: segmentation, within ±2 mm of its vertices", &seg, &near_surface(&seg, 2.0, N, 6));
    let big = wavy_sphere(548);
    closest_case("closest point: 600k-triangle closed surface, within ±2 mm", &big, &near_surface(&big, 2.0, N, 3));
    closest_case(
        "closest point: 600k-triangle closed surface, random in bbox+5 mm",
        &big,
        &bbox_points(&big.points, 5.0, N, 7),
    );

    // k nearest (k = 8) on the segmentation points and the CGAL nodes.
    for (case, pts) in [("8-NN: segmentation points", &seg.points), ("8-NN: CGAL mesh nodes", &cgal.points)] {
        let t = Instant::now();
        let idx = PointIndex::new(pts).expect("index");
        let build = t.elapsed().as_secs_f64() * 1e3;
        let qs = bbox_points(pts, 2.0, N, 4);
        use rayon::prelude::*;
        let (r, wall, cpu) = timed(|| qs.par_iter().map(|q| idx.k_nearest(q, 8)).collect::<Vec<_>>());
        std::hint::black_box(&r);
        row(case, &format!("{} points", pts.len()), build, N, wall, cpu);
    }

    // Inside test on the closed CGAL boundary surface.
    let t = Instant::now();
    let w = WindingNumber::new(&cgal_surface).expect("winding");
    let build = t.elapsed().as_secs_f64() * 1e3;
    let qs = bbox_points(&cgal_surface.points, 1.0, N, 5);
    let (inside, wall, cpu) = timed(|| w.inside_many(&qs));
    let n_in = inside.iter().filter(|&&b| b).count();
    row(
        &format!("inside (winding number): CGAL boundary surface, bbox+1 mm, {n_in} inside"),
        &format!("{} tris", cgal_surface.triangles.len()),
        build,
        N,
        wall,
        cpu,
    );
}
