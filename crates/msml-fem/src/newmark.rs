//! Newmark average-acceleration constants (β = 1/4, γ = 1/2) in the HiFlow3 notation, and the update of
//! (u, v, a). The same functions drive the mesh solver and the single-degree-of-freedom verification tests.
//!
//! Per step: K_eff = K + a0·M + a1·C,  R = F + M(a0 u + a2 v + a3 a) + C(a1 u + a4 v + a5 a),
//! K_eff u₊ = R,  a₊ = a0 (u₊ − u) − a2 v − a3 a,  v₊ = v + a6 a + a7 a₊.
//! With C = DampingFactor·(αM + βK) a constant load converges to K u = f for any α, β, Δt (the damping
//! terms cancel when v = a = 0), unlike the original's (1 + β·a1) K u = f.

/// Newmark constants a0..a7 for time step `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewmarkConstants {
    /// 1/(αΔt²)
    pub a0: f64,
    /// δ/(αΔt)
    pub a1: f64,
    /// 1/(αΔt)
    pub a2: f64,
    /// 1/(2α) − 1
    pub a3: f64,
    /// δ/α − 1
    pub a4: f64,
    /// Δt/2·(δ/α − 2)
    pub a5: f64,
    /// Δt(1 − δ)
    pub a6: f64,
    /// δΔt
    pub a7: f64,
}

impl NewmarkConstants {
    /// Average acceleration (α = 1/4, δ = 1/2) with step `dt`.
    pub fn average_acceleration(dt: f64) -> NewmarkConstants {
        Self::new(dt, 0.25, 0.5)
    }

    /// General Newmark constants with HiFlow3's α (= β_Newmark) and δ (= γ_Newmark).
    pub fn new(dt: f64, alpha: f64, delta: f64) -> NewmarkConstants {
        NewmarkConstants {
            a0: 1.0 / (alpha * dt * dt),
            a1: delta / (alpha * dt),
            a2: 1.0 / (alpha * dt),
            a3: 1.0 / (2.0 * alpha) - 1.0,
            a4: delta / alpha - 1.0,
            a5: dt / 2.0 * (delta / alpha - 2.0),
            a6: dt * (1.0 - delta),
            a7: delta * dt,
        }
    }

    /// History vectors: (a0 u + a2 v + a3 a, a1 u + a4 v + a5 a), to be multiplied by M and C.
    pub fn history(&self, u: &[f64], v: &[f64], a: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let hm = (0..u.len()).map(|i| self.a0 * u[i] + self.a2 * v[i] + self.a3 * a[i]).collect();
        let hc = (0..u.len()).map(|i| self.a1 * u[i] + self.a4 * v[i] + self.a5 * a[i]).collect();
        (hm, hc)
    }

    /// Updates (u, v, a) in place given the new displacement.
    pub fn finish_step(&self, u: &mut [f64], v: &mut [f64], a: &mut [f64], u_new: &[f64]) {
        for i in 0..u.len() {
            let a_new = self.a0 * (u_new[i] - u[i]) - self.a2 * v[i] - self.a3 * a[i];
            v[i] += self.a6 * a[i] + self.a7 * a_new;
            a[i] = a_new;
            u[i] = u_new[i];
        }
    }
}

/// Rayleigh damping C = factor·(α M + β K).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayleighDamping {
    /// Mass-proportional coefficient α [1/s].
    pub alpha: f64,
    /// Stiffness-proportional coefficient β [s].
    pub beta: f64,
    /// `DampingFactor`, multiplies both.
    pub factor: f64,
}

impl RayleighDamping {
    /// No damping.
    pub const NONE: RayleighDamping = RayleighDamping { alpha: 0.0, beta: 0.0, factor: 1.0 };
    /// Modal damping ratio ζ(ω) = factor·(α/(2ω) + βω/2).
    pub fn damping_ratio(&self, omega: f64) -> f64 {
        self.factor * (self.alpha / (2.0 * omega) + self.beta * omega / 2.0)
    }
}
