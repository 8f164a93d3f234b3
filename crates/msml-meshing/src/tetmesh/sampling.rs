//! Point sets for the Delaunay mesher: a well-spaced sample of the input surface and an interior lattice.
//!
//! Surface samples are a maximal Poisson-disk subset of *candidates* that lie exactly on the input (its vertices,
//! plus points on long edges and inside large triangles, so coarse inputs work too). Two candidates conflict only
//! when they are closer than the local spacing **and** their normals are compatible (`n·n′ > −0.5`): the two
//! sheets of a 0.5 mm leaflet shell are closer than the spacing but face opposite ways, so both keep their
//! samples and the shell is not perforated. The local spacing shrinks with curvature so that the chord error of
//! a facet stays within `facetDistance`.

use std::collections::HashMap;

use msml_geom::query::SurfaceLocator;
use msml_geom::P3;
use rayon::prelude::*;

use super::surface::{cross, dot, norm, smoothed_vertex_normals, sub, ClosedSurface, InsideOracle};

/// Candidate points on the input surface with unit normals.
pub struct Candidates {
    /// Positions (exactly on the input surface).
    pub pts: Vec<[f64; 3]>,
    /// Unit normals (smoothed).
    pub nrm: Vec<[f64; 3]>,
    /// Local sample spacing at each candidate \[mm\].
    pub spacing: Vec<f64>,
}

#[inline]
fn hash(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn lerp_normal(ns: &[[f64; 3]], w: &[f64]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for (a, &wi) in ns.iter().zip(w) {
        for k in 0..3 {
            n[k] += wi * a[k];
        }
    }
    let l = norm(&n);
    if l > 0.0 {
        n.map(|x| x / l)
    } else {
        n
    }
}

/// Build the candidate set. `spacing` is the target sample spacing; `facet_distance` bounds the chord error.
pub fn candidates(s: &ClosedSurface, spacing: f64, facet_distance: f64) -> Candidates {
    let vn = smoothed_vertex_normals(s, 2);
    // Curvature at the input vertices from the normal turn along their edges. For a sphere of radius R the
    // normals at the ends of an edge of length l differ by l/R, so R ≈ l / angle; a chord c has error c²/(8R),
    // so the spacing is capped at sqrt(8 R d).
    let mut turn = vec![0.0f64; s.pts.len()];
    for e in &s.edges {
        let (a, b) = (e[0] as usize, e[1] as usize);
        let c = dot(&vn[a], &vn[b]);
        let l = norm(&sub(&s.pts[a], &s.pts[b]));
        if c > 0.0 && l > 0.0 {
            let k = c.min(1.0).acos() / l;
            turn[a] = turn[a].max(k);
            turn[b] = turn[b].max(k);
        }
    }
    let vspacing: Vec<f64> = turn
        .iter()
        .map(|&k| if k > 0.0 { spacing.min((8.0 * facet_distance / k).sqrt()).max(0.3 * spacing) } else { spacing })
        .collect();
    let fine = spacing / 2.5;
    let mut pts = s.pts.clone();
    let mut nrm = vn.clone();
    let mut spc = vspacing.clone();
    // Points along long edges.
    for e in &s.edges {
        let a = &s.pts[e[0] as usize];
        let b = &s.pts[e[1] as usize];
        let l = norm(&sub(b, a));
        let m = (l / fine).ceil() as usize;
        for i in 1..m {
            let t = i as f64 / m as f64;
            pts.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])]);
            nrm.push(lerp_normal(&[vn[e[0] as usize], vn[e[1] as usize]], &[1.0 - t, t]));
            spc.push(vspacing[e[0] as usize].min(vspacing[e[1] as usize]));
        }
    }
    // Points inside large triangles.
    for t in &s.tris {
        let p = t.map(|v| s.pts[v as usize]);
        let l = (0..3).map(|k| norm(&sub(&p[(k + 1) % 3], &p[k]))).fold(0.0, f64::max);
        let m = (l / fine).ceil() as usize;
        let sp = t.iter().map(|&v| vspacing[v as usize]).fold(f64::INFINITY, f64::min);
        for i in 1..m {
            for j in 1..m - i {
                let k = m - i - j;
                let w = [i as f64 / m as f64, j as f64 / m as f64, k as f64 / m as f64];
                pts.push([0, 1, 2].map(|c| w[0] * p[0][c] + w[1] * p[1][c] + w[2] * p[2][c]));
                nrm.push(lerp_normal(&[vn[t[0] as usize], vn[t[1] as usize], vn[t[2] as usize]], &w));
                spc.push(sp);
            }
        }
    }
    Candidates { pts, nrm, spacing: spc }
}

/// A cheap multiplicative hasher for integer cell keys (SipHash dominates grid lookups otherwise).
#[derive(Default, Clone, Copy)]
pub struct CellHasher(u64);

