//! Closest point on a triangle surface and ray casting, accelerated by a BVH.

use rayon::prelude::*;

use super::bvh::Bvh;
use super::primitives::{closest_point_on_triangle, ray_triangle};
use super::QueryError;
use crate::model::{TriSurface, P3, V3};

/// The closest point of a surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestHit {
    /// The closest point on the surface \[mm\].
    pub point: P3,
    /// Index of the triangle containing it (lowest index on exact ties).
    pub triangle: u32,
    /// Barycentric coordinates w.r.t. the triangle's vertices in their stored order.
    pub bary: [f64; 3],
    /// Squared distance from the query point \[mm²\].
    pub dist2: f64,
}

/// The first intersection of a ray with the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Ray parameter: the hit is at `origin + t·dir`.
    pub t: f64,
    /// Hit triangle (lowest index on exact ties).
    pub triangle: u32,
    /// Barycentric coordinates of the hit.
    pub bary: [f64; 3],
    /// The hit point \[mm\].
    pub point: P3,
}

/// Closest-point and ray queries on a fixed triangle surface. Build once (O(n log n)), query many times;
/// results do not depend on thread count.
#[derive(Debug, Clone)]
pub struct SurfaceLocator {
    bvh: Bvh,
    /// Triangle corners in leaf order (cache-friendly traversal).
    corners: Vec<[P3; 3]>,
    /// Absolute slack \[mm\] on box pruning: a computed closest point may lie a few ulps outside its triangle's
    /// box, so a box is skipped only when it is farther than the best distance plus this margin. Without it,
    /// exact ties (shared edges, duplicate triangles) could resolve differently from the brute force.
    slack: f64,
}

/// Check indices and coordinates of the triangles a query structure will use.
pub(crate) fn checked_corners(s: &TriSurface) -> Result<Vec<[P3; 3]>, QueryError> {
    if s.triangles.is_empty() {
        return Err(QueryError::NoTriangles);
    }
    let n = s.points.len();
    for (i, p) in s.points.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(QueryError::NonFinitePoint { point: i as u32 });
        }
    }
    s.triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut c = [P3::origin(); 3];
            for k in 0..3 {
                let v = tri[k] as usize;
                if v >= n {
                    return Err(QueryError::IndexOutOfRange { triangle: t as u32, index: tri[k], points: n });
                }
                c[k] = s.points[v];
            }
            Ok(c)
        })
        .collect()
}

pub(crate) fn corner_boxes(corners: &[[P3; 3]]) -> Vec<([f64; 3], [f64; 3])> {
    corners
        .iter()
        .map(|c| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in c {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            (lo, hi)
        })
        .collect()
}

impl SurfaceLocator {
    /// Build the locator over the surface's triangles (polylines and vertex cells are ignored).
    ///
    /// Errors: no triangles, a non-finite coordinate, or a triangle index out of range.
    pub fn new(surface: &TriSurface) -> Result<Self, QueryError> {
        let corners = checked_corners(surface)?;
        let bvh = Bvh::build(&corner_boxes(&corners));
        let corners: Vec<[P3; 3]> = bvh.order.iter().map(|&t| corners[t as usize]).collect();
        let scale = corners.iter().flatten().map(|p| p.coords.amax()).fold(0.0, f64::max);
        Ok(SurfaceLocator { bvh, corners, slack: 1e-12 * scale.max(1e-300) })
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.corners.len()
    }

    /// Exact closest point on the surface to `p`.
    pub fn closest_point(&self, p: &P3) -> ClosestHit {
        // Always Some: the bound is infinite and the surface is non-empty.
        self.search(p, f64::INFINITY).expect("non-empty locator")
    }

    /// Closest point if it lies within `max_dist` of `p` (inclusive), else `None`.
    pub fn closest_point_within(&self, p: &P3, max_dist: f64) -> Option<ClosestHit> {
        if !(max_dist >= 0.0) {
            return None;
        }
        self.search(p, max_dist * max_dist)
    }

    /// Closest points for many query points, in parallel; output order equals input order.
    pub fn closest_points(&self, ps: &[P3]) -> Vec<ClosestHit> {
        ps.par_iter().with_min_len(256).map(|p| self.closest_point(p)).collect()
    }

