//! Closedness, manifoldness, orientation, area and enclosed volume of a triangle surface
//! (local helper; sort-based so it is deterministic and O(n log n)).

use msml_geom::{TriSurface, P3};
use rayon::prelude::*;

/// Topological and metric summary of a triangle surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceMetrics {
    /// Edge-connected components of triangles.
    pub components: usize,
    /// Edges used by exactly one triangle.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub nonmanifold_edges: usize,
    /// Manifold interior edges traversed twice in the same direction (inconsistent winding).
    pub misoriented_edges: usize,
    /// Triangles with two equal vertex indices.
    pub degenerate_triangles: usize,
    /// Distinct points at identical coordinates.
    pub duplicate_points: usize,
    /// Total area \[mm²\].
    pub area: f64,
    /// Signed enclosed volume \[mm³\] (positive for an outward-wound closed surface).
    pub volume: f64,
}

impl SurfaceMetrics {
    /// Compute every figure for `s`.
    pub fn of(s: &TriSurface) -> SurfaceMetrics {
        SurfaceMetrics::of_triangles(&s.points, &s.triangles)
    }

    /// Compute every figure for a triangle list.
    pub fn of_triangles(points: &[P3], triangles: &[[u32; 3]]) -> SurfaceMetrics {
        // Directed half-edges as (min, max, forward?, triangle).
        let mut he: Vec<(u32, u32, bool, u32)> = Vec::with_capacity(3 * triangles.len());
        let mut degenerate = 0;
        for (t, tri) in triangles.iter().enumerate() {
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                degenerate += 1;
                continue;
            }
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                he.push((a.min(b), a.max(b), a < b, t as u32));
            }
        }
        he.par_sort_unstable();
        let mut uf = UnionFind::new(triangles.len());
        let (mut boundary, mut nonmanifold, mut misoriented) = (0, 0, 0);
        let mut i = 0;
        while i < he.len() {
            let mut j = i + 1;
            while j < he.len() && he[j].0 == he[i].0 && he[j].1 == he[i].1 {
                j += 1;
            }
            match j - i {
                1 => boundary += 1,
                2 => {
                    if he[i].2 == he[i + 1].2 {
                        misoriented += 1;
                    }
                }
                _ => nonmanifold += 1,
            }
            for k in i + 1..j {
                uf.union(he[i].3 as usize, he[k].3 as usize);
            }
            i = j;
        }
        let mut components = 0;
        for t in 0..triangles.len() {
            if uf.find(t) == t {
                components += 1;
            }
        }
        // Volume relative to the centroid keeps the sum well conditioned far from the origin.
        let c = if points.is_empty() {
            P3::origin()
        } else {
            let s = points.iter().fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords);
            P3::from(s / points.len() as f64)
        };
        let (area, volume) = triangles
            .par_iter()
            .map(|t| {
                let [a, b, cc] = t.map(|i| points[i as usize] - c);
                let n = (b - a).cross(&(cc - a));
                (0.5 * n.norm(), a.dot(&b.cross(&cc)) / 6.0)
            })
            .reduce(|| (0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1));
        let mut sorted: Vec<[u64; 3]> = points.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect();
        sorted.par_sort_unstable();
        let duplicate_points = sorted.windows(2).filter(|w| w[0] == w[1]).count();
        SurfaceMetrics {
            components,
            boundary_edges: boundary,
            nonmanifold_edges: nonmanifold,
            misoriented_edges: misoriented,
            degenerate_triangles: degenerate,
            duplicate_points,
            area,
            volume,
        }
    }

    /// Closed, manifold, consistently wound and positively enclosing.
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0
            && self.nonmanifold_edges == 0
            && self.misoriented_edges == 0
            && self.degenerate_triangles == 0
            && self.volume > 0.0
    }
}

/// Union–find with path halving; the representative of a set is its smallest member (deterministic).
pub(crate) struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind { parent: (0..n).collect() }
    }
    pub(crate) fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi] = lo;
        }
    }
}
