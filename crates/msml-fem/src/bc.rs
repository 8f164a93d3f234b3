//! Dirichlet constraints on nodes (fixed and ramped ring displacements), the ramp/release schedule, and
//! point locators that map arbitrary points to nodes or to facets.

use crate::error::FemError;
use crate::mesh::{dot, FemMesh};

/// How a constraint value depends on time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// The value applies as given at all times (`FixedConstraintsBCs`, symmetry planes, exact data).
    Fixed,
    /// The value is ramped by [`RampSchedule`] and optionally released afterwards
    /// (`DisplacementConstraintsBCs`, the ring displacements).
    Ramped,
}

/// Prescribed displacement components of one node (`None` = free component).
#[derive(Debug, Clone, PartialEq)]
pub struct NodeConstraint {
    /// Node index.
    pub node: usize,
    /// Prescribed value per component [mm].
    pub values: [Option<f64>; 3],
    /// Time dependence.
    pub kind: ConstraintKind,
}

impl NodeConstraint {
    /// All three components fixed at zero.
    pub fn fixed(node: usize) -> NodeConstraint {
        NodeConstraint { node, values: [Some(0.0); 3], kind: ConstraintKind::Fixed }
    }
    /// All three components prescribed, constant in time.
    pub fn fixed_value(node: usize, d: [f64; 3]) -> NodeConstraint {
        NodeConstraint { node, values: [Some(d[0]), Some(d[1]), Some(d[2])], kind: ConstraintKind::Fixed }
    }
    /// Ramped displacement vector (a ring BC).
    pub fn ramped(node: usize, d: [f64; 3]) -> NodeConstraint {
        NodeConstraint { node, values: [Some(d[0]), Some(d[1]), Some(d[2])], kind: ConstraintKind::Ramped }
    }
    /// One fixed component (e.g. a symmetry plane: u_x = 0).
    pub fn component(node: usize, component: usize, value: f64) -> NodeConstraint {
        let mut values = [None; 3];
        values[component] = Some(value);
        NodeConstraint { node, values, kind: ConstraintKind::Fixed }
    }
}

/// The original ramp: while t ≤ duration the ramped value is (t/duration)·d, then d is held, or (with
/// `release_after`) the ramped constraints are dropped while fixed ones stay. Comparisons use a tolerance
/// of 1e-9·Δt so that Δt = 0.1 and 0.1000000000000001 take the same decisions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampSchedule {
    /// Ramp length [s] (1.0 in the original).
    pub duration: f64,
    /// `dispDirBCsRelease = 1`.
    pub release_after: bool,
}

impl Default for RampSchedule {
    fn default() -> Self {
        RampSchedule { duration: 1.0, release_after: false }
    }
}

impl RampSchedule {
    /// Ramp factor at time t (0 ≤ factor ≤ 1).
    pub fn factor(&self, t: f64, tol: f64) -> f64 {
        if self.duration <= 0.0 || t >= self.duration - tol {
            1.0
        } else {
            (t / self.duration).max(0.0)
        }
    }
    /// Whether ramped constraints are released at time t.
    pub fn released(&self, t: f64, tol: f64) -> bool {
        self.release_after && t > self.duration + tol
    }
}

/// Constraints compiled to sorted, de-duplicated dofs.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledConstraints {
    /// Constrained dofs (ascending).
    pub dofs: Vec<usize>,
    /// Full value per dof.
    pub values: Vec<f64>,
    /// Whether the dof is ramped (else fixed).
    pub ramped: Vec<bool>,
    /// Number of identical duplicates that were merged.
    pub merged_duplicates: usize,
}

