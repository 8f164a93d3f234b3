//! Small, deterministic spatial indices used by the MVR algorithms: a k-d tree over points (nearest point) and a
//! bounding-volume hierarchy over triangles (closest point on a surface). Ties are broken by the lower index, so
//! results never depend on build or thread order.

use msml_geom::P3;

/// A k-d tree over a point set, answering nearest-point queries.
#[derive(Debug, Clone)]
pub struct PointTree {
    points: Vec<P3>,
    /// Point indices in tree order; node `i` of the implicit tree is the median of its range.
    order: Vec<u32>,
    /// Split axis per tree slot (same indexing as `order`).
    axis: Vec<u8>,
}

impl PointTree {
    /// Build over `points` (all of them).
    pub fn new(points: &[P3]) -> Self {
        let ids: Vec<u32> = (0..points.len() as u32).collect();
        Self::with_subset(points, ids)
    }

    /// Build over the subset `ids` of `points`; query results are indices into `points`.
    pub fn with_subset(points: &[P3], mut ids: Vec<u32>) -> Self {
        let mut axis = vec![0u8; ids.len()];
        build(points, &mut ids, &mut axis, 0);
        PointTree { points: points.to_vec(), order: ids, axis }
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True when the tree indexes no point.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The indexed point nearest to `q` and its squared distance; the lower index wins ties.
    pub fn nearest(&self, q: &P3) -> Option<(u32, f64)> {
        if self.order.is_empty() {
            return None;
        }
        let mut best = (u32::MAX, f64::INFINITY);
        self.search(q, 0, self.order.len(), &mut best);
        Some(best)
    }

    fn search(&self, q: &P3, lo: usize, hi: usize, best: &mut (u32, f64)) {
        if lo >= hi {
            return;
        }
        let mid = (lo + hi) / 2;
        let id = self.order[mid];
        let p = &self.points[id as usize];
        let d2 = (p - q).norm_squared();
        if d2 < best.1 || (d2 == best.1 && id < best.0) {
            *best = (id, d2);
        }
        let ax = self.axis[mid] as usize;
        let diff = q[ax] - p[ax];
        let (first, second) = if diff <= 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.search(q, first.0, first.1, best);
        // `<=` keeps equal-distance candidates on the far side reachable for the index tie-break.
        if diff * diff <= best.1 {
            self.search(q, second.0, second.1, best);
        }
    }
}

fn build(points: &[P3], ids: &mut [u32], axis: &mut [u8], depth: usize) {
    if ids.is_empty() {
        return;
    }
    // Split along the widest extent of this range (robust for thin, sheet-like valve data).
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in ids.iter() {
        let p = &points[i as usize];
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let ax = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])).then(b.cmp(&a))).unwrap_or(depth % 3);
    let mid = ids.len() / 2;
    ids.select_nth_unstable_by(mid, |&a, &b| points[a as usize][ax].total_cmp(&points[b as usize][ax]).then(a.cmp(&b)));
    axis[mid] = ax as u8;
    let (left, right) = ids.split_at_mut(mid);
    let (la, ra) = axis.split_at_mut(mid);
    build(points, left, la, depth + 1);
    build(points, &mut right[1..], &mut ra[1..], depth + 1);
}

/// The closest point on a triangle surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// Triangle index.
    pub triangle: u32,
    /// The closest point.
    pub point: P3,
    /// Barycentric coordinates of `point` in the triangle.
    pub bary: [f64; 3],
    /// Squared distance to the query.
    pub dist2: f64,
}

#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: P3,
    hi: P3,
}

impl Aabb {
    fn dist2(&self, q: &P3) -> f64 {
        let mut d = 0.0;
        for k in 0..3 {
            let v = if q[k] < self.lo[k] {
                self.lo[k] - q[k]
            } else if q[k] > self.hi[k] {
                q[k] - self.hi[k]
            } else {
                0.0
            };
            d += v * v;
        }
        d
    }
}

#[derive(Debug, Clone)]
enum Node {
    Leaf { bbox: Aabb, start: usize, end: usize },
    Inner { bbox: Aabb, left: usize, right: usize },
}

/// A bounding-volume hierarchy over triangles for closest-point queries (the `vtkCellLocator::FindClosestPoint`
/// of the original).
#[derive(Debug, Clone)]
pub struct TriangleLocator {
    points: Vec<P3>,
    triangles: Vec<[u32; 3]>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

const LEAF: usize = 8;

impl TriangleLocator {
    /// Build over `triangles` (indices into `points`, already validated).
    pub fn new(points: &[P3], triangles: &[[u32; 3]]) -> Self {
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let centroids: Vec<P3> = triangles
            .iter()
            .map(|t| {
                P3::from(
                    (points[t[0] as usize].coords + points[t[1] as usize].coords + points[t[2] as usize].coords) / 3.0,
                )
            })
            .collect();
        let mut loc = TriangleLocator {
            points: points.to_vec(),
            triangles: triangles.to_vec(),
            order: Vec::new(),
            nodes: Vec::new(),
        };
        if !triangles.is_empty() {
            let n = order.len();
            loc.build(&mut order, 0, n, &centroids);
        }
        loc.order = order;
        loc
    }

