//! ExtrudeLeafletShell on an analytic curved plate: welding, orientation, conformity, volume, labels.

use std::collections::BTreeMap;

use msml_geom::{DataArray, TetMesh, TriSurface, P3};
use msml_meshing::extrude::{extrude_leaflet_shell, ShellParams, LABEL_ANTERIOR, LABEL_LOWER, LABEL_POSTERIOR};
use msml_meshing::surface_metrics::SurfaceMetrics;

/// A cylindrical patch (radius `r`, angle `phi`, height `h`) as two unwelded halves with a duplicated seam;
/// the left half is labelled 17 and wound one way, the right half 18 and wound the other way.
fn curved_plate(r: f64, phi: f64, h: f64, nu: usize, nv: usize) -> TriSurface {
    let mut s = TriSurface::default();
    let mut ids = Vec::new();
    let half = nu / 2;
    for (part, (u0, u1)) in [(0, half), (half, nu)].into_iter().enumerate() {
        let base = s.points.len() as u32;
        let w = (u1 - u0 + 1) as u32;
        for j in 0..=nv {
            for i in u0..=u1 {
                let a = phi * (i as f64 / nu as f64 - 0.5);
                s.points.push(P3::new(r * a.sin(), h * j as f64 / nv as f64, r * a.cos()));
                ids.push(if part == 0 { 17 } else { 18 });
            }
        }
        for j in 0..nv as u32 {
            for i in 0..w - 1 {
                let p = base + j * w + i;
                let (a, b, c, d) = (p, p + 1, p + w + 1, p + w);
                if part == 0 {
                    s.triangles.push([a, b, c]);
                    s.triangles.push([a, c, d]);
                } else {
                    s.triangles.push([a, c, b]);
                    s.triangles.push([a, d, c]);
                }
            }
        }
    }
    s.point_data.set(DataArray::int32("VertexIDs", ids));
    s
}

fn tet_volume(m: &TetMesh, t: &[u32; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| m.points[i as usize]);
    (b - a).cross(&(c - a)).dot(&(d - a)) / 6.0
}

/// Faces used by exactly one tet (sorted triples).
fn tet_boundary(m: &TetMesh) -> Vec<[u32; 3]> {
    let mut count: BTreeMap<[u32; 3], usize> = BTreeMap::new();
    for t in &m.tets {
        for f in [[t[0], t[1], t[2]], [t[0], t[1], t[3]], [t[0], t[2], t[3]], [t[1], t[2], t[3]]] {
            let mut f = f;
            f.sort_unstable();
            *count.entry(f).or_default() += 1;
        }
    }
    assert!(count.values().all(|&c| c <= 2), "a face is shared by more than two tets: not conforming");
    count.into_iter().filter(|(_, c)| *c == 1).map(|(f, _)| f).collect()
}

