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
        Ok(Self::build_over(points, (0..points.len() as u32).collect()))
    }

    /// Build over the points `ids` of `points` only (e.g. the boundary vertices of a volume mesh, or the
    /// labelled points of a surface), in O(m log m) for m ids. Results are indices into `points`, ordered and
    /// tie-broken by that index exactly as for [`PointIndex::new`] on the selected points. `ids` is a set:
    /// order and repetitions do not matter. Errors on an id out of range or a non-finite selected point
    /// (the others are never read).
    pub fn with_subset(points: &[P3], ids: &[u32]) -> Result<Self, QueryError> {
        let mut ids = ids.to_vec();
        // Sorted, unique ids: the tree depends only on the set, and k-nearest never repeats a point.
        ids.sort_unstable();
        ids.dedup();
        for &i in &ids {
            let Some(p) = points.get(i as usize) else {
                return Err(QueryError::SubsetIndexOutOfRange { index: i, points: points.len() });
            };
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(QueryError::NonFinitePoint { point: i });
            }
        }
        Ok(Self::build_over(points, ids))
    }

    /// The tree over `points[ids]` (validated by the caller).
    fn build_over(points: &[P3], mut ids: Vec<u32>) -> Self {
        let mut nodes = Vec::new();
        if !ids.is_empty() {
            build(points, &mut ids, 0, &mut nodes);
        }
        let pts = ids.iter().map(|&i| {
            let p = points[i as usize];
            [p.x, p.y, p.z]
        });
        PointIndex { nodes, pts: pts.collect(), ids }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    /// Brute force over the subset: sorted by (distance, original index).
    fn subset_brute_force(points: &[P3], ids: &[u32], q: &P3) -> Vec<(u32, f64)> {
        let mut all: Vec<(f64, u32)> = ids.iter().map(|&i| ((points[i as usize] - q).norm_squared(), i)).collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        all.dedup_by_key(|e| e.1);
        all.into_iter().map(|(d2, i)| (i, d2.sqrt())).collect()
    }

    #[test]
    fn subset_index_equals_brute_force_with_ties() {
        let mut s = 3u64;
        // Half the points on an integer grid, so exact distance ties and duplicate coordinates occur.
        let pts: Vec<P3> = (0..600)
            .map(|i| {
                let p = P3::new(lcg(&mut s) * 8.0, lcg(&mut s) * 8.0, lcg(&mut s) * 2.0);
                if i % 2 == 0 {
                    P3::new(p.x.round(), p.y.round(), p.z.round())
                } else {
                    p
                }
            })
            .collect();
        // An unsorted selection with repetitions (the set semantics must hide both).
        let mut ids: Vec<u32> = (0..600u32).filter(|i| i % 3 != 1).rev().collect();
        ids.extend([0, 5, 5, 597]);
        let idx = PointIndex::with_subset(&pts, &ids).unwrap();
        assert_eq!(idx.len(), 400);
        for _ in 0..300 {
            let q =
                P3::new((lcg(&mut s) * 10.0 - 1.0).round(), (lcg(&mut s) * 10.0 - 1.0).round(), lcg(&mut s).round());
            let bf = subset_brute_force(&pts, &ids, &q);
            assert_eq!(idx.nearest(&q), bf.first().copied());
            assert_eq!(idx.k_nearest(&q, 7), bf[..7].to_vec());
            let within: Vec<(u32, f64)> =
                bf.iter().copied().filter(|&(i, _)| (pts[i as usize] - q).norm_squared() <= 1.5 * 1.5).collect();
            assert_eq!(idx.within_radius(&q, 1.5), within);
        }
        // The full subset gives the same answers as `new`.
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let (a, b) = (PointIndex::with_subset(&pts, &all).unwrap(), PointIndex::new(&pts).unwrap());
        let q = P3::new(3.0, 4.0, 1.0);
        assert_eq!(a.k_nearest(&q, 20), b.k_nearest(&q, 20));
    }

    #[test]
    fn subset_index_checks_only_selected_points() {
        let pts = vec![P3::new(0.0, 0.0, 0.0), P3::new(f64::NAN, 0.0, 0.0), P3::new(2.0, 0.0, 0.0)];
        // The NaN point is not selected, so it is never read.
        let idx = PointIndex::with_subset(&pts, &[2, 0]).unwrap();
        assert_eq!(idx.nearest(&P3::new(1.5, 0.0, 0.0)), Some((2, 0.5)));
        // Equidistant from 0 and 2: the lower index wins.
        assert_eq!(idx.nearest(&P3::new(1.0, 0.0, 0.0)), Some((0, 1.0)));
        assert_eq!(PointIndex::with_subset(&pts, &[0, 1]).unwrap_err(), QueryError::NonFinitePoint { point: 1 });
        let e = PointIndex::with_subset(&pts, &[0, 3]).unwrap_err();
        assert_eq!(e.code(), "Q104");
        assert!(e.to_string().contains("point 3") && e.to_string().contains("3 points"), "{e}");
        assert!(PointIndex::with_subset(&pts, &[]).unwrap().nearest(&P3::origin()).is_none());
    }
}