/// Sorts constraints into dofs, merges identical duplicates and reports conflicting ones (values that
/// differ by more than 1e-12 relative, or the same dof both fixed and ramped with different values).
pub fn compile_constraints(constraints: &[NodeConstraint], n_nodes: usize) -> Result<CompiledConstraints, FemError> {
    let mut list: Vec<(usize, f64, bool, usize)> = Vec::new();
    for (i, c) in constraints.iter().enumerate() {
        if c.node >= n_nodes {
            return Err(FemError::NodeIndexOutOfRange {
                entity: "Dirichlet constraint",
                index: i,
                node: c.node,
                n_nodes,
            });
        }
        for (k, v) in c.values.iter().enumerate() {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(FemError::InvalidConfig {
                        key: "Dirichlet value",
                        reason: format!("constraint {i} (node {}) component {k} is {v}", c.node),
                    });
                }
                list.push((3 * c.node + k, *v, c.kind == ConstraintKind::Ramped, i));
            }
        }
    }
    list.sort_by(|a, b| a.0.cmp(&b.0).then(a.3.cmp(&b.3)));
    let mut out =
        CompiledConstraints { dofs: Vec::new(), values: Vec::new(), ramped: Vec::new(), merged_duplicates: 0 };
    for (dof, v, ramped, _) in list {
        if out.dofs.last() == Some(&dof) {
            let last = out.values.len() - 1;
            let w = out.values[last];
            let same = (v - w).abs() <= 1e-12 * v.abs().max(w.abs()).max(1e-300);
            if !same || (ramped != out.ramped[last] && v != 0.0) {
                return Err(FemError::ConflictingDirichlet { node: dof / 3, component: dof % 3, first: w, second: v });
            }
            // Zero fixed + zero ramped: keep it fixed (never released).
            out.ramped[last] &= ramped;
            out.merged_duplicates += 1;
            continue;
        }
        out.dofs.push(dof);
        out.values.push(v);
        out.ramped.push(ramped);
    }
    Ok(out)
}

/// Uniform grid over axis-aligned boxes of items (nodes or facets); deterministic, no hash iteration.
#[derive(Debug, Clone)]
struct Grid {
    lo: [f64; 3],
    h: f64,
    dims: [usize; 3],
    /// Items of cell c: `items[start[c]..start[c + 1]]`, ascending (counting sort, O(n) build, O(1)
    /// cell lookup).
    start: Vec<usize>,
    items: Vec<u32>,
}

