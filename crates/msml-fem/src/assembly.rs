//! Element kernels and global assembly of stiffness, mass and load vectors.
//!
//! Element matrices are computed in parallel (rayon) into per-element buffers and then added into the
//! global matrix sequentially in element order, so the result is bit-identical for any thread count.
//!
//! Quadrature: P1 stiffness is exact with constant gradients and the P1 consistent mass uses the closed
//! form ρV/20·(1 + δᵢⱼ). P2 elements are isoparametric (edge nodes may be curved): stiffness with the
//! 27-point collapsed Gauss rule (exact to degree 3), mass with 64 points (exact to degree 5).

use crate::mesh::{cross, dot, ElementOrder, FemMesh};
use crate::quadrature::{tet_rule, tri_rule, QuadPoint};
use crate::sparse::{BlockPattern, SymCsc};
use rayon::prelude::*;

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// First Lamé parameter λ [kPa].
    pub lambda: f64,
    /// Shear modulus μ [kPa].
    pub mu: f64,
    /// Density ρ [kg/mm³].
    pub density: f64,
}

impl Material {
    /// From Young's modulus E [kPa], Poisson ratio ν and density ρ.
    pub fn from_young_poisson(e: f64, nu: f64, density: f64) -> Material {
        Material { lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), mu: e / (2.0 * (1.0 + nu)), density }
    }
    /// Young's modulus.
    pub fn young(&self) -> f64 {
        self.mu * (3.0 * self.lambda + 2.0 * self.mu) / (self.lambda + self.mu)
    }
    /// Poisson ratio.
    pub fn poisson(&self) -> f64 {
        self.lambda / (2.0 * (self.lambda + self.mu))
    }
}

/// P2 tet shape functions and reference gradients at ξ (VTK node order).
pub fn p2_shape(xi: [f64; 3]) -> ([f64; 10], [[f64; 3]; 10]) {
    let l = [1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]];
    let dl: [[f64; 3]; 4] = [[-1.0, -1.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut n = [0.0; 10];
    let mut dn = [[0.0; 3]; 10];
    for i in 0..4 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
        for k in 0..3 {
            dn[i][k] = (4.0 * l[i] - 1.0) * dl[i][k];
        }
    }
    for (e, [a, b]) in crate::mesh::TET_EDGES.iter().enumerate() {
        n[4 + e] = 4.0 * l[*a] * l[*b];
        for k in 0..3 {
            dn[4 + e][k] = 4.0 * (dl[*a][k] * l[*b] + l[*a] * dl[*b][k]);
        }
    }
    (n, dn)
}

/// P2 triangle shape functions and reference gradients at (ξ, η) (VTK node order).
pub fn p2_tri_shape(xi: [f64; 2]) -> ([f64; 6], [[f64; 2]; 6]) {
    let l = [1.0 - xi[0] - xi[1], xi[0], xi[1]];
    let dl: [[f64; 2]; 3] = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
    let mut n = [0.0; 6];
    let mut dn = [[0.0; 2]; 6];
    for i in 0..3 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
        for k in 0..2 {
            dn[i][k] = (4.0 * l[i] - 1.0) * dl[i][k];
        }
    }
    for (e, [a, b]) in crate::mesh::TRI_EDGES.iter().enumerate() {
        n[3 + e] = 4.0 * l[*a] * l[*b];
        for k in 0..2 {
            dn[3 + e][k] = 4.0 * (dl[*a][k] * l[*b] + l[*a] * dl[*b][k]);
        }
    }
    (n, dn)
}

