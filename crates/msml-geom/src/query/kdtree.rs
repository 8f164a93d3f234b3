//! k-d tree over a point set: nearest, k nearest and radius queries with index tie-breaks.

use super::QueryError;
use crate::model::P3;

const LEAF: usize = 8;

#[derive(Debug, Clone)]
struct KdNode {
    /// Leaf: first slot; internal: index of the right child (left child is the next node).
    start_or_right: u32,
    /// Leaf: number of points; internal: 0.
    count: u32,
    axis: u8,
    split: f64,
}

/// A static k-d tree over points. Distances returned are Euclidean (not squared); equal distances are
/// ordered by point index, so results are deterministic.
#[derive(Debug, Clone)]
pub struct PointIndex {
    nodes: Vec<KdNode>,
    /// Points in leaf order.
    pts: Vec<[f64; 3]>,
    /// Original index of each slot.
    ids: Vec<u32>,
}

impl PointIndex {
    /// Build over `points` in O(n log n). Errors on a non-finite coordinate (it would poison every
    /// comparison). An empty set is allowed; queries then return nothing.
    pub fn new(points: &[P3]) -> Result<Self, QueryError> {
        for (i, p) in points.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(QueryError::NonFinitePoint { point: i as u32 });
            }
        }
        let mut ids: Vec<u32> = (0..points.len() as u32).collect();
        let mut nodes = Vec::new();
        if !points.is_empty() {
            build(points, &mut ids, 0, &mut nodes);
        }
        let pts = ids.iter().map(|&i| {
            let p = points[i as usize];
            [p.x, p.y, p.z]
        });
        Ok(PointIndex { nodes, pts: pts.collect(), ids })
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// True when no points are indexed.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The nearest point: `(index, distance)`, lowest index on ties; `None` for an empty index.
    pub fn nearest(&self, p: &P3) -> Option<(u32, f64)> {
        self.k_nearest(p, 1).into_iter().next()
    }

    /// The `k` nearest points sorted by `(distance, index)`.
    pub fn k_nearest(&self, p: &P3, k: usize) -> Vec<(u32, f64)> {
        if k == 0 || self.is_empty() {
            return Vec::new();
        }
        let q = [p.x, p.y, p.z];
        // Sorted ascending by (d2, id); at most k entries.
        let mut best: Vec<(f64, u32)> = Vec::with_capacity(k + 1);
        self.knn_rec(0, &q, k, &mut best);
        best.into_iter().map(|(d2, i)| (i, d2.sqrt())).collect()
    }

    fn knn_rec(&self, ni: usize, q: &[f64; 3], k: usize, best: &mut Vec<(f64, u32)>) {
        let n = &self.nodes[ni];
        if n.count > 0 {
            let s = n.start_or_right as usize;
            for slot in s..s + n.count as usize {
                let d2 = dist2(&self.pts[slot], q);
                let cand = (d2, self.ids[slot]);
                if best.len() == k && !less(&cand, &best[k - 1]) {
                    continue;
                }
                let pos = best.partition_point(|e| less(e, &cand));
                best.insert(pos, cand);
                best.truncate(k);
            }
            return;
        }
        let diff = q[n.axis as usize] - n.split;
        let (near, far) =
            if diff <= 0.0 { (ni + 1, n.start_or_right as usize) } else { (n.start_or_right as usize, ni + 1) };
        self.knn_rec(near, q, k, best);
        // `<=` keeps the far side when it could hold an equal-distance point with a lower index.
        if best.len() < k || diff * diff <= best[k - 1].0 {
            self.knn_rec(far, q, k, best);
        }
    }

    /// All points within distance `r` (inclusive), sorted by `(distance, index)`.
    pub fn within_radius(&self, p: &P3, r: f64) -> Vec<(u32, f64)> {
        if self.is_empty() || !(r >= 0.0) {
            return Vec::new();
        }
        let q = [p.x, p.y, p.z];
        let r2 = r * r;
        let mut out = Vec::new();
        let mut stack = vec![0usize];
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni];
            if n.count > 0 {
                let s = n.start_or_right as usize;
                for slot in s..s + n.count as usize {
                    let d2 = dist2(&self.pts[slot], &q);
                    if d2 <= r2 {
                        out.push((d2, self.ids[slot]));
                    }
                }
                continue;
            }
            let diff = q[n.axis as usize] - n.split;
            if diff <= 0.0 || diff * diff <= r2 {
                stack.push(ni + 1);
            }
            if diff >= 0.0 || diff * diff <= r2 {
                stack.push(n.start_or_right as usize);
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out.into_iter().map(|(d2, i)| (i, d2.sqrt())).collect()
    }
}

#[inline]
fn less(a: &(f64, u32), b: &(f64, u32)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

#[inline]
fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}

/// Recursive median build; left subtree holds coordinates ≤ split, right ≥ split.
fn build(points: &[P3], ids: &mut [u32], offset: usize, nodes: &mut Vec<KdNode>) -> usize {
    let me = nodes.len();
    nodes.push(KdNode { start_or_right: offset as u32, count: ids.len() as u32, axis: 0, split: 0.0 });
    if ids.len() <= LEAF {
        return me;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in ids.iter() {
        let p = &points[i as usize];
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut axis = 0;
    for k in 1..3 {
        if hi[k] - lo[k] > hi[axis] - lo[axis] {
            axis = k;
        }
    }
    let mid = ids.len() / 2;
    ids.select_nth_unstable_by(mid, |&a, &b| {
        points[a as usize][axis].total_cmp(&points[b as usize][axis]).then(a.cmp(&b))
    });
    let split = points[ids[mid] as usize][axis];
    let (l, r) = ids.split_at_mut(mid);
    build(points, l, offset, nodes);
    let ri = build(points, r, offset + mid, nodes);
    nodes[me] = KdNode { start_or_right: ri as u32, count: 0, axis: axis as u8, split };
    me
}

/// Brute-force k nearest (sorted by distance, then index): the reference for tests.
pub fn k_nearest_brute_force(points: &[P3], p: &P3, k: usize) -> Vec<(u32, f64)> {
    let mut all: Vec<(f64, u32)> = points.iter().enumerate().map(|(i, q)| ((q - p).norm_squared(), i as u32)).collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    all.truncate(k);
    all.into_iter().map(|(d2, i)| (i, d2.sqrt())).collect()
}
