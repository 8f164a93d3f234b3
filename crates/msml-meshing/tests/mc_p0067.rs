//! SurfaceToVoxelDataOperator + vtkMarchingCube on the real P0067 segmentation (run with `--release`).
//!
//! Reference figures (docs/mvr-algorithms.md §2, §3): grid h = 0.14292414347, 572×579×483, origin
//! (44.320363439, 41.798711217, 69.664586461); accuracy 7 / smoothing 1: max 759, 455,441 voxels > 0,
//! 343,706 ≥ 90; VTK marching cubes at iso 90: one closed component, area 4,372.8 mm², volume 1,084.5 mm³.

use std::path::Path;

use msml_geom::{ArrayValues, ImageData, TriSurface};
use msml_meshing::marching_cubes::extract_isosurface;
use msml_meshing::surface_metrics::SurfaceMetrics;
use msml_meshing::voxelize::{voxelize, write_voxelized, VoxelGrid, VoxelizeParams};

const SEG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/segmentation.vtp");

fn segmentation() -> TriSurface {
    msml_geom::io::read_surface(Path::new(SEG)).expect("read P0067 segmentation")
}

fn counts(img: &ImageData) -> (u32, usize, usize) {
    let ArrayValues::UInt32(v) = &img.scalars().unwrap().values else { panic!("image is not UInt32") };
    (*v.iter().max().unwrap(), v.iter().filter(|&&x| x > 0).count(), v.iter().filter(|&&x| x >= 90).count())
}

fn surface_hash(s: &TriSurface) -> blake3::Hash {
    let mut h = blake3::Hasher::new();
    for p in &s.points {
        for c in [p.x, p.y, p.z] {
            h.update(&c.to_le_bytes());
        }
    }
    for t in &s.triangles {
        for v in t {
            h.update(&v.to_le_bytes());
        }
    }
    h.finalize()
}

#[test]
fn grid_and_accuracy_7_counts_match_the_original() {
    let seg = segmentation();
    let g = VoxelGrid::for_surface(&seg).unwrap();
    assert_eq!(g.dims, [572, 579, 483]);
    assert!((g.spacing - 0.14292414347).abs() < 1e-11, "h = {}", g.spacing);
    for (a, o) in [44.320363439, 41.798711217, 69.664586461].iter().enumerate() {
        assert!((g.origin[a] - o).abs() < 1e-8, "origin[{a}] = {}", g.origin[a]);
    }
    let (img, mv) = voxelize(&seg, &VoxelizeParams { accuracy_level: 7.0, smoothing: 1.0 }).unwrap();
    assert!((mv.av_len - 1.0771).abs() < 1e-4, "av_len {}", mv.av_len);
    assert!((mv.delta - 0.1539).abs() < 1e-4, "δ {}", mv.delta);
    // The original's figures are reproduced exactly.
    assert_eq!(counts(&img), (759, 455_441, 343_706));
    // Memory: the crop holds a small fraction of the full grid (the bits plus one slice in flight).
    assert!(img.num_voxels() * 8 < g.num_voxels(), "crop {:?} vs grid {:?}", img.dims, g.dims);
}

#[test]
fn voxelize_and_march_p0067_accuracy_10() {
    let seg = segmentation();
    let params = VoxelizeParams { accuracy_level: 10.0, smoothing: 1.0 };
    let dir = tempfile::tempdir().unwrap();
    let vti = dir.path().join("mvImage.vti");
    let (mv, stats) = write_voxelized(&seg, &params, &vti, 90).unwrap();
    assert!((mv.delta - 0.1077).abs() < 1e-4);
    // Accuracy 10 samples more densely than the reference run (accuracy 7): slightly more voxels.
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(stats.max >= 759 && stats.max < 800, "max {}", stats.max);
    assert!(rel(stats.nonzero as f64, 455_441.0) < 0.02, "> 0: {}", stats.nonzero);
    assert!(rel(stats.at_least_threshold as f64, 343_706.0) < 0.02, "≥ 90: {}", stats.at_least_threshold);

    // Through the file, as the workflow does.
    let img = msml_geom::io::read_image(&vti).unwrap();
    let (mem, _) = voxelize(&seg, &params).unwrap();
    assert_eq!(img.dims, mem.dims);
    assert_eq!(img.scalars().unwrap().values, mem.scalars().unwrap().values);
    for a in 0..3 {
        assert!((img.origin[a] - mem.origin[a]).abs() < 1e-9);
    }
    drop(mem);

    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| extract_isosurface(&img, 90.0).unwrap())
    };
    let s1 = run(1);
    let s2 = run(2);
    assert_eq!(surface_hash(&s1), surface_hash(&s2), "thread count changed the surface");
    let m = SurfaceMetrics::of(&s2);
    assert_eq!(m.components, 1);
    assert_eq!(m.boundary_edges, 0);
    assert_eq!(m.nonmanifold_edges, 0);
    assert_eq!(m.misoriented_edges, 0);
    assert_eq!(m.degenerate_triangles, 0);
    assert_eq!(m.duplicate_points, 0);
    assert!(m.volume > 0.0);
    assert!(rel(m.area, 4372.8) < 0.01, "area {}", m.area);
    assert!(rel(m.volume, 1084.5) < 0.01, "volume {}", m.volume);
    // A thickened annulus-shaped sheet: a closed surface of genus 1 (χ = 0).
    let chi = s2.points.len() as i64 - (s2.triangles.len() as i64 * 3 / 2) + s2.triangles.len() as i64;
    assert_eq!(chi, 0);
}
