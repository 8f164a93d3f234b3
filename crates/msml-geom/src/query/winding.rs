//! Generalized winding number (Jacobson et al. 2013) with a hierarchical far-field approximation
//! (Barill et al. 2018, expansion to third order): a BVH node whose triangles are all far away contributes the
//! Taylor expansion of its solid angle about the node centre (dipole, first- and second-moment terms); near
//! nodes are summed exactly per triangle (Van Oosterom–Strackee), so the result is exact close to the
//! surface where the inside/outside decision is delicate.

use std::f64::consts::PI;

use rayon::prelude::*;

use super::bvh::Bvh;
use super::locator::{checked_corners, corner_boxes, ClosestHit, SurfaceLocator};
use super::primitives::solid_angle;
use super::QueryError;
use crate::model::{TriSurface, P3, V3};

/// Default far-field acceptance ratio β: a node is approximated when `|q − centre| > β · radius`.
/// The truncation error of the third-order expansion is O((radius/distance)³) of a node's contribution. With
/// β = 2.5 the totals stay within 2e-3 of the exact value on the test shapes (`tests/query_inside.rs`; 1e-4 at
/// β = 4), far below the ½ threshold of the inside test, while the exact per-triangle sum still governs
/// points near the surface (a node is only approximated when the query is farther than β node radii from
/// every triangle of it).
pub const DEFAULT_BETA: f64 = 2.5;

#[derive(Debug, Clone)]
struct Dipole {
    /// Area-weighted centroid.
    centre: P3,
    /// Sum of area vectors ½ (b−a)×(c−a).
    area: V3,
    /// First moment Σ A_t (x̄_t − centre)ᵀ (row i: area component i).
    moment: M3,
    /// Second moment: `second[i]` = Σ_t n_ti ∫_t d dᵀ dA with d = x − centre (each symmetric).
    second: [M3; 3],
    /// Radius of a ball around `centre` containing all the node's triangles.
    radius: f64,
}

type M3 = nalgebra::Matrix3<f64>;

/// Winding-number evaluator for a (nominally closed, outward-oriented) triangle surface.
/// `w ≈ 1` inside, `≈ 0` outside; for an inward-oriented surface the sign flips.
#[derive(Debug, Clone)]
pub struct WindingNumber {
    bvh: Bvh,
    corners: Vec<[P3; 3]>,
    dipoles: Vec<Dipole>,
    beta: f64,
}

impl WindingNumber {
    /// Build with [`DEFAULT_BETA`].
    pub fn new(surface: &TriSurface) -> Result<Self, QueryError> {
        Self::with_beta(surface, DEFAULT_BETA)
    }

    /// Build with a custom far-field ratio β (larger = more exact, slower; `f64::INFINITY` = exact sum).
    pub fn with_beta(surface: &TriSurface, beta: f64) -> Result<Self, QueryError> {
        let corners = checked_corners(surface)?;
        let bvh = Bvh::build(&corner_boxes(&corners));
        let corners: Vec<[P3; 3]> = bvh.order.iter().map(|&t| corners[t as usize]).collect();
        let zero = Dipole {
            centre: P3::origin(),
            area: V3::zeros(),
            moment: M3::zeros(),
            second: [M3::zeros(); 3],
            radius: 0.0,
        };
        let mut dipoles = vec![zero; bvh.nodes.len()];
        // Pre-order storage: children have larger indices, so a reverse sweep is bottom-up.
        for ni in (0..bvh.nodes.len()).rev() {
            let n = &bvh.nodes[ni];
            dipoles[ni] = if n.is_leaf() {
                let s = n.start_or_right as usize;
                leaf_dipole(&corners[s..s + n.count as usize])
            } else {
                let (l, r) = (ni + 1, n.start_or_right as usize);
                merge_dipoles(&dipoles[l], &dipoles[r])
            };
        }
        Ok(WindingNumber { bvh, corners, dipoles, beta })
    }

    /// Generalized winding number at `p` (1 inside, 0 outside a closed outward surface).
    pub fn winding_number(&self, p: &P3) -> f64 {
        let mut sum = 0.0;
        let mut stack = vec![0usize];
        while let Some(ni) = stack.pop() {
            let d = &self.dipoles[ni];
            let r = d.centre - p;
            let dist = r.norm();
            if dist > self.beta * d.radius {
                sum += far_field(d, &r, dist);
                continue;
            }
            let n = &self.bvh.nodes[ni];
            if n.is_leaf() {
                let s = n.start_or_right as usize;
                for [a, b, c] in &self.corners[s..s + n.count as usize] {
                    sum += solid_angle(p, a, b, c);
                }
            } else {
                stack.push(n.start_or_right as usize);
                stack.push(ni + 1);
            }
        }
        sum / (4.0 * PI)
    }

    /// Exact winding number (sum over every triangle): the reference for the hierarchical one.
    pub fn winding_number_exact(&self, p: &P3) -> f64 {
        self.corners.iter().map(|[a, b, c]| solid_angle(p, a, b, c)).sum::<f64>() / (4.0 * PI)
    }

    /// True when the winding number exceeds ½.
    pub fn inside(&self, p: &P3) -> bool {
        self.winding_number(p) > 0.5
    }

    /// Inside flags for many points, in parallel, order-preserving.
    pub fn inside_many(&self, ps: &[P3]) -> Vec<bool> {
        ps.par_iter().with_min_len(64).map(|p| self.inside(p)).collect()
    }
}

