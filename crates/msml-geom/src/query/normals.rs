//! Triangle and point normals with deterministic, consistent orientation.
//!
//! Orientation works per edge-connected component: a breadth-first search seeded at the component's lowest
//! triangle flips neighbours across manifold edges (exactly two incident triangles) so that they traverse the
//! shared edge in opposite directions. Closed components are then flipped as a whole to make their signed
//! volume positive (outward normals); open components can be turned towards a reference direction.

use std::collections::VecDeque;

use crate::model::{TriSurface, P3, V3};
use crate::topology::EdgeMap;

/// Unit normal of every triangle following its winding (zero vector for degenerate triangles).
pub fn triangle_normals(s: &TriSurface) -> Vec<V3> {
    s.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| s.points[v as usize]);
            let n = (b - a).cross(&(c - a));
            let l = n.norm();
            if l > 0.0 {
                n / l
            } else {
                V3::zeros()
            }
        })
        .collect()
}

/// Angle-weighted point normals (Thürmer–Wüthrich) from the triangle windings; zero for unused points.
pub fn point_normals(s: &TriSurface) -> Vec<V3> {
    let tn = triangle_normals(s);
    let mut acc = vec![V3::zeros(); s.points.len()];
    for (t, tri) in s.triangles.iter().enumerate() {
        let p: [P3; 3] = tri.map(|v| s.points[v as usize]);
        for k in 0..3 {
            let e1 = p[(k + 1) % 3] - p[k];
            let e2 = p[(k + 2) % 3] - p[k];
            let den = e1.norm() * e2.norm();
            if den > 0.0 {
                let ang = (e1.dot(&e2) / den).clamp(-1.0, 1.0).acos();
                acc[tri[k] as usize] += tn[t] * ang;
            }
        }
    }
    acc.into_iter()
        .map(|n| {
            let l = n.norm();
            if l > 0.0 {
                n / l
            } else {
                n
            }
        })
        .collect()
}

/// What [`orient_consistently`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationReport {
    /// Edge-connected component of every triangle (numbered by lowest triangle index).
    pub component: Vec<u32>,
    /// Per component: true when it has no boundary and no non-manifold edge.
    pub closed: Vec<bool>,
    /// Triangles whose winding was reversed.
    pub flipped: Vec<u32>,
    /// Manifold edges whose two triangles still agree in direction after the search (non-orientable
    /// surfaces such as a Möbius strip leave at least one).
    pub conflicting_edges: Vec<[u32; 2]>,
}

impl OrientationReport {
    /// Number of components.
    pub fn num_components(&self) -> usize {
        self.closed.len()
    }
}

/// True when triangle `t` traverses `a → b`.
fn has_directed(t: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
}

fn flip(t: &mut [u32; 3]) {
    t.swap(1, 2);
}

