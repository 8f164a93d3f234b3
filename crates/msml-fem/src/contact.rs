//! Penalty contact between two boundary-facet sets (e.g. materials 17 and 18), node-to-segment, two-pass.
//!
//! For every node s of set A, the closest point y on the corner triangles of set B (current
//! configuration) is found with a uniform grid rebuilt each time (O(n)). Candidates must face each
//! other (nodal normal of A opposed to the facet normal of B) and B facets that contain s are skipped. The
//! normal gap is g = (x_s − y)·n_B (n_B outward); for g < 0 a penalty energy ½·ε_N·A_s·g² acts, with A_s
//! the nodal area of s. With fixed closest point and normal the gap is linear in u, g = g_X + Bᵀu, so the
//! contact adds the stiffness ε_N A_s B Bᵀ and the force −ε_N A_s g_X B, the consistent tangent of the
//! penalty for a frozen projection. The pass B→A is done the same way and both passes are weighted ½,
//! so on matching interfaces the gap under a pressure p is p/ε_N.
//!
//! Units: ε_N [kPa/mm] (traction per penetration). Nodes with |gap| ≤ `search_radius` and facing
//! surfaces count as "in contact" for the coaptation area.

use crate::bc::FacetLocator;
use crate::mesh::{cross, dot, FemMesh};
use rayon::prelude::*;

/// Contact settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactConfig {
    /// Materials of facet set A (`ContactMaterial1`).
    pub materials_a: Vec<i32>,
    /// Materials of facet set B (`ContactMaterial2`).
    pub materials_b: Vec<i32>,
    /// Penalty ε_N [kPa/mm] (`ContactPenaltyFactor`).
    pub penalty: f64,
    /// Search radius [mm] (`ContactToleranceThreshold`): candidates and coaptation-area threshold.
    pub search_radius: f64,
    /// Active-set iterations per step (each is one linear solve).
    pub max_active_set_iterations: usize,
    /// The active-set iteration stops when at most this fraction of the active slave nodes (plus one
    /// node, when the fraction is positive) changed; 0 = iterate to an unchanged set.
    pub active_set_tolerance: f64,
}

impl ContactConfig {
    /// Defaults for the given pair: at most 10 active-set iterations, stop when ≤ 2 % (+1 node) changed.
    pub fn new(materials_a: Vec<i32>, materials_b: Vec<i32>, penalty: f64, search_radius: f64) -> ContactConfig {
        ContactConfig {
            materials_a,
            materials_b,
            penalty,
            search_radius,
            max_active_set_iterations: 10,
            active_set_tolerance: 0.02,
        }
    }
}

/// One side of the contact pair.
#[derive(Debug, Clone)]
pub(crate) struct ContactSide {
    /// Corner-node triangles (mesh node ids).
    tris: Vec<[usize; 3]>,
    /// Distinct corner nodes (ascending).
    nodes: Vec<usize>,
    /// Reference nodal area per node in `nodes`.
    area: Vec<f64>,
    /// For each node: facets (indices into `tris`) around it, CSR.
    node_tri_ptr: Vec<usize>,
    node_tri: Vec<usize>,
}

impl ContactSide {
    pub(crate) fn new(mesh: &FemMesh, materials: &[i32]) -> ContactSide {
        let fidx = mesh.facets_with_material(materials);
        let tris: Vec<[usize; 3]> = fidx
            .iter()
            .map(|&f| {
                let v = &mesh.facets()[f].nodes;
                [v[0], v[1], v[2]]
            })
            .collect();
        let mut nodes: Vec<usize> = tris.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(tris.len() * 3);
        let mut area = vec![0.0; nodes.len()];
        for (t, tri) in tris.iter().enumerate() {
            let a = tri_area_normal(mesh.nodes(), tri);
            let a = 0.5 * dot(a, a).sqrt();
            for &v in tri {
                let i = nodes.binary_search(&v).unwrap();
                area[i] += a / 3.0;
                pairs.push((i, t));
            }
        }
        pairs.sort_unstable();
        let mut node_tri_ptr = vec![0; nodes.len() + 1];
        for &(i, _) in &pairs {
            node_tri_ptr[i + 1] += 1;
        }
        for i in 0..nodes.len() {
            node_tri_ptr[i + 1] += node_tri_ptr[i];
        }
        ContactSide { tris, nodes, area, node_tri_ptr, node_tri: pairs.iter().map(|p| p.1).collect() }
    }
    pub(crate) fn total_area(&self) -> f64 {
        self.area.iter().sum()
    }
}