/// Signed distance to a closed surface: magnitude from the exact closest point, sign from the winding
/// number (negative inside).
#[derive(Debug, Clone)]
pub struct SignedDistance {
    /// Closest-point locator.
    pub locator: SurfaceLocator,
    /// Inside test.
    pub winding: WindingNumber,
}

impl SignedDistance {
    /// Build both structures.
    pub fn new(surface: &TriSurface) -> Result<Self, QueryError> {
        Ok(SignedDistance { locator: SurfaceLocator::new(surface)?, winding: WindingNumber::new(surface)? })
    }

    /// Signed distance \[mm\] (negative inside) and the closest hit.
    pub fn signed_distance_hit(&self, p: &P3) -> (f64, ClosestHit) {
        let h = self.locator.closest_point(p);
        let d = h.dist2.sqrt();
        (if self.winding.inside(p) { -d } else { d }, h)
    }

    /// Signed distance \[mm\], negative inside.
    pub fn signed_distance(&self, p: &P3) -> f64 {
        self.signed_distance_hit(p).0
    }

    /// True inside the surface.
    pub fn inside(&self, p: &P3) -> bool {
        self.winding.inside(p)
    }

    /// Winding number at `p`.
    pub fn winding_number(&self, p: &P3) -> f64 {
        self.winding.winding_number(p)
    }
}

/// Moments of a leaf's triangles about their area-weighted centroid.
fn leaf_dipole(tris: &[[P3; 3]]) -> Dipole {
    let mut area = V3::zeros();
    let mut wsum = 0.0;
    let mut csum = V3::zeros();
    let mut plain = V3::zeros();
    for [a, b, c] in tris {
        let av = (b - a).cross(&(c - a)) * 0.5;
        let w = av.norm();
        let cen = (a.coords + b.coords + c.coords) / 3.0;
        area += av;
        wsum += w;
        csum += cen * w;
        plain += cen;
    }
    let centre = P3::from(if wsum > 0.0 { csum / wsum } else { plain / tris.len() as f64 });
    let radius = tris.iter().flatten().map(|p| (p - centre).norm()).fold(0.0, f64::max);
    let mut moment = M3::zeros();
    let mut second = [M3::zeros(); 3];
    for [a, b, c] in tris {
        let av = (b - a).cross(&(c - a)) * 0.5;
        let ds = [a - centre, b - centre, c - centre];
        let sum = ds[0] + ds[1] + ds[2];
        moment += av * (sum / 3.0).transpose();
        // ∫_t d dᵀ dA = (a_t/12)(Σ dᵢdᵢᵀ + (Σdᵢ)(Σdᵢ)ᵀ); multiplied by n_t this is A_t/12 · (…).
        let q = ds.iter().map(|x| x * x.transpose()).sum::<M3>() + sum * sum.transpose();
        for (i, si) in second.iter_mut().enumerate() {
            *si += q * (av[i] / 12.0);
        }
    }
    Dipole { centre, area, moment, second, radius }
}

/// Moments of a parent node from its children, shifted to the parent's centre (d' = d + s, s = c_child − c):
/// M' = M + N sᵀ and T'_ijk = T_ijk + M_ij s_k + s_j M_ik + N_i s_j s_k.
fn merge_dipoles(l: &Dipole, r: &Dipole) -> Dipole {
    let (wl, wr) = (l.area.norm(), r.area.norm());
    let centre = if wl + wr > 0.0 {
        P3::from((l.centre.coords * wl + r.centre.coords * wr) / (wl + wr))
    } else {
        P3::from((l.centre.coords + r.centre.coords) * 0.5)
    };
    let radius = [l, r].iter().map(|c| (c.centre - centre).norm() + c.radius).fold(0.0, f64::max);
    let mut moment = M3::zeros();
    let mut second = [M3::zeros(); 3];
    for ch in [l, r] {
        let sv = ch.centre - centre;
        moment += ch.moment + ch.area * sv.transpose();
        for (i, si) in second.iter_mut().enumerate() {
            let mi = ch.moment.row(i).transpose();
            *si += ch.second[i] + mi * sv.transpose() + sv * mi.transpose() + sv * sv.transpose() * ch.area[i];
        }
    }
    Dipole { centre, area: l.area + r.area, moment, second, radius }
}

/// Solid angle of a far node: Ω ≈ f(c)·N + J(c) : M + ½ H(c) ⋮ T, with f(x) = (x−q)/|x−q|³ evaluated at
/// r = c − q, J = ∂f/∂x = I/ρ³ − 3 r rᵀ/ρ⁵ and H_ijk = −3(δ_ij r_k + δ_ik r_j + δ_jk r_i)/ρ⁵ + 15 r_i r_j r_k/ρ⁷.
fn far_field(d: &Dipole, r: &V3, dist: f64) -> f64 {
    let r2 = dist * dist;
    let r3 = r2 * dist;
    let r5 = r3 * r2;
    let r7 = r5 * r2;
    let m = &d.moment;
    let t = &d.second;
    let mut u = 0.0; // Σ_ik T_iik r_k (T is symmetric in j,k, so this term appears twice)
    let mut v = 0.0; // Σ_ij T_ijj r_i
    let mut cubic = 0.0; // Σ_ijk T_ijk r_i r_j r_k
    for i in 0..3 {
        u += t[i].row(i).transpose().dot(r);
        v += t[i].trace() * r[i];
        cubic += r[i] * r.dot(&(t[i] * r));
    }
    r.dot(&d.area) / r3 + m.trace() / r3 - 3.0 * r.dot(&(m * r)) / r5
        + 0.5 * (-3.0 * (2.0 * u + v) / r5 + 15.0 * cubic / r7)
}
