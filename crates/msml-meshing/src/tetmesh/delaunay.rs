//! Incremental 3-D Delaunay tetrahedralisation (Bowyer–Watson) with exact predicates.
//!
//! * Insertion order: biased randomised insertion order (BRIO, Amenta–Choi–Rote) whose rounds are sorted along a
//!   Morton curve, so point location walks stay short. The "randomness" is a hash of the point index, so the
//!   result is a pure function of the input.
//! * Point location: visibility walk from the last created tet (terminates in Delaunay triangulations).
//! * Cavity: all tets whose circumsphere *strictly* contains the new point, grown from the tet containing it.
//!   With exact predicates this set is connected and star-shaped from the point, so every new tet is strictly
//!   positive; co-spherical ties (insphere = 0) simply keep the old tets, which is a valid Delaunay choice.
//! * The convex hull is closed with a far "super tetrahedron" whose tets are dropped at the end.

/// Distance of the super-tetrahedron vertices in units of the point set's extent. Far enough that the hull
/// of the input is (up to nearly flat hull facets) triangulated as in the true Delaunay tetrahedralisation, near
/// enough that the floating-point filters of the exact predicates still succeed for tets touching it.
const SUPER_SCALE: f64 = 50.0;

/// Marker for "no neighbour" (outside the super tetrahedron).
pub const NONE: u32 = u32::MAX;

use super::predicates::{insphere, orient3d};

/// A Delaunay tetrahedralisation of a point set.
pub struct Delaunay {
    /// Input points followed by the four super-tetrahedron vertices.
    pts: Vec<[f64; 3]>,
    /// Number of input points.
    n: usize,
    /// Tet vertices (positively oriented); slots of deleted tets are on `free`.
    tets: Vec<[u32; 4]>,
    /// Neighbour opposite vertex `i` of each tet.
    nbr: Vec<[u32; 4]>,
    alive: Vec<bool>,
    free: Vec<u32>,
    /// Input points that were not inserted because they coincide with an inserted one.
    pub duplicates: Vec<u32>,
    // Scratch state for the cavity search (stamped marks avoid clearing per insertion).
    mark: Vec<u32>,
    stamp: u32,
    walk_seed: u32,
}

/// The finished triangulation restricted to input points: tets and face adjacency.
pub struct Tetrahedralization {
    /// Positively oriented tets over input point indices.
    pub tets: Vec<[u32; 4]>,
    /// Neighbour opposite vertex `i` ([`NONE`] on the convex hull).
    pub nbr: Vec<[u32; 4]>,
    /// Input points that coincided with an earlier point and were skipped.
    pub duplicates: Vec<u32>,
}

#[inline]
fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

fn part1by2(mut x: u64) -> u64 {
    x &= 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

/// Morton codes of points on a 2^21 grid over their bounding box.
pub fn morton_codes(pts: &[[f64; 3]]) -> Vec<u64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pts {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max).max(1e-300);
    let s = ((1u64 << 21) - 1) as f64 / ext;
    pts.iter()
        .map(|p| {
            let q = |k: usize| (((p[k] - lo[k]) * s) as u64).min((1 << 21) - 1);
            part1by2(q(0)) | part1by2(q(1)) << 1 | part1by2(q(2)) << 2
        })
        .collect()
}

/// The BRIO insertion order of `pts`.
pub fn brio_order(pts: &[[f64; 3]]) -> Vec<u32> {
    let codes = morton_codes(pts);
    let mut keyed: Vec<(u32, u64, u32)> = (0..pts.len() as u32)
        .map(|i| {
            // Round r holds ~n/2^(r+1) points; coarse rounds (few points) go first.
            let round = (splitmix(i as u64).trailing_zeros()).min(12);
            (12 - round, codes[i as usize], i)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, _, i)| i).collect()
}