fn inv3(j: [[f64; 3]; 3]) -> (f64, [[f64; 3]; 3]) {
    let det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1]) - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
    let id = 1.0 / det;
    let inv = [
        [
            (j[1][1] * j[2][2] - j[1][2] * j[2][1]) * id,
            (j[0][2] * j[2][1] - j[0][1] * j[2][2]) * id,
            (j[0][1] * j[1][2] - j[0][2] * j[1][1]) * id,
        ],
        [
            (j[1][2] * j[2][0] - j[1][0] * j[2][2]) * id,
            (j[0][0] * j[2][2] - j[0][2] * j[2][0]) * id,
            (j[0][2] * j[1][0] - j[0][0] * j[1][2]) * id,
        ],
        [
            (j[1][0] * j[2][1] - j[1][1] * j[2][0]) * id,
            (j[0][1] * j[2][0] - j[0][0] * j[2][1]) * id,
            (j[0][0] * j[1][1] - j[0][1] * j[1][0]) * id,
        ],
    ];
    (det, inv)
}

/// Physical gradients of the element shape functions at the quadrature points, with detJ·w.
/// Returns, per point, (N, ∇N, detJ·w). P1 uses a single point with exact volume.
pub(crate) fn element_gradients(
    x: &[[f64; 3]],
    order: ElementOrder,
    rule: &[QuadPoint<3>],
) -> Vec<(Vec<f64>, Vec<[f64; 3]>, f64)> {
    match order {
        ElementOrder::P1 => {
            let dn: [[f64; 3]; 4] = [[-1.0, -1.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            let (det, inv) = jacobian(x, &dn);
            let g = phys(&dn, &inv);
            vec![(vec![0.25; 4], g, det / 6.0)]
        }
        ElementOrder::P2 => rule
            .iter()
            .map(|q| {
                let (n, dn) = p2_shape(q.xi);
                let (det, inv) = jacobian(x, &dn);
                (n.to_vec(), phys(&dn, &inv), det * q.w)
            })
            .collect(),
    }
}

fn jacobian(x: &[[f64; 3]], dn: &[[f64; 3]]) -> (f64, [[f64; 3]; 3]) {
    let mut j = [[0.0; 3]; 3];
    for (xi, d) in x.iter().zip(dn) {
        for a in 0..3 {
            for b in 0..3 {
                j[a][b] += xi[a] * d[b];
            }
        }
    }
    inv3(j)
}

fn phys(dn: &[[f64; 3]], inv: &[[f64; 3]; 3]) -> Vec<[f64; 3]> {
    // ∇ₓN = J⁻ᵀ ∇_ξ N, i.e. (∇ₓN)_a = Σ_b ∂N/∂ξ_b (J⁻¹)_{b a}.
    dn.iter()
        .map(|d| {
            let mut g = [0.0; 3];
            for a in 0..3 {
                g[a] = d[0] * inv[0][a] + d[1] * inv[1][a] + d[2] * inv[2][a];
            }
            g
        })
        .collect()
}

/// Dense element stiffness (row-major, dof order node-major).
pub fn element_stiffness(x: &[[f64; 3]], order: ElementOrder, mat: &Material, rule: &[QuadPoint<3>]) -> Vec<f64> {
    let nen = x.len();
    let m = 3 * nen;
    let mut ke = vec![0.0; m * m];
    for (_, g, wdet) in element_gradients(x, order, rule) {
        for i in 0..nen {
            for j in 0..nen {
                let gij = dot(g[i], g[j]);
                for a in 0..3 {
                    for b in 0..3 {
                        let mut v = mat.lambda * g[i][a] * g[j][b] + mat.mu * g[i][b] * g[j][a];
                        if a == b {
                            v += mat.mu * gij;
                        }
                        ke[(3 * i + a) * m + 3 * j + b] += v * wdet;
                    }
                }
            }
        }
    }
    ke
}

/// Dense element consistent mass (row-major, dof order node-major).
pub fn element_mass(x: &[[f64; 3]], order: ElementOrder, density: f64, rule: &[QuadPoint<3>]) -> Vec<f64> {
    let nen = x.len();
    let m = 3 * nen;
    let mut me = vec![0.0; m * m];
    match order {
        ElementOrder::P1 => {
            let vol = crate::mesh::tet_volume6([x[0], x[1], x[2], x[3]]) / 6.0;
            for i in 0..4 {
                for j in 0..4 {
                    let v = density * vol / 20.0 * if i == j { 2.0 } else { 1.0 };
                    for a in 0..3 {
                        me[(3 * i + a) * m + 3 * j + a] = v;
                    }
                }
            }
        }
        ElementOrder::P2 => {
            for q in rule {
                let (n, dn) = p2_shape(q.xi);
                let (det, _) = jacobian(x, &dn);
                let w = density * det * q.w;
                for i in 0..nen {
                    for j in 0..nen {
                        let v = w * n[i] * n[j];
                        for a in 0..3 {
                            me[(3 * i + a) * m + 3 * j + a] += v;
                        }
                    }
                }
            }
        }
    }
    me
}

/// Global stiffness and mass matrices of a mesh (same pattern).
#[derive(Debug, Clone)]
pub struct AssembledSystem {
    /// Node-block pattern (shared by K and M, and by contact-free K_eff).
    pub pattern: BlockPattern,
    /// Stiffness K.
    pub stiffness: SymCsc,
    /// Mass M (consistent, or row-sum lumped on the diagonal of the same pattern).
    pub mass: SymCsc,
}

/// Assembles K and M. `lumped_mass` uses row-sum lumping (for P2 this gives negative corner masses, so
/// it is only offered for P1; for P2 it falls back to HRZ diagonal scaling).
pub fn assemble(mesh: &FemMesh, mat: &Material, lumped_mass: bool) -> AssembledSystem {
    let order = mesh.order();
    let pattern = BlockPattern::from_elements(mesh.n_nodes(), (0..mesh.n_tets()).map(|t| mesh.tet(t)));
    let rule_k = tet_rule(3);
    let rule_m = tet_rule(4);
    let elems: Vec<(Vec<f64>, Vec<f64>)> = (0..mesh.n_tets())
        .into_par_iter()
        .with_min_len(256)
        .map(|t| {
            let x: Vec<[f64; 3]> = mesh.tet(t).iter().map(|&v| mesh.nodes()[v]).collect();
            let ke = element_stiffness(&x, order, mat, &rule_k);
            let mut me = element_mass(&x, order, mat.density, &rule_m);
            if lumped_mass {
                lump(&mut me, 3 * x.len(), order);
            }
            (ke, me)
        })
        .collect();
    let mut kv = pattern.template.val.clone();
    let mut mv = pattern.template.val.clone();
    for (t, (ke, me)) in elems.iter().enumerate() {
        pattern.scatter(&mut kv, mesh.tet(t), ke);
        pattern.scatter(&mut mv, mesh.tet(t), me);
    }
    let mut stiffness = pattern.template.clone();
    stiffness.val = kv;
    let mut mass = pattern.template.clone();
    mass.val = mv;
    AssembledSystem { pattern, stiffness, mass }
}

fn lump(me: &mut [f64], m: usize, order: ElementOrder) {
    let total: f64 = (0..m).map(|i| me[i * m..(i + 1) * m].iter().sum::<f64>()).sum();
    let diag: Vec<f64> = (0..m).map(|i| me[i * m + i]).collect();
    let dsum: f64 = diag.iter().sum();
    for i in 0..m {
        let row: f64 = me[i * m..(i + 1) * m].iter().sum();
        for j in 0..m {
            me[i * m + j] = 0.0;
        }
        me[i * m + i] = match order {
            ElementOrder::P1 => row,
            // HRZ: diagonal scaled to preserve the total mass (positive for P2).
            ElementOrder::P2 => diag[i] * total / dsum,
        };
    }
}

/// Consistent nodal load of a unit outward normal traction (∫ Nᵢ n dA) on facet `f`, per facet node.
/// A pressure p gives the nodal forces −p times this.
pub fn facet_normal_load(mesh: &FemMesh, f: usize) -> Vec<[f64; 3]> {
    let facet = &mesh.facets()[f];
    let x: Vec<[f64; 3]> = facet.nodes.iter().map(|&v| mesh.nodes()[v]).collect();
    match mesh.order() {
        ElementOrder::P1 => {
            let n = cross(
                [x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]],
                [x[2][0] - x[0][0], x[2][1] - x[0][1], x[2][2] - x[0][2]],
            );
            // |n| = 2A; each node gets A/3 of the unit normal.
            let s = 1.0 / 6.0;
            vec![[n[0] * s, n[1] * s, n[2] * s]; 3]
        }
        ElementOrder::P2 => {
            let mut out = vec![[0.0; 3]; 6];
            for q in tri_rule(3) {
                let (n, dn) = p2_tri_shape(q.xi);
                let mut t1 = [0.0; 3];
                let mut t2 = [0.0; 3];
                for (xi, d) in x.iter().zip(dn.iter()) {
                    for k in 0..3 {
                        t1[k] += xi[k] * d[0];
                        t2[k] += xi[k] * d[1];
                    }
                }
                let c = cross(t1, t2);
                for i in 0..6 {
                    for k in 0..3 {
                        out[i][k] += n[i] * c[k] * q.w;
                    }
                }
            }
            out
        }
    }
}

/// Consistent nodal load of a uniform body force b [force/volume] (e.g. ρg), as a dof vector.
pub fn body_force_load(mesh: &FemMesh, b: [f64; 3]) -> Vec<f64> {
    let rule = tet_rule(3);
    let mut f = vec![0.0; mesh.n_dofs()];
    for t in 0..mesh.n_tets() {
        let nodes = mesh.tet(t);
        let x: Vec<[f64; 3]> = nodes.iter().map(|&v| mesh.nodes()[v]).collect();
        let w: Vec<f64> = match mesh.order() {
            ElementOrder::P1 => vec![crate::mesh::tet_volume6([x[0], x[1], x[2], x[3]]) / 24.0; 4],
            ElementOrder::P2 => {
                let mut w = vec![0.0; 10];
                for (n, _, wdet) in element_gradients(&x, ElementOrder::P2, &rule) {
                    for i in 0..10 {
                        w[i] += n[i] * wdet;
                    }
                }
                w
            }
        };
        for (i, &v) in nodes.iter().enumerate() {
            for k in 0..3 {
                f[3 * v + k] += w[i] * b[k];
            }
        }
    }
    f
}

/// Strain energy ½ uᵀ K u.
pub fn strain_energy(k: &SymCsc, u: &[f64]) -> f64 {
    let mut y = vec![0.0; u.len()];
    k.mul_vec(u, &mut y);
    0.5 * dot_slice(u, &y)
}

pub(crate) fn dot_slice(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Stress (Voigt order xx, yy, zz, yz, xz, xy) at the centroid of each tet for a dof vector `u`.
pub fn centroid_stress(mesh: &FemMesh, mat: &Material, u: &[f64]) -> Vec<[f64; 6]> {
    let order = mesh.order();
    let centroid = [QuadPoint { xi: [0.25, 0.25, 0.25], w: 1.0 / 6.0 }];
    (0..mesh.n_tets())
        .into_par_iter()
        .map(|t| {
            let nodes = mesh.tet(t);
            let x: Vec<[f64; 3]> = nodes.iter().map(|&v| mesh.nodes()[v]).collect();
            let (_, g, _) = element_gradients(&x, order, &centroid).remove(0);
            let mut h = [[0.0; 3]; 3];
            for (i, &v) in nodes.iter().enumerate() {
                for a in 0..3 {
                    for b in 0..3 {
                        h[a][b] += u[3 * v + a] * g[i][b];
                    }
                }
            }
            let tr = h[0][0] + h[1][1] + h[2][2];
            let s = |a: usize, b: usize| mat.mu * (h[a][b] + h[b][a]) + if a == b { mat.lambda * tr } else { 0.0 };
            [s(0, 0), s(1, 1), s(2, 2), s(1, 2), s(0, 2), s(0, 1)]
        })
        .collect()
}