    fn search(&self, p: &P3, bound2: f64) -> Option<ClosestHit> {
        let q = [p.x, p.y, p.z];
        let mut best: Option<ClosestHit> = None;
        let mut best_d2 = bound2;
        let bound = |d2: f64| {
            let r = d2.sqrt() + self.slack;
            r * r
        };
        let mut prune2 = bound(bound2);
        let nodes = &self.bvh.nodes;
        // Fixed-size stack: depth is O(log n) for SAH/median trees; 128 slots cover any tree this build makes
        // (each level pushes at most one deferred sibling).
        let mut stack = [(0u32, 0.0f64); 128];
        let mut sp = 1usize;
        stack[0] = (0, nodes[0].dist2(&q));
        while sp > 0 {
            sp -= 1;
            let (ni, bd) = stack[sp];
            // Boxes within the best distance (plus slack) are kept, so exact ties resolve by triangle index.
            if bd > prune2 {
                continue;
            }
            let node = &nodes[ni as usize];
            if node.is_leaf() {
                let s = node.start_or_right as usize;
                for slot in s..s + node.count as usize {
                    let [a, b, c] = &self.corners[slot];
                    let (pt, bary) = closest_point_on_triangle(p, a, b, c);
                    let d2 = (pt - p).norm_squared();
                    let tri = self.bvh.order[slot];
                    let better = match &best {
                        None => d2 <= best_d2,
                        Some(h) => d2 < h.dist2 || (d2 == h.dist2 && tri < h.triangle),
                    };
                    if better {
                        best_d2 = d2;
                        prune2 = bound(d2);
                        best = Some(ClosestHit { point: pt, triangle: tri, bary, dist2: d2 });
                    }
                }
            } else {
                let l = ni + 1;
                let r = node.start_or_right;
                let dl = nodes[l as usize].dist2(&q);
                let dr = nodes[r as usize].dist2(&q);
                // Push the farther child first so the nearer one is explored first.
                let (first, second) = if dl <= dr { ((l, dl), (r, dr)) } else { ((r, dr), (l, dl)) };
                if second.1 <= prune2 {
                    stack[sp] = second;
                    sp += 1;
                }
                if first.1 <= prune2 {
                    stack[sp] = first;
                    sp += 1;
                }
            }
        }
        best
    }

    /// First hit of the ray `origin + t·dir`, `0 ≤ t ≤ t_max` (use `f64::INFINITY` for an unbounded ray;
    /// a segment from `a` to `b` is `origin = a`, `dir = b − a`, `t_max = 1`).
    pub fn ray_cast(&self, origin: &P3, dir: &V3, t_max: f64) -> Option<RayHit> {
        let inv = [1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z];
        let o = [origin.x, origin.y, origin.z];
        let nodes = &self.bvh.nodes;
        let mut best: Option<RayHit> = None;
        let mut tmax = t_max;
        let mut stack = vec![0u32];
        while let Some(ni) = stack.pop() {
            let node = &nodes[ni as usize];
            // Relative slack so that hits at exactly the current best `t` are still examined (index ties).
            if !slab(&o, &inv, node, tmax * (1.0 + 1e-12)) {
                continue;
            }
            if node.is_leaf() {
                let s = node.start_or_right as usize;
                for slot in s..s + node.count as usize {
                    let [a, b, c] = &self.corners[slot];
                    if let Some((t, bary)) = ray_triangle(origin, dir, a, b, c) {
                        let tri = self.bvh.order[slot];
                        let better = t <= tmax
                            && match &best {
                                None => true,
                                Some(h) => t < h.t || (t == h.t && tri < h.triangle),
                            };
                        if better {
                            tmax = t;
                            best = Some(RayHit { t, triangle: tri, bary, point: origin + dir * t });
                        }
                    }
                }
            } else {
                stack.push(node.start_or_right);
                stack.push(ni + 1);
            }
        }
        best
    }
}

/// Ray–box slab test on `[0, tmax]`.
fn slab(o: &[f64; 3], inv: &[f64; 3], n: &super::bvh::Node, tmax: f64) -> bool {
    let mut t0 = 0.0f64;
    let mut t1 = tmax;
    for k in 0..3 {
        let mut a = (n.lo[k] - o[k]) * inv[k];
        let mut b = (n.hi[k] - o[k]) * inv[k];
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        // NaN (0·∞ when the origin lies on a slab plane of an axis-parallel ray) must not reject the box.
        if a.is_nan() || b.is_nan() {
            continue;
        }
        t0 = t0.max(a);
        t1 = t1.min(b);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// Brute-force closest point (every triangle, lowest index on ties): the reference for tests.
pub fn closest_point_brute_force(surface: &TriSurface, p: &P3) -> Option<ClosestHit> {
    let mut best: Option<ClosestHit> = None;
    for (t, tri) in surface.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|v| surface.points[v as usize]);
        let (pt, bary) = closest_point_on_triangle(p, &a, &b, &c);
        let d2 = (pt - p).norm_squared();
        if best.as_ref().is_none_or(|h| d2 < h.dist2) {
            best = Some(ClosestHit { point: pt, triangle: t as u32, bary, dist2: d2 });
        }
    }
    best
}