    fn tri_box(&self, t: u32) -> Aabb {
        let tri = self.triangles[t as usize];
        let mut lo = self.points[tri[0] as usize];
        let mut hi = lo;
        for &v in &tri[1..] {
            let p = self.points[v as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Aabb { lo, hi }
    }

    fn build(&mut self, order: &mut [u32], start: usize, end: usize, centroids: &[P3]) -> usize {
        let mut bbox = self.tri_box(order[start]);
        for &t in &order[start + 1..end] {
            let b = self.tri_box(t);
            for k in 0..3 {
                bbox.lo[k] = bbox.lo[k].min(b.lo[k]);
                bbox.hi[k] = bbox.hi[k].max(b.hi[k]);
            }
        }
        let id = self.nodes.len();
        if end - start <= LEAF {
            self.nodes.push(Node::Leaf { bbox, start, end });
            return id;
        }
        self.nodes.push(Node::Leaf { bbox, start, end }); // placeholder
        let ext = bbox.hi - bbox.lo;
        let ax = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = (start + end) / 2;
        order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            centroids[a as usize][ax].total_cmp(&centroids[b as usize][ax]).then(a.cmp(&b))
        });
        let left = self.build(order, start, mid, centroids);
        let right = self.build(order, mid, end, centroids);
        self.nodes[id] = Node::Inner { bbox, left, right };
        id
    }

    /// The closest point on the surface to `q`; the lower triangle index wins exact ties.
    pub fn closest(&self, q: &P3) -> Option<ClosestPoint> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = ClosestPoint { triangle: u32::MAX, point: *q, bary: [0.0; 3], dist2: f64::INFINITY };
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            match &self.nodes[n] {
                Node::Leaf { bbox, start, end } => {
                    if bbox.dist2(q) > best.dist2 {
                        continue;
                    }
                    for &t in &self.order[*start..*end] {
                        let tri = self.triangles[t as usize];
                        let (p, bary) = closest_on_triangle(
                            q,
                            &self.points[tri[0] as usize],
                            &self.points[tri[1] as usize],
                            &self.points[tri[2] as usize],
                        );
                        let d2 = (p - q).norm_squared();
                        if d2 < best.dist2 || (d2 == best.dist2 && t < best.triangle) {
                            best = ClosestPoint { triangle: t, point: p, bary, dist2: d2 };
                        }
                    }
                }
                Node::Inner { bbox, left, right } => {
                    if bbox.dist2(q) > best.dist2 {
                        continue;
                    }
                    let dl = self.node_box(*left).dist2(q);
                    let dr = self.node_box(*right).dist2(q);
                    // Visit the nearer child first (pushed last).
                    if dl <= dr {
                        stack.push(*right);
                        stack.push(*left);
                    } else {
                        stack.push(*left);
                        stack.push(*right);
                    }
                }
            }
        }
        Some(best)
    }

    fn node_box(&self, n: usize) -> Aabb {
        match &self.nodes[n] {
            Node::Leaf { bbox, .. } | Node::Inner { bbox, .. } => *bbox,
        }
    }
}

/// Closest point on triangle (a, b, c) to p with barycentrics: msml-geom's exact point–triangle routine.
pub use msml_geom::query::closest_point_on_triangle as closest_on_triangle;

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn kd_tree_matches_brute_force() {
        let mut s = 7u64;
        let pts: Vec<P3> = (0..500).map(|_| P3::new(lcg(&mut s) * 10.0, lcg(&mut s) * 3.0, lcg(&mut s))).collect();
        let tree = PointTree::new(&pts);
        for _ in 0..200 {
            let q = P3::new(lcg(&mut s) * 12.0 - 1.0, lcg(&mut s) * 4.0, lcg(&mut s) * 2.0);
            let (i, d2) = tree.nearest(&q).unwrap();
            let (bi, bd) = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i as u32, (p - q).norm_squared()))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                .unwrap();
            assert_eq!(i, bi);
            assert_eq!(d2, bd);
        }
    }

    #[test]
    fn triangle_locator_matches_brute_force() {
        let mut s = 11u64;
        let n = 20;
        let mut pts = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                pts.push(P3::new(x * 5.0, y * 5.0, (x * 3.0).sin() * (y * 2.0).cos()));
            }
        }
        let mut tris = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let a = (j * (n + 1) + i) as u32;
                tris.push([a, a + 1, a + n as u32 + 2]);
                tris.push([a, a + n as u32 + 2, a + n as u32 + 1]);
            }
        }
        let loc = TriangleLocator::new(&pts, &tris);
        for _ in 0..300 {
            let q = P3::new(lcg(&mut s) * 7.0 - 1.0, lcg(&mut s) * 7.0 - 1.0, lcg(&mut s) * 4.0 - 2.0);
            let c = loc.closest(&q).unwrap();
            let bd = tris
                .iter()
                .map(|t| {
                    let (p, _) = closest_on_triangle(&q, &pts[t[0] as usize], &pts[t[1] as usize], &pts[t[2] as usize]);
                    (p - q).norm_squared()
                })
                .fold(f64::INFINITY, f64::min);
            assert!((c.dist2 - bd).abs() < 1e-12);
            let t = tris[c.triangle as usize];
            let rebuilt = pts[t[0] as usize].coords * c.bary[0]
                + pts[t[1] as usize].coords * c.bary[1]
                + pts[t[2] as usize].coords * c.bary[2];
            assert!((rebuilt - c.point.coords).norm() < 1e-9);
        }
    }
}
