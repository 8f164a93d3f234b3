//! The meshing half of the original MVR pipeline on the real P0067 segmentation, through `msml run`:
//! `tests/fixtures/meshing/p0067_meshing.msml.xml` chains SurfaceToVoxelDataOperator → vtkMarchingCube →
//! CGALMeshVolumeFromSurface (twice: the evolved run's parameters and MSML 1.0's) with the original parameters.
//! Every figure is recomputed here from the written files (not taken from the operators' own reports), checked
//! against the original tools' numbers (docs/mvr-algorithms.md §2–4) and the bounds, cross-checked with the
//! real VTK library (`../shared/tools/vtkcheck.py`), and the outputs of a `--jobs 1` run on one thread and a
//! `--jobs 2` run on two threads are compared byte for byte.
#![cfg(not(debug_assertions))]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use msml_geom::query::SurfaceLocator;
use msml_geom::{TriSurface, P3};
use msml_meshing::tetmesh::quality::{min_dihedral_deg, tet_volume};
use msml_meshing::tetmesh::{boundary_faces, components};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// Half the marching-cubes voxel (h = 0.142924 mm), the allowance on top of facetDistance.
const HALF_VOXEL: f64 = 0.5 * 0.142_924_143_47;

fn text(o: &Output) -> String {
    format!("stdout:\n{}\nstderr:\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn vtkcheck(cmd: &str, file: &Path) -> String {
    let script = Path::new(ROOT).join("../shared/tools/vtkcheck.py");
    let o = Command::new("python3").arg(&script).arg(cmd).arg(file).output().expect("python3 runs");
    assert!(o.status.success(), "vtkcheck {cmd} {}: {}", file.display(), text(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `key=value` figure from a vtkcheck line.
fn figure(line: &str, key: &str) -> f64 {
    line.split_whitespace()
        .find_map(|kv| kv.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("{key} missing in {line}"))
        .parse()
        .unwrap()
}

/// Area, enclosed volume (divergence theorem, positive for outward orientation), and closedness: every directed
/// edge once and its twin once.
fn surface_facts(s: &TriSurface) -> (f64, f64, bool) {
    let (mut area, mut vol) = (0.0, 0.0);
    for t in &s.triangles {
        let [a, b, c] = t.map(|v| s.points[v as usize]);
        area += 0.5 * (b - a).cross(&(c - a)).norm();
        vol += a.coords.dot(&b.coords.cross(&c.coords)) / 6.0;
    }
    let mut half: Vec<(u32, u32)> =
        s.triangles.iter().flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]).collect();
    half.sort_unstable();
    let closed =
        half.windows(2).all(|w| w[0] != w[1]) && half.iter().all(|&(a, b)| half.binary_search(&(b, a)).is_ok());
    (area, vol, closed)
}

/// Face-connected components of a triangle surface (union–find over shared edges).
fn surface_components(s: &TriSurface) -> usize {
    let mut parent: Vec<usize> = (0..s.triangles.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut edges: Vec<((u32, u32), usize)> = s
        .triangles
        .iter()
        .enumerate()
        .flat_map(|(i, t)| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])].map(|(a, b)| ((a.min(b), a.max(b)), i)))
        .collect();
    edges.sort_unstable();
    for w in edges.windows(2) {
        if w[0].0 == w[1].0 {
            let (a, b) = (find(&mut parent, w[0].1), find(&mut parent, w[1].1));
            parent[a.max(b)] = a.min(b);
        }
    }
    (0..parent.len()).filter(|&i| find(&mut parent, i) == i).count()
}