impl Grid {
    fn new(boxes: &[([f64; 3], [f64; 3])], h_hint: f64) -> Grid {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (a, b) in boxes {
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        if boxes.is_empty() {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let mut h = h_hint.max(ext * 1e-6).max(1e-300);
        // Bound the cell count.
        loop {
            let d: Vec<f64> = (0..3).map(|k| ((hi[k] - lo[k]) / h).floor() + 1.0).collect();
            if d[0] * d[1] * d[2] <= 8.0 * boxes.len() as f64 + 64.0 {
                break;
            }
            h *= 1.5;
        }
        let dims = [0, 1, 2].map(|k| ((hi[k] - lo[k]) / h).floor() as usize + 1);
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut g = Grid { lo, h, dims, start: vec![0; n_cells + 1], items: Vec::new() };
        let ranges: Vec<([usize; 3], [usize; 3])> = boxes.iter().map(|(a, b)| (g.cell_of(*a), g.cell_of(*b))).collect();
        let for_cells = |(ia, ib): &([usize; 3], [usize; 3]), f: &mut dyn FnMut(usize)| {
            for x in ia[0]..=ib[0] {
                for y in ia[1]..=ib[1] {
                    for z in ia[2]..=ib[2] {
                        f((x * dims[1] + y) * dims[2] + z);
                    }
                }
            }
        };
        // usize counts: a few huge facets may each cover many cells (no silent u32 wrap).
        let mut count = vec![0usize; n_cells + 1];
        for r in &ranges {
            for_cells(r, &mut |c| count[c + 1] += 1);
        }
        for c in 0..n_cells {
            count[c + 1] += count[c];
        }
        g.start.copy_from_slice(&count);
        let mut items = vec![0u32; count[n_cells]];
        let mut fill = count;
        for (i, r) in ranges.iter().enumerate() {
            for_cells(r, &mut |c| {
                items[fill[c]] = i as u32;
                fill[c] += 1;
            });
        }
        g.items = items;
        g
    }
    fn cell_of(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            let c = ((p[k] - self.lo[k]) / self.h).floor();
            if c < 0.0 {
                0
            } else {
                (c as usize).min(self.dims[k] - 1)
            }
        })
    }
    /// Items whose cells overlap the box [p − r, p + r] (may repeat).
    fn visit(&self, p: [f64; 3], r: f64, mut f: impl FnMut(usize)) {
        let a = self.cell_of([p[0] - r, p[1] - r, p[2] - r]);
        let b = self.cell_of([p[0] + r, p[1] + r, p[2] + r]);
        for x in a[0]..=b[0] {
            for y in a[1]..=b[1] {
                let row = (x * self.dims[1] + y) * self.dims[2];
                // Cells (x, y, a[2]..=b[2]) are contiguous.
                let (s, e) = (self.start[row + a[2]], self.start[row + b[2] + 1]);
                for &i in &self.items[s..e] {
                    f(i as usize);
                }
            }
        }
    }
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Nearest-node queries over a subset of nodes.
#[derive(Debug, Clone)]
pub struct NodeLocator {
    points: Vec<[f64; 3]>,
    ids: Vec<usize>,
    grid: Grid,
}

impl NodeLocator {
    /// Locator over the given node ids with coordinates `coords[id]`.
    pub fn new(coords: &[[f64; 3]], ids: &[usize]) -> NodeLocator {
        let points: Vec<[f64; 3]> = ids.iter().map(|&i| coords[i]).collect();
        let boxes: Vec<_> = points.iter().map(|p| (*p, *p)).collect();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let vol: f64 = (0..3).map(|k| (hi[k] - lo[k]).max(1e-12)).product();
        let h = (vol / points.len().max(1) as f64).cbrt() * 2.0;
        NodeLocator { grid: Grid::new(&boxes, h), points, ids: ids.to_vec() }
    }
    /// Locator over all vertices of a mesh.
    pub fn for_vertices(mesh: &FemMesh) -> NodeLocator {
        let ids: Vec<usize> = (0..mesh.n_vertices()).collect();
        NodeLocator::new(mesh.nodes(), &ids)
    }
    /// Nearest node (lowest id on ties) and its distance; `None` if the locator is empty.
    pub fn nearest(&self, p: [f64; 3]) -> Option<(usize, f64)> {
        if self.points.is_empty() {
            return None;
        }
        let mut r = self.grid.h;
        loop {
            let mut best: Option<(f64, usize)> = None;
            self.grid.visit(p, r, |i| {
                let d = dist2(p, self.points[i]);
                let cand = (d, self.ids[i]);
                if best.map_or(true, |b| cand < b) {
                    best = Some(cand);
                }
            });
            if let Some((d2, id)) = best {
                // Only trust it if no closer point can lie outside the searched box.
                if d2.sqrt() <= r {
                    return Some((id, d2.sqrt()));
                }
            }
            r *= 2.0;
        }
    }
}

/// Closest point on a triangle: returns barycentric weights (w0, w1, w2) of the closest point.
pub fn closest_point_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    // Ericson, Real-Time Collision Detection, 5.1.5.
    let sub = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [1.0 - v - w, v, w]
}

/// Result of a closest-facet query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetHit {
    /// Index into the locator's facet list (as given at construction).
    pub facet: usize,
    /// Barycentric weights on the facet's corner nodes.
    pub weights: [f64; 3],
    /// Closest point.
    pub point: [f64; 3],
    /// Distance.
    pub distance: f64,
}

/// Closest-point queries on a set of triangles (corner coordinates), e.g. boundary facets in the
/// current configuration. Built in O(n) (counting sort into cells); a query visits the grid cells around the
/// point and skips facets whose bounding box is farther than the best hit so far.
#[derive(Debug, Clone)]
pub struct FacetLocator {
    tris: Vec<[[f64; 3]; 3]>,
    boxes: Vec<([f64; 3], [f64; 3])>,
    grid: Grid,
}

