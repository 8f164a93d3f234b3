//! A deterministic bounding-volume hierarchy over boxes: binned surface-area-heuristic splits (16 bins per
//! axis, O(n) per level, so O(n log n) overall) with a median-split fallback. Partitions are stable, so the
//! tree depends only on the input order.

/// One BVH node. Nodes are stored in depth-first pre-order: an internal node's left child is the next node.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    /// Leaf: first item in [`Bvh::order`]; internal: index of the right child.
    pub start_or_right: u32,
    /// Number of items for a leaf, 0 for an internal node.
    pub count: u32,
}

impl Node {
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
    /// Squared distance from `p` to the box (0 inside).
    #[inline]
    pub fn dist2(&self, p: &[f64; 3]) -> f64 {
        let mut d = 0.0;
        for k in 0..3 {
            let v = if p[k] < self.lo[k] {
                self.lo[k] - p[k]
            } else if p[k] > self.hi[k] {
                p[k] - self.hi[k]
            } else {
                0.0
            };
            d += v * v;
        }
        d
    }
}

/// The hierarchy: nodes plus the item permutation its leaves refer to.
#[derive(Debug, Clone)]
pub(crate) struct Bvh {
    pub nodes: Vec<Node>,
    /// Item ids in leaf order.
    pub order: Vec<u32>,
}

pub(crate) const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Build over item boxes; O(n log n) via `select_nth_unstable_by` with a total order (coordinate, then
    /// item id) so the tree is identical on every run.
    pub fn build(boxes: &[([f64; 3], [f64; 3])]) -> Bvh {
        let n = boxes.len();
        let cent: Vec<[f64; 3]> =
            boxes.iter().map(|(l, h)| [0.5 * (l[0] + h[0]), 0.5 * (l[1] + h[1]), 0.5 * (l[2] + h[2])]).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
        if n > 0 {
            build_rec(boxes, &cent, &mut order, 0, 0, &mut nodes);
        }
        Bvh { nodes, order }
    }
}

fn build_rec(
    boxes: &[([f64; 3], [f64; 3])],
    cent: &[[f64; 3]],
    order: &mut [u32],
    offset: usize,
    depth: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut clo = [f64::INFINITY; 3];
    let mut chi = [f64::NEG_INFINITY; 3];
    for &i in order.iter() {
        let (l, h) = &boxes[i as usize];
        let c = &cent[i as usize];
        for k in 0..3 {
            lo[k] = lo[k].min(l[k]);
            hi[k] = hi[k].max(h[k]);
            clo[k] = clo[k].min(c[k]);
            chi[k] = chi[k].max(c[k]);
        }
    }
    let me = nodes.len();
    nodes.push(Node { lo, hi, start_or_right: offset as u32, count: order.len() as u32 });
    if order.len() <= LEAF_SIZE {
        return me;
    }
    // Below depth 48 only median splits: bounds the depth by 48 + log2(n) < 128 (the query stack size).
    let sah = if depth < 48 { sah_split(boxes, cent, order, &clo, &chi) } else { None };
    let mid = match sah {
        Some(m) => m,
        None => {
            // Fallback (coincident centroids or no useful plane): median on the widest centroid axis.
            let mut axis = 0;
            for k in 1..3 {
                if chi[k] - clo[k] > chi[axis] - clo[axis] {
                    axis = k;
                }
            }
            let mid = order.len() / 2;
            order.select_nth_unstable_by(mid, |&a, &b| {
                cent[a as usize][axis].total_cmp(&cent[b as usize][axis]).then(a.cmp(&b))
            });
            mid
        }
    };
    let (left, right) = order.split_at_mut(mid);
    build_rec(boxes, cent, left, offset, depth + 1, nodes);
    let r = build_rec(boxes, cent, right, offset + mid, depth + 1, nodes);
    nodes[me].count = 0;
    nodes[me].start_or_right = r as u32;
    me
}

const BINS: usize = 16;

fn half_area(lo: &[f64; 3], hi: &[f64; 3]) -> f64 {
    let d = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
}

/// Choose the cheapest binned SAH plane and stably partition `order` around it; `None` if no plane separates.
fn sah_split(
    boxes: &[([f64; 3], [f64; 3])],
    cent: &[[f64; 3]],
    order: &mut [u32],
    clo: &[f64; 3],
    chi: &[f64; 3],
) -> Option<usize> {
    let mut best: Option<(f64, usize, usize)> = None; // (cost, axis, split bin)
    for axis in 0..3 {
        let ext = chi[axis] - clo[axis];
        if !(ext > 0.0) {
            continue;
        }
        let scale = BINS as f64 / ext;
        let mut blo = [[f64::INFINITY; 3]; BINS];
        let mut bhi = [[f64::NEG_INFINITY; 3]; BINS];
        let mut cnt = [0usize; BINS];
        for &i in order.iter() {
            let b = (((cent[i as usize][axis] - clo[axis]) * scale) as usize).min(BINS - 1);
            cnt[b] += 1;
            let (l, h) = &boxes[i as usize];
            for k in 0..3 {
                blo[b][k] = blo[b][k].min(l[k]);
                bhi[b][k] = bhi[b][k].max(h[k]);
            }
        }
        // Prefix (left) areas and counts for planes after bin 0..BINS-2.
        let mut left_cost = [0.0; BINS];
        let (mut lo, mut hi, mut n) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0usize);
        for b in 0..BINS - 1 {
            n += cnt[b];
            for k in 0..3 {
                lo[k] = lo[k].min(blo[b][k]);
                hi[k] = hi[k].max(bhi[b][k]);
            }
            left_cost[b] = if n > 0 { half_area(&lo, &hi) * n as f64 } else { 0.0 };
        }
        let (mut lo, mut hi, mut n) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0usize);
        for b in (1..BINS).rev() {
            n += cnt[b];
            for k in 0..3 {
                lo[k] = lo[k].min(blo[b][k]);
                hi[k] = hi[k].max(bhi[b][k]);
            }
            let nl: usize = cnt[..b].iter().sum();
            if n == 0 || nl == 0 {
                continue;
            }
            let cost = left_cost[b - 1] + half_area(&lo, &hi) * n as f64;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, b));
            }
        }
    }
    let (_, axis, split) = best?;
    let scale = BINS as f64 / (chi[axis] - clo[axis]);
    let side = |i: u32| (((cent[i as usize][axis] - clo[axis]) * scale) as usize).min(BINS - 1) >= split;
    let left: Vec<u32> = order.iter().copied().filter(|&i| !side(i)).collect();
    let right: Vec<u32> = order.iter().copied().filter(|&i| side(i)).collect();
    let m = left.len();
    order[..m].copy_from_slice(&left);
    order[m..].copy_from_slice(&right);
    Some(m)
}