#[test]
fn curved_plate_shell_is_closed_positive_and_exact() {
    let s = curved_plate(10.0, 1.2, 6.0, 24, 12);
    let area = SurfaceMetrics::of(&s).area;
    for (t, layers) in [(0.5, 1), (0.8, 3)] {
        let shell = extrude_leaflet_shell(&s, &ShellParams { thickness: t, layers, ..Default::default() }).unwrap();
        assert_eq!(shell.welded_points, 13, "the seam column has nv+1 = 13 duplicated points");
        assert_eq!(shell.components, 1);
        assert_eq!(shell.thinned_points, 0, "a smooth plate needs no thinning");
        let m = &shell.mesh;
        assert_eq!(m.tets.len(), 3 * layers * s.triangles.len());
        assert!(m.tets.iter().all(|t| tet_volume(m, t) > 0.0), "all tets positive");
        let vol: f64 = m.tets.iter().map(|t| tet_volume(m, t)).sum();
        // Symmetric extrusion of a cylinder: (R+t/2)² − (R−t/2)² = 2Rt, i.e. exactly area × t up to chords.
        assert!((vol - area * t).abs() / (area * t) < 0.01, "volume {vol} vs area·t {}", area * t);
        // The labelled boundary surface is exactly the tet boundary, closed and outward wound.
        let mut mine: Vec<[u32; 3]> = shell
            .boundary
            .triangles
            .iter()
            .map(|f| {
                let mut f = *f;
                f.sort_unstable();
                f
            })
            .collect();
        mine.sort_unstable();
        assert_eq!(mine, tet_boundary(m));
        let bm = SurfaceMetrics::of(&shell.boundary);
        assert_eq!(bm.boundary_edges, 0);
        assert_eq!(bm.nonmanifold_edges, 0);
        assert_eq!(bm.misoriented_edges, 0);
        assert!((bm.volume - vol).abs() < 1e-9 * vol, "boundary encloses the tets: {} vs {vol}", bm.volume);
        // Labels: top facets 17 on the left half and 18 on the right half, everything else 20.
        let lab = shell.boundary.cell_data.get("SideLabel").unwrap().values.to_i64_vec();
        let n17 = lab.iter().filter(|&&l| l == LABEL_ANTERIOR as i64).count();
        let n18 = lab.iter().filter(|&&l| l == LABEL_POSTERIOR as i64).count();
        let n20 = lab.iter().filter(|&&l| l == LABEL_LOWER as i64).count();
        assert_eq!(n17 + n18, s.triangles.len());
        assert_eq!(n17, n18);
        assert_eq!(n20, s.triangles.len() + 2 * layers * 2 * (24 + 12));
        // Upper (atrial) facets face away from the cylinder axis: the halves were wound oppositely, so this
        // only holds if orientation was unified. Without landmarks the first component's winding is kept
        // (outward, +radial here).
        for (f, &l) in shell.boundary.triangles.iter().zip(&lab) {
            if l != LABEL_LOWER as i64 {
                let [a, b, c] = f.map(|i| m.points[i as usize]);
                let n = (b - a).cross(&(c - a));
                let mid = (a.coords + b.coords + c.coords) / 3.0;
                let radial = nalgebra::Vector3::new(mid.x, 0.0, mid.z);
                assert!(n.dot(&radial) > 0.0);
            }
        }
        let vids = m.point_data.get("VertexIDs").unwrap();
        assert_eq!(vids.tuples(), m.points.len());
    }
}

#[test]
fn shell_is_deterministic_across_thread_counts() {
    let s = curved_plate(8.0, 1.0, 4.0, 16, 8);
    let p = ShellParams { thickness: 0.6, layers: 2, ..Default::default() };
    let a = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| extrude_leaflet_shell(&s, &p).unwrap());
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| extrude_leaflet_shell(&s, &p).unwrap());
    assert_eq!(a, b);
}

#[test]
fn bad_inputs_are_errors() {
    let s = curved_plate(8.0, 1.0, 4.0, 8, 4);
    let e = extrude_leaflet_shell(&s, &ShellParams { thickness: 0.0, ..Default::default() }).unwrap_err();
    assert_eq!(e.code(), "E421");
    let e = extrude_leaflet_shell(&s, &ShellParams { layers: 0, ..Default::default() }).unwrap_err();
    assert_eq!(e.code(), "E421");
    // Thicker than the curvature radius (8 mm): the inner offset would fold over; the shell is thinned
    // locally (graded) instead, and every tet stays positive.
    let thick = extrude_leaflet_shell(&s, &ShellParams { thickness: 40.0, layers: 1, ..Default::default() }).unwrap();
    assert!(thick.thinned_points > 0 && thick.min_thickness_scale < 1.0);
    assert!(thick.mesh.tets.iter().all(|t| tet_volume(&thick.mesh, t) > 0.0));
    // A doubled-back pair of triangles (a flat "pillow"): the point normals vanish.
    let pillow = TriSurface {
        points: vec![P3::new(0.0, 0.0, 0.0), P3::new(1.0, 0.0, 0.0), P3::new(0.0, 1.0, 0.0)],
        triangles: vec![[0, 1, 2], [1, 0, 2]],
        ..Default::default()
    };
    assert_eq!(extrude_leaflet_shell(&pillow, &ShellParams::default()).unwrap_err().code(), "E425");
    // A fin: three triangles on one edge.
    let fin = TriSurface {
        points: vec![
            P3::new(0.0, 0.0, 0.0),
            P3::new(1.0, 0.0, 0.0),
            P3::new(0.0, 1.0, 0.0),
            P3::new(0.0, -1.0, 0.0),
            P3::new(0.0, 0.0, 1.0),
        ],
        triangles: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        ..Default::default()
    };
    assert_eq!(extrude_leaflet_shell(&fin, &ShellParams::default()).unwrap_err().code(), "E423");
    assert_eq!(extrude_leaflet_shell(&TriSurface::default(), &ShellParams::default()).unwrap_err().code(), "E422");
}