fn tri_area_normal(x: &[[f64; 3]], t: &[usize; 3]) -> [f64; 3] {
    let (a, b, c) = (x[t[0]], x[t[1]], x[t[2]]);
    cross([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]])
}

/// A linearised contact constraint: gap g = g_x + Σ b_k u[dofs_k], energy ½ k g².
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ContactTerm {
    pub dofs: [usize; 12],
    pub b: [f64; 12],
    pub k: f64,
    /// Gap at u = 0 with the frozen projection: B·X.
    pub g_x: f64,
    /// Slave node (for active-set comparison) and pass (0: A→B, 1: B→A).
    pub slave: (u8, usize),
}

/// Result of a contact detection on the current configuration.
#[derive(Debug, Clone, Default)]
pub(crate) struct Detection {
    pub terms: Vec<ContactTerm>,
    pub area_a: f64,
    pub area_b: f64,
    pub max_penetration: f64,
}

/// Finds penetrating node/facet pairs in the configuration `x` (current node coordinates) within the
/// closest-point distance `search` (at least the configured radius).
pub(crate) fn detect(
    sides: &[ContactSide; 2],
    reference: &[[f64; 3]],
    x: &[[f64; 3]],
    cfg: &ContactConfig,
    search: f64,
) -> Detection {
    let mut det = Detection::default();
    let eps_g = 1e-9 * cfg.search_radius.max(1e-12);
    for pass in 0..2 {
        let (slave, master) = (&sides[pass], &sides[1 - pass]);
        if slave.nodes.is_empty() || master.tris.is_empty() {
            continue;
        }
        let loc = FacetLocator::new(master.tris.iter().map(|t| [x[t[0]], x[t[1]], x[t[2]]]).collect());
        let found: Vec<Option<(ContactTerm, bool, f64)>> = (0..slave.nodes.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let s = slave.nodes[i];
                let p = x[s];
                let hit = loc.closest_within(p, search.max(cfg.search_radius))?;
                let tri = master.tris[hit.facet];
                if tri.contains(&s) {
                    return None;
                }
                let nb = tri_area_normal(x, &tri);
                let nbl = dot(nb, nb).sqrt();
                if !(nbl > 0.0) {
                    return None;
                }
                let nb = [nb[0] / nbl, nb[1] / nbl, nb[2] / nbl];
                // Slave normal: area-weighted facet normals around s.
                let mut ns = [0.0; 3];
                for &t in &slave.node_tri[slave.node_tri_ptr[i]..slave.node_tri_ptr[i + 1]] {
                    let n = tri_area_normal(x, &slave.tris[t]);
                    for k in 0..3 {
                        ns[k] += n[k];
                    }
                }
                if dot(ns, nb) >= 0.0 {
                    return None;
                }
                let g = dot([p[0] - hit.point[0], p[1] - hit.point[1], p[2] - hit.point[2]], nb);
                let within = g.abs() <= cfg.search_radius;
                let mut dofs = [0usize; 12];
                let mut b = [0.0; 12];
                for k in 0..3 {
                    dofs[k] = 3 * s + k;
                    b[k] = nb[k];
                    for (m, &v) in tri.iter().enumerate() {
                        dofs[3 + 3 * m + k] = 3 * v + k;
                        b[3 + 3 * m + k] = -hit.weights[m] * nb[k];
                    }
                }
                let g_x: f64 = (0..12).map(|j| b[j] * reference[dofs[j] / 3][dofs[j] % 3]).sum();
                let term = ContactTerm { dofs, b, k: 0.5 * cfg.penalty * slave.area[i], g_x, slave: (pass as u8, s) };
                if !(within || g < 0.0) {
                    return None;
                }
                Some((term, within, g))
            })
            .collect();
        for (i, f) in found.into_iter().enumerate() {
            if let Some((term, within, g)) = f {
                if within {
                    if pass == 0 {
                        det.area_a += slave.area[i];
                    } else {
                        det.area_b += slave.area[i];
                    }
                }
                if g < eps_g {
                    det.max_penetration = det.max_penetration.max(-g);
                    det.terms.push(term);
                }
            }
        }
    }
    det
}