/// Make windings consistent per component and closed components outward. Deterministic: seeds are the
/// lowest unvisited triangles, neighbours are visited in ascending edge order.
pub fn orient_consistently(s: &mut TriSurface) -> OrientationReport {
    let n = s.triangles.len();
    let em = EdgeMap::new(&s.triangles);
    // Triangle → its (up to 3) edge ids, for the BFS.
    let mut tri_edges = vec![Vec::with_capacity(3); n];
    for e in 0..em.len() {
        for &t in em.triangles_of(e) {
            tri_edges[t as usize].push(e as u32);
        }
    }
    let mut comp = vec![u32::MAX; n];
    let mut flipped = vec![false; n];
    let mut closed = Vec::new();
    let mut queue = VecDeque::new();
    for seed in 0..n {
        if comp[seed] != u32::MAX {
            continue;
        }
        let c = closed.len() as u32;
        closed.push(true);
        comp[seed] = c;
        queue.push_back(seed as u32);
        while let Some(t) = queue.pop_front() {
            for &e in &tri_edges[t as usize] {
                let inc = em.triangles_of(e as usize);
                if inc.len() != 2 {
                    closed[c as usize] = false;
                    // Non-manifold fans still belong to the component but do not propagate orientation.
                    for &u in inc {
                        if comp[u as usize] == u32::MAX {
                            comp[u as usize] = c;
                            queue.push_back(u);
                        }
                    }
                    continue;
                }
                let u = if inc[0] == t { inc[1] } else { inc[0] };
                if comp[u as usize] != u32::MAX {
                    continue;
                }
                comp[u as usize] = c;
                let [a, b] = em.edges[e as usize];
                let tt = s.triangles[t as usize];
                let ut = s.triangles[u as usize];
                if has_directed(&tt, a, b) == has_directed(&ut, a, b) {
                    flip(&mut s.triangles[u as usize]);
                    flipped[u as usize] = !flipped[u as usize];
                }
                queue.push_back(u);
            }
        }
    }
    // Closed components: outward (positive signed volume about the component's first vertex).
    let nc = closed.len();
    let mut vol = vec![0.0; nc];
    let mut origin = vec![None::<P3>; nc];
    for (t, tri) in s.triangles.iter().enumerate() {
        let c = comp[t] as usize;
        let o = *origin[c].get_or_insert(s.points[tri[0] as usize]);
        let [a, b, cc] = tri.map(|v| s.points[v as usize] - o);
        vol[c] += a.dot(&b.cross(&cc));
    }
    for t in 0..n {
        let c = comp[t] as usize;
        if closed[c] && vol[c] < 0.0 {
            flip(&mut s.triangles[t]);
            flipped[t] = !flipped[t];
        }
    }
    let conflicting_edges = conflicts(s, &em);
    OrientationReport {
        component: comp,
        closed,
        flipped: (0..n as u32).filter(|&t| flipped[t as usize]).collect(),
        conflicting_edges,
    }
}

fn conflicts(s: &TriSurface, em: &EdgeMap) -> Vec<[u32; 2]> {
    (0..em.len())
        .filter(|&e| {
            let inc = em.triangles_of(e);
            let [a, b] = em.edges[e];
            inc.len() == 2
                && has_directed(&s.triangles[inc[0] as usize], a, b)
                    == has_directed(&s.triangles[inc[1] as usize], a, b)
        })
        .map(|e| em.edges[e])
        .collect()
}

/// Orient consistently (see [`orient_consistently`]), then flip every component — open or closed — whose
/// area-weighted mean normal has a negative component along `axis` (e.g. the atrial axis for mitral
/// leaflets, so that `mean normal · axis > 0`). Returns the report (with `flipped` covering both steps).
pub fn orient_towards(s: &mut TriSurface, axis: &V3) -> OrientationReport {
    let mut rep = orient_consistently(s);
    let nc = rep.num_components();
    let mut mean = vec![V3::zeros(); nc];
    for (t, tri) in s.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|v| s.points[v as usize]);
        mean[rep.component[t] as usize] += (b - a).cross(&(c - a));
    }
    let mut flipped = vec![false; s.triangles.len()];
    for &t in &rep.flipped {
        flipped[t as usize] = true;
    }
    for t in 0..s.triangles.len() {
        if mean[rep.component[t] as usize].dot(axis) < 0.0 {
            flip(&mut s.triangles[t]);
            flipped[t] = !flipped[t];
        }
    }
    rep.flipped = (0..s.triangles.len() as u32).filter(|&t| flipped[t as usize]).collect();
    rep
}

/// Area-weighted mean unit normal of each component given per-triangle labels (`None` for zero area).
pub fn component_mean_normals(s: &TriSurface, component: &[u32], num_components: usize) -> Vec<Option<V3>> {
    let mut mean = vec![V3::zeros(); num_components];
    for (t, tri) in s.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|v| s.points[v as usize]);
        mean[component[t] as usize] += (b - a).cross(&(c - a));
    }
    mean.into_iter().map(|m| if m.norm() > 0.0 { Some(m.normalize()) } else { None }).collect()
}