impl FacetLocator {
    /// Locator over triangles given by their corner coordinates.
    pub fn new(tris: Vec<[[f64; 3]; 3]>) -> FacetLocator {
        let boxes: Vec<_> = tris
            .iter()
            .map(|t| {
                let mut lo = t[0];
                let mut hi = t[0];
                for p in &t[1..] {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                (lo, hi)
            })
            .collect();
        let mean: f64 = boxes.iter().map(|(a, b)| (0..3).map(|k| b[k] - a[k]).fold(0.0, f64::max)).sum::<f64>()
            / boxes.len().max(1) as f64;
        FacetLocator { grid: Grid::new(&boxes, mean.max(1e-12)), tris, boxes }
    }

    /// Locator over mesh facets (reference configuration), in the order of `facets`.
    pub fn for_mesh_facets(mesh: &FemMesh, facets: &[usize]) -> FacetLocator {
        FacetLocator::new(
            facets
                .iter()
                .map(|&f| {
                    let v = &mesh.facets()[f].nodes;
                    [mesh.nodes()[v[0]], mesh.nodes()[v[1]], mesh.nodes()[v[2]]]
                })
                .collect(),
        )
    }

    /// Closest facet within distance `r` (lowest index on ties), or `None`.
    pub fn closest_within(&self, p: [f64; 3], r: f64) -> Option<FacetHit> {
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        let r2 = r * r;
        self.grid.visit(p, r, |i| {
            // Box distance is a lower bound of the triangle distance: skip triangles that cannot win.
            let (lo, hi) = &self.boxes[i];
            let bd: f64 = (0..3).map(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0).powi(2)).sum();
            if bd > r2 || best.is_some_and(|b| bd > b.0) {
                return;
            }
            let t = &self.tris[i];
            let w = closest_point_on_triangle(p, t[0], t[1], t[2]);
            let q = [0, 1, 2].map(|k| w[0] * t[0][k] + w[1] * t[1][k] + w[2] * t[2][k]);
            let d = dist2(p, q);
            if best.map_or(true, |b| (d, i) < (b.0, b.1)) {
                best = Some((d, i, w));
            }
        });
        let (d2, i, w) = best?;
        let d = d2.sqrt();
        if d > r {
            return None;
        }
        let t = &self.tris[i];
        Some(FacetHit {
            facet: i,
            weights: w,
            point: [0, 1, 2].map(|k| w[0] * t[0][k] + w[1] * t[1][k] + w[2] * t[2][k]),
            distance: d,
        })
    }

    /// Closest facet at any distance (`None` only when empty).
    pub fn closest(&self, p: [f64; 3]) -> Option<FacetHit> {
        if self.tris.is_empty() {
            return None;
        }
        let mut r = self.grid.h;
        loop {
            if let Some(hit) = self.closest_within(p, r) {
                return Some(hit);
            }
            r *= 2.0;
        }
    }
}

/// A BC point mapped to a node: the node and the distance from the point (0 for exact coincidence).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MappedNode {
    /// Node index.
    pub node: usize,
    /// Distance between the input point and the node [mm].
    pub distance: f64,
}

/// Maps each point to its nearest mesh vertex (the recommended mapping for Dirichlet data: a point that
/// coincides with a vertex displaces exactly that vertex, and nothing else is set).
pub fn map_points_to_nodes(mesh: &FemMesh, points: &[[f64; 3]]) -> Vec<MappedNode> {
    let loc = NodeLocator::for_vertices(mesh);
    points
        .iter()
        .map(|p| {
            let (node, distance) = loc.nearest(*p).expect("mesh has vertices");
            MappedNode { node, distance }
        })
        .collect()
}

/// Maps each point to barycentric weights on the closest boundary facet among `facets` (mesh facet
/// indices); the returned [`crate::loads::PointTarget::Facet`] holds the mesh facet index.
/// Returns `None` for every point when `facets` is empty.
pub fn map_points_to_facets(
    mesh: &FemMesh,
    facets: &[usize],
    points: &[[f64; 3]],
) -> Vec<Option<(crate::loads::PointTarget, f64)>> {
    let loc = FacetLocator::for_mesh_facets(mesh, facets);
    points
        .iter()
        .map(|p| {
            loc.closest(*p).map(|hit| {
                (crate::loads::PointTarget::Facet { facet: facets[hit.facet], weights: hit.weights }, hit.distance)
            })
        })
        .collect()
}
