//! Structured tetrahedral meshes for verification tests and benchmarks: boxes (Kuhn subdivision, 6 tets
//! per hexahedron, conforming), a thick spherical-shell octant, and a thin curved shell (P0067-like).

use crate::mesh::{boundary_faces, tet_volume6};

/// Nodes and positively oriented tets.
#[derive(Debug, Clone)]
pub struct TetGrid {
    /// Node coordinates.
    pub nodes: Vec<[f64; 3]>,
    /// Tets (positive orientation).
    pub tets: Vec<[usize; 4]>,
}

impl TetGrid {
    /// Boundary facets labelled by `classify(centroid, outward unit normal)`; facets for which it returns
    /// `None` are left out.
    pub fn facets(&self, classify: impl Fn([f64; 3], [f64; 3]) -> Option<i32>) -> Vec<([usize; 3], i32)> {
        boundary_faces(&self.nodes, &self.tets)
            .into_iter()
            .filter_map(|f| {
                let p = [self.nodes[f[0]], self.nodes[f[1]], self.nodes[f[2]]];
                let c = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
                let e1 = [0, 1, 2].map(|k| p[1][k] - p[0][k]);
                let e2 = [0, 1, 2].map(|k| p[2][k] - p[0][k]);
                let n = crate::mesh::cross(e1, e2);
                let l = crate::mesh::dot(n, n).sqrt();
                classify(c, [n[0] / l, n[1] / l, n[2] / l]).map(|m| (f, m))
            })
            .collect()
    }
}

fn orient(nodes: &[[f64; 3]], t: [usize; 4]) -> [usize; 4] {
    if tet_volume6([nodes[t[0]], nodes[t[1]], nodes[t[2]], nodes[t[3]]]) < 0.0 {
        [t[0], t[2], t[1], t[3]]
    } else {
        t
    }
}

/// Structured grid on [0,lx]×[0,ly]×[0,lz] mapped through `map`, `n` cells per axis, 6 tets per cell.
/// Node (i, j, k) has index `(k·(ny+1) + j)·(nx+1) + i`.
pub fn mapped_box(n: [usize; 3], size: [f64; 3], map: impl Fn([f64; 3]) -> [f64; 3]) -> TetGrid {
    let [nx, ny, nz] = n;
    let id = |i: usize, j: usize, k: usize| (k * (ny + 1) + j) * (nx + 1) + i;
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(map([
                    size[0] * i as f64 / nx as f64,
                    size[1] * j as f64 / ny as f64,
                    size[2] * k as f64 / nz as f64,
                ]));
            }
        }
    }
    const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for p in PERMS {
                    let mut c = [i, j, k];
                    let mut t = [id(c[0], c[1], c[2]), 0, 0, 0];
                    for (s, &axis) in p.iter().enumerate() {
                        c[axis] += 1;
                        t[s + 1] = id(c[0], c[1], c[2]);
                    }
                    tets.push(orient(&nodes, t));
                }
            }
        }
    }
    TetGrid { nodes, tets }
}

/// Box [0,lx]×[0,ly]×[0,lz] with `n` cells per axis.
pub fn box_mesh(n: [usize; 3], size: [f64; 3]) -> TetGrid {
    mapped_box(n, size, |p| p)
}

/// Octant of a thick spherical shell a ≤ r ≤ b, x, y, z ≥ 0: the spherical triangle is subdivided into
/// `n_surface²` triangles (barycentric grid on the flat triangle e_x e_y e_z, projected radially), with
/// `n_radial` layers; each prism is split into 3 tets by the global-index rule (conforming).
pub fn sphere_octant(a: f64, b: f64, n_surface: usize, n_radial: usize) -> TetGrid {
    let ns = n_surface;
    // Surface nodes (i, j) with i + j ≤ ns: direction ∝ (ns − i − j, i, j).
    let mut surf = Vec::new();
    let mut sid = vec![vec![usize::MAX; ns + 1]; ns + 1];
    for i in 0..=ns {
        for j in 0..=(ns - i) {
            let d = [(ns - i - j) as f64, i as f64, j as f64];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            sid[i][j] = surf.len();
            surf.push([d[0] / l, d[1] / l, d[2] / l]);
        }
    }
    let m = surf.len();
    let mut nodes = Vec::with_capacity(m * (n_radial + 1));
    for l in 0..=n_radial {
        let r = a + (b - a) * l as f64 / n_radial as f64;
        for d in &surf {
            nodes.push([r * d[0], r * d[1], r * d[2]]);
        }
    }
    let mut tris = Vec::new();
    for i in 0..ns {
        for j in 0..(ns - i) {
            tris.push([sid[i][j], sid[i + 1][j], sid[i][j + 1]]);
            if i + j + 1 < ns {
                tris.push([sid[i + 1][j], sid[i + 1][j + 1], sid[i][j + 1]]);
            }
        }
    }
    let mut tets = Vec::new();
    for l in 0..n_radial {
        for t in &tris {
            let mut s = *t;
            s.sort_unstable();
            let lo = |v: usize| l * m + v;
            let hi = |v: usize| (l + 1) * m + v;
            let (p, q, r) = (s[0], s[1], s[2]);
            for tet in [[lo(p), lo(q), lo(r), hi(r)], [lo(p), lo(q), hi(q), hi(r)], [lo(p), hi(p), hi(q), hi(r)]] {
                tets.push(orient(&nodes, tet));
            }
        }
    }
    TetGrid { nodes, tets }
}

/// Thin curved shell (a cylindrical patch of radius `radius`, angle `angle`, height `height`,
/// thickness `thickness`) with `n = [n_angle, n_height, n_thickness]` cells; mimics a leaflet mesh.
pub fn curved_shell(n: [usize; 3], radius: f64, angle: f64, height: f64, thickness: f64) -> TetGrid {
    mapped_box(n, [1.0, 1.0, 1.0], |p| {
        let th = angle * (p[0] - 0.5);
        let r = radius + thickness * (p[2] - 0.5);
        [r * th.sin(), height * p[1], r * th.cos()]
    })
}
