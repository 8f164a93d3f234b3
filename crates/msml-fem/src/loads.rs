//! Time profiles and loads: facet pressure (dead load −p(t)·n₀ in the reference configuration), point
//! forces and body force.
//!
//! Units: the profile's input values are multiplied by `unit_to_kpa` (e.g. [`MMHG_TO_KPA`]), so the
//! applied traction is in kPa; doubling the input doubles the load and zero input gives zero load.

/// 1 mmHg in kPa.
pub const MMHG_TO_KPA: f64 = 0.133322;

/// Shape of a load profile over one cycle time τ.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileShape {
    /// Constant value.
    Constant(f64),
    /// The original HiFlow3 pulse in its probable intent: `scale·max(0, 120 − 1920 (τ − centre)²)`
    /// (a parabola of peak 120·scale spanning centre ± 0.25 s; 1920 = 120/0.25²).
    LegacyPulse {
        /// Pulse centre within the cycle [s] (0.25 for material 20, 0.75 for 17 in the original).
        centre: f64,
        /// Scale (`NeumannMaterial*Pressure`).
        scale: f64,
    },
    /// Piecewise-linear table of (τ [s], value), sorted by τ; constant extrapolation outside.
    PiecewiseLinear(Vec<(f64, f64)>),
}

/// A time profile: shape, activity window [start, end] and optional period (cycle time τ = (t − start)
/// mod period, or t − start without a period).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeProfile {
    /// Shape.
    pub shape: ProfileShape,
    /// Start of the window [s]; zero before.
    pub start: f64,
    /// End of the window [s]; zero after (inclusive).
    pub end: f64,
    /// Cycle length [s] (1.0 in the original), `None` for no wrap.
    pub period: Option<f64>,
    /// Factor from the input unit to kPa (or to mN for forces); 1 for values already in kPa.
    pub unit_to_kpa: f64,
}

impl TimeProfile {
    /// Constant profile active at all times, value already in the target unit.
    pub fn constant(value: f64) -> TimeProfile {
        TimeProfile {
            shape: ProfileShape::Constant(value),
            start: f64::NEG_INFINITY,
            end: f64::INFINITY,
            period: None,
            unit_to_kpa: 1.0,
        }
    }

    /// The original pulse (probable intent) with input in mmHg, window [start, end], 1 s cycle.
    pub fn legacy_pulse_mmhg(centre: f64, scale: f64, start: f64, end: f64) -> TimeProfile {
        TimeProfile {
            shape: ProfileShape::LegacyPulse { centre, scale },
            start,
            end,
            period: Some(1.0),
            unit_to_kpa: MMHG_TO_KPA,
        }
    }

    /// Value at time t in the target unit.
    pub fn value(&self, t: f64) -> f64 {
        // Window test with a relative tolerance so that t = n·Δt rounding never flips a decision.
        let eps = 1e-9 * (1.0 + t.abs());
        if t < self.start - eps || t > self.end + eps {
            return 0.0;
        }
        let rel = if self.start.is_finite() { t - self.start } else { t };
        let tau = match self.period {
            Some(p) if p > 0.0 => {
                let r = rel.rem_euclid(p);
                // Snap to the cycle start when within rounding of a full period.
                if (p - r) < eps {
                    0.0
                } else {
                    r
                }
            }
            _ => rel,
        };
        let v = match &self.shape {
            ProfileShape::Constant(c) => *c,
            ProfileShape::LegacyPulse { centre, scale } => {
                let d = tau - centre;
                scale * (120.0 - 1920.0 * d * d).max(0.0)
            }
            ProfileShape::PiecewiseLinear(knots) => piecewise(knots, tau),
        };
        v * self.unit_to_kpa
    }
}

fn piecewise(knots: &[(f64, f64)], t: f64) -> f64 {
    match knots.len() {
        0 => 0.0,
        1 => knots[0].1,
        _ => {
            if t <= knots[0].0 {
                return knots[0].1;
            }
            let last = knots[knots.len() - 1];
            if t >= last.0 {
                return last.1;
            }
            let i = knots.partition_point(|k| k.0 <= t);
            let (t0, v0) = knots[i - 1];
            let (t1, v1) = knots[i];
            if t1 > t0 {
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            } else {
                v1
            }
        }
    }
}

/// Pressure on all boundary facets with the given materials: traction −p(t)·n₀ (n₀ outward, reference
/// configuration; a positive pressure pushes into the body).
#[derive(Debug, Clone, PartialEq)]
pub struct PressureLoad {
    /// Boundary material ids.
    pub materials: Vec<i32>,
    /// p(t) in kPa.
    pub profile: TimeProfile,
}

/// Where a point load or point constraint acts.
#[derive(Debug, Clone, PartialEq)]
pub enum PointTarget {
    /// A mesh node.
    Node(usize),
    /// Barycentric weights on the corner nodes of a boundary facet.
    Facet {
        /// Facet index.
        facet: usize,
        /// Weights of the facet's 3 corner nodes (sum 1).
        weights: [f64; 3],
    },
}

/// A point force (e.g. a chorda: direction vector × `ChordaePullStrength`), scaled by a profile.
#[derive(Debug, Clone, PartialEq)]
pub struct PointForce {
    /// Where it acts.
    pub target: PointTarget,
    /// Force vector [mN] at profile value 1.
    pub force: [f64; 3],
    /// Time factor (use `TimeProfile::constant(1.0)` for a constant force).
    pub profile: TimeProfile,
}