impl Delaunay {
    /// Triangulate `points` (all coordinates finite).
    pub fn build(points: &[[f64; 3]]) -> Tetrahedralization {
        let n = points.len();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if n == 0 {
            return Tetrahedralization { tets: vec![], nbr: vec![], duplicates: vec![] };
        }
        let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
        let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max).max(1.0);
        let big = ext * SUPER_SCALE;
        let mut pts = points.to_vec();
        pts.push([c[0] + big, c[1] + big, c[2] + big]);
        pts.push([c[0] + big, c[1] - big, c[2] - big]);
        pts.push([c[0] - big, c[1] + big, c[2] - big]);
        pts.push([c[0] - big, c[1] - big, c[2] + big]);
        let s = n as u32;
        let mut t0 = [s, s + 1, s + 2, s + 3];
        if orient3d(&pts[t0[0] as usize], &pts[t0[1] as usize], &pts[t0[2] as usize], &pts[t0[3] as usize]) < 0.0 {
            t0.swap(0, 1);
        }
        let mut d = Delaunay {
            pts,
            n,
            tets: vec![t0],
            nbr: vec![[NONE; 4]],
            alive: vec![true],
            free: vec![],
            duplicates: vec![],
            mark: vec![0],
            stamp: 0,
            walk_seed: 0,
        };
        let order = brio_order(points);
        let mut last = 0u32;
        for &i in &order {
            last = d.insert(i, last);
        }
        d.finish()
    }

    fn finish(self) -> Tetrahedralization {
        let n = self.n as u32;
        let mut new_id = vec![NONE; self.tets.len()];
        let mut tets = Vec::new();
        for (t, v) in self.tets.iter().enumerate() {
            if self.alive[t] && v.iter().all(|&x| x < n) {
                new_id[t] = tets.len() as u32;
                tets.push(*v);
            }
        }
        let mut nbr = Vec::with_capacity(tets.len());
        for (t, _) in self.tets.iter().enumerate() {
            if new_id[t] != NONE {
                let mut a = [NONE; 4];
                for k in 0..4 {
                    let m = self.nbr[t][k];
                    a[k] = if m == NONE { NONE } else { new_id[m as usize] };
                }
                nbr.push(a);
            }
        }
        let mut duplicates = self.duplicates;
        duplicates.sort_unstable();
        Tetrahedralization { tets, nbr, duplicates }
    }

    #[inline]
    fn p(&self, v: u32) -> &[f64; 3] {
        &self.pts[v as usize]
    }

    /// Sign of the orientation of tet `t` with vertex `k` replaced by `q`.
    #[inline]
    fn orient_replaced(&self, t: u32, k: usize, q: &[f64; 3]) -> f64 {
        let v = self.tets[t as usize];
        let mut a = [self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3])];
        a[k] = q;
        orient3d(a[0], a[1], a[2], a[3])
    }

    /// Visibility walk towards `q` from tet `start`; returns a tet whose closure contains `q`.
    fn locate(&mut self, q: &[f64; 3], start: u32) -> u32 {
        let mut t = if self.alive[start as usize] { start } else { self.first_alive() };
        let mut prev = NONE;
        'walk: loop {
            self.walk_seed = self.walk_seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            let off = (self.walk_seed >> 16) as usize;
            for j in 0..4 {
                let k = (off + j) & 3;
                let m = self.nbr[t as usize][k];
                if m == prev || m == NONE {
                    // Never step back through the face just crossed; the super tet encloses all points.
                    continue;
                }
                if self.orient_replaced(t, k, q) < 0.0 {
                    prev = t;
                    t = m;
                    continue 'walk;
                }
            }
            // The face we came through cannot separate q from t (we crossed it towards q).
            return t;
        }
    }

    fn first_alive(&self) -> u32 {
        self.alive.iter().position(|&a| a).expect("triangulation has a tet") as u32
    }

    fn new_tet(&mut self, v: [u32; 4], nb: [u32; 4]) -> u32 {
        if let Some(t) = self.free.pop() {
            self.tets[t as usize] = v;
            self.nbr[t as usize] = nb;
            self.alive[t as usize] = true;
            t
        } else {
            self.tets.push(v);
            self.nbr.push(nb);
            self.alive.push(true);
            self.mark.push(0);
            (self.tets.len() - 1) as u32
        }
    }

    #[inline]
    fn in_conflict(&self, t: u32, q: &[f64; 3]) -> bool {
        let v = self.tets[t as usize];
        insphere(self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3]), q) > 0.0
    }

    /// Insert input point `i`; returns a tet incident to it (start for the next walk).
    fn insert(&mut self, i: u32, hint: u32) -> u32 {
        let q = self.pts[i as usize];
        let t0 = self.locate(&q, hint);
        if self.tets[t0 as usize].iter().any(|&v| self.pts[v as usize] == q) {
            self.duplicates.push(i);
            return t0;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        let stamp = self.stamp;
        let mut cavity = vec![t0];
        self.mark[t0 as usize] = stamp;
        let mut boundary: Vec<(u32, usize)> = Vec::new();
        let mut head = 0;
        while head < cavity.len() {
            let t = cavity[head];
            head += 1;
            for k in 0..4 {
                let m = self.nbr[t as usize][k];
                if m != NONE && self.mark[m as usize] == stamp {
                    continue;
                }
                if m != NONE && self.in_conflict(m, &q) {
                    self.mark[m as usize] = stamp;
                    cavity.push(m);
                } else {
                    boundary.push((t, k));
                }
            }
        }
        // A face may have been recorded as boundary before its far tet joined the cavity: drop those.
        boundary.retain(|&(t, k)| {
            let m = self.nbr[t as usize][k];
            m == NONE || self.mark[m as usize] != stamp
        });
        // New tets: one per boundary face, the old tet's vertex k replaced by the new point.
        let mut created = Vec::with_capacity(boundary.len());
        // Capture each boundary face's old tet, outer neighbour and the outer tet's back-pointer slot before any
        // slot is reused (an outer tet may border the cavity through several faces).
        let old_tets: Vec<([u32; 4], u32, usize)> = boundary
            .iter()
            .map(|&(t, k)| {
                let outer = self.nbr[t as usize][k];
                let back = if outer == NONE {
                    0
                } else {
                    self.nbr[outer as usize].iter().position(|&x| x == t).expect("adjacency is symmetric")
                };
                (self.tets[t as usize], outer, back)
            })
            .collect();
        for &t in &cavity {
            self.alive[t as usize] = false;
            self.free.push(t);
        }
        // Reuse freed slots deterministically: pop order is fixed by the cavity order.
        let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(boundary.len() * 3);
        for (bi, &(_, k)) in boundary.iter().enumerate() {
            let (mut v, outer, back) = old_tets[bi];
            v[k] = i;
            let mut nb = [NONE; 4];
            nb[k] = outer;
            let nt = self.new_tet(v, nb);
            self.mark[nt as usize] = 0;
            if outer != NONE {
                self.nbr[outer as usize][back] = nt;
            }
            for j in 0..4 {
                if j == k {
                    continue;
                }
                // Face opposite j contains the new point and the edge formed by the two remaining vertices.
                let mut e = [0u32; 2];
                let mut c = 0;
                for l in 0..4 {
                    if l != j && l != k {
                        e[c] = v[l];
                        c += 1;
                    }
                }
                let (a, b) = if e[0] < e[1] { (e[0], e[1]) } else { (e[1], e[0]) };
                edges.push((a, b, nt, j as u8));
            }
            created.push(nt);
        }
        edges.sort_unstable();
        for w in edges.chunks(2) {
            debug_assert!(w.len() == 2 && w[0].0 == w[1].0 && w[0].1 == w[1].1);
            if w.len() == 2 {
                self.nbr[w[0].2 as usize][w[0].3 as usize] = w[1].2;
                self.nbr[w[1].2 as usize][w[1].3 as usize] = w[0].2;
            }
        }
        created[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                let mut c = [0.0; 3];
                for x in c.iter_mut() {
                    s = splitmix(s);
                    *x = (s >> 11) as f64 / (1u64 << 53) as f64;
                }
                c
            })
            .collect()
    }

    fn check(pts: &[[f64; 3]], t: &Tetrahedralization) {
        let mut vol = 0.0;
        for (i, tet) in t.tets.iter().enumerate() {
            let p = |k: usize| &pts[tet[k] as usize];
            assert!(orient3d(p(0), p(1), p(2), p(3)) > 0.0);
            let a = nalgebra::Vector3::from(*p(0));
            let b = nalgebra::Vector3::from(*p(1)) - a;
            let c = nalgebra::Vector3::from(*p(2)) - a;
            let d = nalgebra::Vector3::from(*p(3)) - a;
            vol += b.cross(&c).dot(&d) / 6.0;
            for k in 0..4 {
                let m = t.nbr[i][k];
                if m != NONE {
                    assert!(t.nbr[m as usize].contains(&(i as u32)));
                    // Empty sphere: the opposite vertex of the neighbour is not strictly inside.
                    let o = t.tets[m as usize].iter().find(|v| !tet.contains(v)).unwrap();
                    assert!(insphere(p(0), p(1), p(2), p(3), &pts[*o as usize]) <= 0.0);
                }
            }
        }
        assert!(vol > 0.0);
    }

    #[test]
    fn random_points_are_delaunay() {
        let pts = lcg_points(2000, 7);
        let t = Delaunay::build(&pts);
        check(&pts, &t);
        assert!(t.duplicates.is_empty());
    }

    #[test]
    fn grid_points_degenerate_cospherical() {
        // A cubic lattice: every cube is co-spherical, the classic degenerate case.
        let mut pts = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                for k in 0..8 {
                    pts.push([i as f64, j as f64, k as f64]);
                }
            }
        }
        pts.push([3.0, 3.0, 3.0]);
        let t = Delaunay::build(&pts);
        check(&pts, &t);
        assert!(t.duplicates == vec![512] || t.duplicates == vec![219], "{:?}", t.duplicates);
        // Hull volume of the 7×7×7 cube.
        let vol: f64 = t
            .tets
            .iter()
            .map(|tet| {
                let a = nalgebra::Vector3::from(pts[tet[0] as usize]);
                let b = nalgebra::Vector3::from(pts[tet[1] as usize]) - a;
                let c = nalgebra::Vector3::from(pts[tet[2] as usize]) - a;
                let d = nalgebra::Vector3::from(pts[tet[3] as usize]) - a;
                b.cross(&c).dot(&d) / 6.0
            })
            .sum();
        assert!((vol - 343.0).abs() < 1e-9, "{vol}");
    }
}