impl std::hash::Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x51_7CC1_B727_220A_95);
        }
    }
    fn write_i64(&mut self, x: i64) {
        self.0 = (self.0.rotate_left(21) ^ x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

type CellMap = HashMap<(i64, i64, i64), Vec<u32>, std::hash::BuildHasherDefault<CellHasher>>;

/// A hash grid of points (lookups only, so the map's order never reaches an output).
pub struct PointGrid {
    h: f64,
    cells: CellMap,
}

impl PointGrid {
    /// Grid of `pts` with cell size `h`.
    pub fn new(pts: &[[f64; 3]], h: f64) -> Self {
        let mut g = PointGrid { h, cells: CellMap::default() };
        for (i, p) in pts.iter().enumerate() {
            g.insert(p, i as u32);
        }
        g
    }
    /// Empty grid.
    pub fn empty(h: f64) -> Self {
        PointGrid { h, cells: CellMap::default() }
    }
    #[inline]
    fn key(&self, p: &[f64; 3]) -> (i64, i64, i64) {
        ((p[0] / self.h).floor() as i64, (p[1] / self.h).floor() as i64, (p[2] / self.h).floor() as i64)
    }
    /// Add point `i` at `p`.
    pub fn insert(&mut self, p: &[f64; 3], i: u32) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(i);
    }
    /// Call `f` for every stored index in the cells overlapping the ball `(p, r)`.
    pub fn for_each_near(&self, p: &[f64; 3], r: f64, mut f: impl FnMut(u32)) {
        let lo = self.key(&[p[0] - r, p[1] - r, p[2] - r]);
        let hi = self.key(&[p[0] + r, p[1] + r, p[2] + r]);
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                for z in lo.2..=hi.2 {
                    if let Some(v) = self.cells.get(&(x, y, z)) {
                        for &i in v {
                            f(i);
                        }
                    }
                }
            }
        }
    }
}

/// Normals closer than this (dot product) belong to the same sheet and exclude each other.
pub const SAME_SHEET_DOT: f64 = -0.5;

/// Maximal Poisson-disk selection over the candidates in a hashed (deterministic, seed-free) order.
/// Returns candidate indices of the samples, sorted.
pub fn poisson_select(c: &Candidates, base_spacing: f64) -> Vec<u32> {
    let mut order: Vec<(u64, u32)> = (0..c.pts.len() as u32).map(|i| (hash(i as u64), i)).collect();
    order.sort_unstable();
    let mut grid = PointGrid::empty(base_spacing);
    let mut chosen = Vec::new();
    for &(_, i) in &order {
        let p = &c.pts[i as usize];
        let ri = c.spacing[i as usize];
        let mut ok = true;
        grid.for_each_near(p, base_spacing, |j| {
            if !ok {
                return;
            }
            let q = &c.pts[j as usize];
            let r = ri.min(c.spacing[j as usize]);
            let d = sub(p, q);
            if dot(&d, &d) < r * r && dot(&c.nrm[i as usize], &c.nrm[j as usize]) > SAME_SHEET_DOT {
                ok = false;
            }
        });
        if ok {
            grid.insert(p, i);
            chosen.push(i);
        }
    }
    chosen.sort_unstable();
    chosen
}

/// Interior Steiner points: a body-centred cubic lattice of edge `h`, kept where it is inside the surface and at
/// least `clearance` away from it (so thin parts get none and the lattice never crowds the surface samples).
pub fn interior_lattice(
    s: &ClosedSurface,
    inside: &InsideOracle,
    locator: &SurfaceLocator,
    h: f64,
    clearance: f64,
) -> Vec<[f64; 3]> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &s.pts {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let dims = [0, 1, 2].map(|k| ((hi[k] - lo[k]) / h).ceil() as usize + 1);
    let total = dims[0] * dims[1] * dims[2];
    if total > 50_000_000 {
        // A huge lattice means cellSize is tiny compared with the object; keep the surface-only mesh.
        return vec![];
    }
    let mut cand = Vec::with_capacity(2 * total);
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let p = [lo[0] + x as f64 * h, lo[1] + y as f64 * h, lo[2] + z as f64 * h];
                cand.push(p);
                cand.push([p[0] + h / 2.0, p[1] + h / 2.0, p[2] + h / 2.0]);
            }
        }
    }
    let keep: Vec<bool> = cand
        .par_iter()
        .with_min_len(1024)
        .map(|p| inside.inside(p) && locator.closest_point_within(&P3::new(p[0], p[1], p[2]), clearance).is_none())
        .collect();
    cand.into_iter().zip(keep).filter(|(_, k)| *k).map(|(p, _)| p).collect()
}

/// A deterministic small displacement of interior point `i` in round `round` (fraction `amp` of `h`).
pub fn jitter(i: u32, round: u32, h: f64, amp: f64) -> [f64; 3] {
    let r = hash((i as u64) << 8 | round as u64);
    let f = |s: u32| (((r >> s) & 0xffff) as f64 / 65535.0 - 0.5) * 2.0 * amp * h;
    [f(0), f(16), f(32)]
}

/// Unit normal of a triangle (zero vector for a degenerate one).
pub fn tri_normal(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> [f64; 3] {
    let n = cross(&sub(b, a), &sub(c, a));
    let l = norm(&n);
    if l > 0.0 {
        n.map(|x| x / l)
    } else {
        n
    }
}

/// Pick, for a surface sample, another candidate within `[0.15, 0.4]·spacing` with a compatible normal (a
/// perturbation that stays exactly on the input surface). Deterministic in `(sample, round)`.
pub fn perturbed_candidate(c: &Candidates, grid: &PointGrid, cand: u32, round: u32) -> Option<u32> {
    let p = c.pts[cand as usize];
    let sp = c.spacing[cand as usize];
    let mut opts = Vec::new();
    // Near candidates on the same sheet first; at rims (normals turning) widen the ring and relax the normal test.
    for (r, min_dot) in [(0.4, 0.5), (0.8, 0.0)] {
        grid.for_each_near(&p, r * sp, |j| {
            let d = norm(&sub(&c.pts[j as usize], &p));
            if d >= 0.15 * sp && d <= r * sp && dot(&c.nrm[j as usize], &c.nrm[cand as usize]) > min_dot {
                opts.push(j);
            }
        });
        if !opts.is_empty() {
            break;
        }
    }
    if opts.is_empty() {
        return None;
    }
    opts.sort_unstable();
    let k = (hash((cand as u64) << 8 | round as u64) % opts.len() as u64) as usize;
    Some(opts[k])
}