/// One run with `jobs` concurrent tasks and `threads` rayon worker threads inside each operator.
fn run(out: &Path, jobs: &str, threads: &str) {
    let file = Path::new(ROOT).join("tests/fixtures/meshing/p0067_meshing.msml.xml");
    let o = Command::new(env!("CARGO_BIN_EXE_msml"))
        .current_dir(ROOT)
        .env("RAYON_NUM_THREADS", threads)
        .args(["run", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--jobs", jobs])
        .output()
        .expect("msml runs");
    assert!(o.status.success(), "{}", text(&o));
}

/// Check one tet mesh against the marching-cubes surface it was made from.
fn check_tet_mesh(path: &Path, input: &TriSurface, facet_distance: f64, original_tets: f64) {
    let m = msml_geom::io::read_tet_mesh(path).unwrap();
    let pts: Vec<[f64; 3]> = m.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let ratio = m.tets.len() as f64 / original_tets;
    assert!((0.5..=3.0).contains(&ratio), "{}: {} tets = {ratio:.2}× the original's", path.display(), m.tets.len());
    let (mut min_vol, mut volume, mut min_dihedral) = (f64::INFINITY, 0.0, f64::INFINITY);
    for t in &m.tets {
        let c = t.map(|v| pts[v as usize]);
        let v = tet_volume(&c);
        min_vol = min_vol.min(v);
        volume += v;
        min_dihedral = min_dihedral.min(min_dihedral_deg(&c));
    }
    assert!(min_vol > 0.0, "inverted or flat tet: min volume {min_vol}");
    assert!(min_dihedral >= 5.0, "{}: min dihedral {min_dihedral:.3}°", path.display());
    assert_eq!(components(&m.tets), 1);
    let faces = boundary_faces(&m.tets);
    let boundary = TriSurface { points: m.points.clone(), triangles: faces, ..Default::default() };
    let (area, bvol, closed) = surface_facts(&boundary);
    assert!(closed, "boundary is not a closed, consistently oriented 2-manifold");
    assert!((bvol - volume).abs() < 1e-6 * volume, "outward boundary encloses the tets: {bvol} vs {volume}");
    let (in_area, in_vol, _) = surface_facts(input);
    assert!((volume - in_vol).abs() / in_vol < 0.03, "volume {volume:.2} vs input {in_vol:.2}");
    assert!((area - in_area).abs() / in_area < 0.05, "area {area:.2} vs input {in_area:.2}");
    // Hausdorff, both ways: boundary (vertices and facet centroids) → input, input vertices → boundary.
    let to_input = SurfaceLocator::new(input).unwrap();
    let mut probes: Vec<P3> = m.points.clone();
    probes.extend(boundary.triangles.iter().map(|t| {
        let [a, b, c] = t.map(|v| m.points[v as usize]);
        P3::from((a.coords + b.coords + c.coords) / 3.0)
    }));
    let b2i = to_input.closest_points(&probes).iter().map(|h| h.dist2).fold(0.0, f64::max).sqrt();
    let to_boundary = SurfaceLocator::new(&boundary).unwrap();
    let i2b = to_boundary.closest_points(&input.points).iter().map(|h| h.dist2).fold(0.0, f64::max).sqrt();
    let hausdorff = b2i.max(i2b);
    assert!(hausdorff <= facet_distance + HALF_VOXEL, "Hausdorff {hausdorff:.4} mm (→input {b2i:.4}, ←input {i2b:.4})");
    // The real VTK library agrees on validity and angles.
    let line = vtkcheck("tets", path);
    assert_eq!(figure(&line, "tets") as usize, m.tets.len());
    assert!(figure(&line, "min_signed_volume") > 0.0, "{line}");
    assert!(figure(&line, "min_dihedral_deg") >= 5.0, "{line}");
    eprintln!(
        "{}: {} tets ({ratio:.2}×), min dihedral {min_dihedral:.2}°, volume {volume:.1} ({:+.2}%), area {area:.1} ({:+.2}%), Hausdorff {hausdorff:.3} mm",
        path.file_name().unwrap().to_string_lossy(),
        m.tets.len(),
        100.0 * (volume - in_vol) / in_vol,
        100.0 * (area - in_area) / in_area
    );
}

#[test]
fn original_meshing_chain_on_p0067_meets_every_bound_and_is_deterministic_across_jobs_and_threads() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b): (PathBuf, PathBuf) = (dir.path().join("jobs1"), dir.path().join("jobs2"));
    // Different task concurrency and different thread counts inside the operators: the same bytes.
    run(&a, "1", "1");
    run(&b, "2", "2");
    let files = ["mvImage.vti", "mvVolumeSurface.vtk", "mvVolumeMesh3D_CGAL.vtk", "mvVolumeMesh3D_CGAL_1.0.vtk"];
    for f in files {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between 1 and 2 jobs/threads ({} vs {} bytes)", x.len(), y.len());
    }

    // Voxel image: the original grid rule (h = av_len / 7.5 on a 572×579×483 lattice), written cropped.
    let img = msml_geom::io::read_image(&a.join("mvImage.vti")).unwrap();
    for s in img.spacing {
        assert!((s - 2.0 * HALF_VOXEL).abs() < 1e-9, "spacing {s}");
    }
    assert!(img.dims.iter().zip([572, 579, 483]).all(|(&d, full)| d > 0 && d <= full), "{:?}", img.dims);

    // Marching cubes at iso 90: one closed, outward-oriented component matching the original within 1%.
    let mc = msml_geom::io::read_surface(&a.join("mvVolumeSurface.vtk")).unwrap();
    let (area, volume, closed) = surface_facts(&mc);
    assert!(closed, "marching-cubes surface is not closed and consistently oriented");
    assert_eq!(surface_components(&mc), 1);
    assert!((area - 4372.8).abs() / 4372.8 < 0.01, "MC area {area:.1} mm²");
    assert!((volume - 1084.5).abs() / 1084.5 < 0.01, "MC volume {volume:.1} mm³ (positive = outward)");
    let mut coords: Vec<[u64; 3]> = mc.points.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect();
    coords.sort_unstable();
    assert!(coords.windows(2).all(|w| w[0] != w[1]), "duplicate vertices in the MC surface");
    let line = vtkcheck("closed", &a.join("mvVolumeSurface.vtk"));
    assert_eq!(figure(&line, "open_or_nonmanifold_edges"), 0.0);
    assert!(
        (figure(&line, "area") - area).abs() < 1e-3 * area && (figure(&line, "volume") - volume).abs() < 1e-3 * volume
    );

    // Tet meshes at the evolved run's parameters (original: 69,168 tets) and at MSML 1.0's (35,978).
    check_tet_mesh(&a.join("mvVolumeMesh3D_CGAL.vtk"), &mc, 0.3, 69_168.0);
    check_tet_mesh(&a.join("mvVolumeMesh3D_CGAL_1.0.vtk"), &mc, 0.4, 35_978.0);
}
