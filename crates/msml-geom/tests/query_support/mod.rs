//! Generated test meshes shared by the `query_*` tests.
#![allow(dead_code)]

use msml_geom::{TetMesh, TriSurface, P3};

/// Unit icosphere (outward, CCW) after `level` 4:1 subdivisions, vertices projected to radius 1.
pub fn icosphere(level: usize) -> TriSurface {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts: Vec<P3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| P3::from(nalgebra::Vector3::from(*p).normalize()))
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid = std::collections::BTreeMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut m = |a: u32, b: u32, pts: &mut Vec<P3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = nalgebra::center(&pts[a as usize], &pts[b as usize]);
                pts.push(P3::from(p.coords.normalize()));
                (pts.len() - 1) as u32
            })
        };
        for [a, b, c] in tris {
            let ab = m(a, b, &mut pts);
            let bc = m(b, c, &mut pts);
            let ca = m(c, a, &mut pts);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    TriSurface { points: pts, triangles: tris, ..Default::default() }
}

/// Torus with major radius `r0`, minor radius `r1`, `nu × nv` quads split into triangles (outward).
pub fn torus(r0: f64, r1: f64, nu: usize, nv: usize) -> TriSurface {
    let mut pts = Vec::new();
    for i in 0..nu {
        let u = 2.0 * std::f64::consts::PI * i as f64 / nu as f64;
        for j in 0..nv {
            let v = 2.0 * std::f64::consts::PI * j as f64 / nv as f64;
            let rr = r0 + r1 * v.cos();
            pts.push(P3::new(rr * u.cos(), rr * u.sin(), r1 * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut tris = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    TriSurface { points: pts, triangles: tris, ..Default::default() }
}

/// Tiny deterministic generator for test data (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f()
    }
}

/// The cube [-1,1]³ as a closed outward surface with `n × n` cells per face whose interior grid vertices are
/// moved randomly *within the face plane* and whose quad diagonals are chosen randomly: the shape stays an
/// exact cube while the triangulation is irregular.
pub fn random_cube(n: usize, rng: &mut Rng) -> TriSurface {
    let mut pts: Vec<P3> = Vec::new();
    let mut index = std::collections::BTreeMap::new();
    let mut tris = Vec::new();
    // Each face: fixed axis k with sign s; in-plane axes (u, v) chosen so u × v = s·e_k (outward CCW).
    for k in 0..3 {
        for s in [-1.0f64, 1.0] {
            let (u, v) = if s > 0.0 { ((k + 1) % 3, (k + 2) % 3) } else { ((k + 2) % 3, (k + 1) % 3) };
            let mut ids = vec![vec![0u32; n + 1]; n + 1];
            for (i, row) in ids.iter_mut().enumerate() {
                for (j, slot) in row.iter_mut().enumerate() {
                    let mut a = -1.0 + 2.0 * i as f64 / n as f64;
                    let mut b = -1.0 + 2.0 * j as f64 / n as f64;
                    let interior = i > 0 && i < n && j > 0 && j < n;
                    if interior {
                        let h = 0.6 / n as f64;
                        a += rng.range(-h, h);
                        b += rng.range(-h, h);
                    }
                    let mut p = [0.0; 3];
                    p[k] = s;
                    p[u] = a;
                    p[v] = b;
                    // Shared edge/corner vertices are keyed by their exact grid position.
                    let key = if interior {
                        (k as i64 * 2 + (s > 0.0) as i64, i as i64, j as i64, 1000)
                    } else {
                        let q = |x: f64| (x * n as f64).round() as i64;
                        (q(p[0]), q(p[1]), q(p[2]), -1)
                    };
                    *slot = *index.entry(key).or_insert_with(|| {
                        pts.push(P3::new(p[0], p[1], p[2]));
                        (pts.len() - 1) as u32
                    });
                }
            }
            for i in 0..n {
                for j in 0..n {
                    let (a, b, c, d) = (ids[i][j], ids[i + 1][j], ids[i + 1][j + 1], ids[i][j + 1]);
                    if rng.f() < 0.5 {
                        tris.push([a, b, c]);
                        tris.push([a, c, d]);
                    } else {
                        tris.push([a, b, d]);
                        tris.push([b, c, d]);
                    }
                }
            }
        }
    }
    TriSurface { points: pts, triangles: tris, ..Default::default() }
}

/// The unit cube split into 6 positively oriented tets (Kuhn triangulation around the main diagonal).
pub fn kuhn_cube() -> TetMesh {
    let pts: Vec<P3> = (0..8).map(|i| P3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
    let mut tets = Vec::new();
    // Paths 0 → 7 along axis permutations.
    for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        let mut v = 0u32;
        let mut t = [0u32; 4];
        for (s, &ax) in perm.iter().enumerate() {
            v |= 1 << ax;
            t[s + 1] = v;
        }
        let p = t.map(|i| pts[i as usize]);
        if (p[1] - p[0]).cross(&(p[2] - p[0])).dot(&(p[3] - p[0])) < 0.0 {
            t.swap(2, 3);
        }
        tets.push(t);
    }
    TetMesh { points: pts, tets, ..Default::default() }
}
