//! `msml-closure`: what a surgeon asks of a closure run, measured on the deformed leaflet surfaces at peak
//! pressure (definitions: `../shared/docs/valve-closure.md` §4, choices in `docs/physics.md` "Closure metrics").
//!
//! * [`raster`] — the atrial view on the annulus plane: regurgitant orifice area, largest gap, tenting volume.
//! * [`cuts`] — the A1P1 / A2P2 / A3P3 planes: coaptation length, coaptation depth, tenting height and area.
//! * [`stress`] — area-weighted percentiles of von Mises and of the maximum in-plane principal stress per leaflet.
//! * [`evaluate`] — everything at once, as the `closure` / `stress` / `chordae` objects of `summary.json`.
//!
//! A pure library (plain arrays in, numbers out): the solver task maps its mesh and results onto
//! [`LeafletSurface`] and [`ClosureInput`]. Units: mm, kPa, mN in; forces are reported in N.

pub mod cuts;
pub mod frame;
pub mod ops;
pub mod raster;
pub mod run;
pub mod stress;

use serde::Serialize;

use frame::{add, clipped_area, norm, scale, tri_area_vector};
pub use frame::{AnnulusFrame, P3};

/// Errors with stable codes (`E8xx`).
#[derive(Debug, thiserror::Error)]
pub enum ClosureError {
    /// The annulus curve cannot define a plane and a commissural line.
    #[error("annulus curve: {0}")]
    Annulus(String),
    /// Array lengths or indices do not match.
    #[error("closure input: {0}")]
    Input(String),
    /// A non-finite coordinate or field value.
    #[error("non-finite value: {0}")]
    NonFinite(String),
    /// A parameter out of range.
    #[error("parameter: {0}")]
    Parameter(String),
}

impl ClosureError {
    /// The stable code (registered in msml-diag).
    pub fn code(&self) -> msml_core::Code {
        use msml_core::codes;
        match self {
            ClosureError::Annulus(_) => codes::E801,
            ClosureError::Input(_) => codes::E802,
            ClosureError::NonFinite(_) => codes::E803,
            ClosureError::Parameter(_) => codes::E804,
        }
    }
}

/// Which leaflet a surface triangle belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Leaflet {
    /// The anterior (aortic) leaflet, label 17.
    Anterior,
    /// The posterior (mural) leaflet, label 18.
    Posterior,
}

/// Which side of its leaflet a surface triangle faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The upper surface (labels 17/18): faces the atrium, carries the coaptation contact.
    Atrial,
    /// The lower surface (label 20): faces the ventricle, carries the pressure.
    Ventricular,
}

/// The boundary surfaces of the leaflets in the deformed configuration, triangles oriented outward from the
/// leaflet solid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LeafletSurface {
    /// Deformed positions \[mm\].
    pub points: Vec<P3>,
    /// Triangles (point indices).
    pub triangles: Vec<[usize; 3]>,
    /// Leaflet of each triangle.
    pub leaflet: Vec<Leaflet>,
    /// Side of each triangle.
    pub side: Vec<Side>,
}

impl LeafletSurface {
    /// Check array lengths, indices and finiteness.
    pub fn validate(&self) -> Result<(), ClosureError> {
        let t = self.triangles.len();
        if self.leaflet.len() != t || self.side.len() != t {
            return Err(ClosureError::Input(format!(
                "{t} triangles but {} leaflet and {} side labels",
                self.leaflet.len(),
                self.side.len()
            )));
        }
        if let Some((i, tri)) =
            self.triangles.iter().enumerate().find(|(_, tri)| tri.iter().any(|&v| v >= self.points.len()))
        {
            return Err(ClosureError::Input(format!(
                "triangle {i} {tri:?} refers past the {} points",
                self.points.len()
            )));
        }
        if let Some(i) = self.points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(ClosureError::NonFinite(format!("surface point {i}")));
        }
        Ok(())
    }

    /// Append another surface (its indices shifted).
    pub fn append(&mut self, other: &LeafletSurface) {
        let off = self.points.len();
        self.points.extend_from_slice(&other.points);
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
        self.leaflet.extend_from_slice(&other.leaflet);
        self.side.extend_from_slice(&other.side);
    }

    /// Vertex positions of triangle `t`.
    pub fn tri(&self, t: usize) -> [P3; 3] {
        let [a, b, c] = self.triangles[t];
        [self.points[a], self.points[b], self.points[c]]
    }

    /// Deformed area of triangle `t` \[mm²\].
    pub fn area(&self, t: usize) -> f64 {
        let [a, b, c] = self.tri(t);
        norm(tri_area_vector(a, b, c))
    }
}

/// The contact zone, from a per-point contact pressure: χᵢ = 1 where pᵢ > 0, else 0, interpolated linearly on
/// each triangle; a surface point is in contact where χ ≥ ½. This is the node-lumped measure (each contact node
/// represents its dual cell), shared by the coaptation area and the coaptation lengths.
pub(crate) fn contact_indicator(pressure: &[f64]) -> Vec<f64> {
    pressure.iter().map(|&p| if p > 0.0 { 1.0 } else { 0.0 }).collect()
}

/// Coaptation area \[mm²\]: the area in contact of each leaflet (anterior, posterior) and their mean.
pub fn coaptation_area(surface: &LeafletSurface, contact_pressure: &[f64]) -> (f64, f64, f64) {
    let chi = contact_indicator(contact_pressure);
    let (mut ant, mut post) = (0.0, 0.0);
    for (t, tri) in surface.triangles.iter().enumerate() {
        let a = clipped_area(surface.tri(t), [chi[tri[0]], chi[tri[1]], chi[tri[2]]], 0.5);
        match surface.leaflet[t] {
            Leaflet::Anterior => ant += a,
            Leaflet::Posterior => post += a,
        }
    }
    (ant, post, 0.5 * (ant + post))
}

/// Prolapse area \[mm²\]: atrial-side leaflet area more than `threshold` (2 mm) atrial of the annulus plane
/// (exact clip of each triangle at the height level).
pub fn prolapse_area(surface: &LeafletSurface, frame: &AnnulusFrame, threshold: f64) -> f64 {
    (0..surface.triangles.len())
        .filter(|&t| surface.side[t] == Side::Atrial)
        .map(|t| {
            let p = surface.tri(t);
            let z = [frame.local(p[0])[2], frame.local(p[1])[2], frame.local(p[2])[2]];
            clipped_area(p, z, threshold)
        })
        .sum()
}

/// Global force balance (valve-closure.md N8): the pressure resultant on the ventricular surfaces, F_p = −Δp Σ n A
/// (outward normals, deformed), plus the chordae forces on the leaflets plus the annulus reactions vanish at
/// equilibrium. Returns |F_p + F_chordae + F_annulus| / (Δp · A_annulus), A_annulus the projected annulus area:
/// the residual relative to the load the closed valve carries.
pub fn balance_residual(
    surface: &LeafletSurface,
    pressure_kpa: f64,
    chordae_forces_mn: &[P3],
    annulus_reactions_mn: &[P3],
    annulus_area_mm2: f64,
) -> f64 {
    let mut total = [0.0; 3];
    for t in (0..surface.triangles.len()).filter(|&t| surface.side[t] == Side::Ventricular) {
        let [a, b, c] = surface.tri(t);
        total = add(total, scale(tri_area_vector(a, b, c), -pressure_kpa));
    }
    for f in chordae_forces_mn.iter().chain(annulus_reactions_mn) {
        total = add(total, *f);
    }
    let load = pressure_kpa * annulus_area_mm2;
    if load > 0.0 {
        norm(total) / load
    } else {
        norm(total)
    }
}

/// Gap map \[mm\]: for every surface point of one leaflet only, the distance to the other leaflet's surface
/// (what the coaptation map shows while the solver has no contact pressure); 0 for points of both leaflets (the
/// welded commissures), NaN for points on no surface triangle (the inner layers of the shell).
pub fn leaflet_gap(s: &LeafletSurface) -> Vec<f64> {
    let mut owner = vec![0u8; s.points.len()];
    for (t, tri) in s.triangles.iter().enumerate() {
        let bit = if s.leaflet[t] == Leaflet::Anterior { 1 } else { 2 };
        for &v in tri {
            owner[v] |= bit;
        }
    }
    let mut gap: Vec<f64> = owner.iter().map(|&o| if o == 3 { 0.0 } else { f64::NAN }).collect();
    let points: Vec<msml_geom::P3> = s.points.iter().map(|p| msml_geom::P3::new(p[0], p[1], p[2])).collect();
    for (other, bit) in [(Leaflet::Posterior, 1u8), (Leaflet::Anterior, 2u8)] {
        let surf = msml_geom::TriSurface {
            points: points.clone(),
            triangles: (0..s.triangles.len())
                .filter(|&t| s.leaflet[t] == other)
                .map(|t| s.triangles[t].map(|v| v as u32))
                .collect(),
            ..Default::default()
        };
        let Ok(loc) = msml_geom::query::SurfaceLocator::new(&surf) else { continue };
        for (v, &o) in owner.iter().enumerate() {
            if o == bit {
                gap[v] = loc.closest_point(&points[v]).dist2.sqrt();
            }
        }
    }
    gap
}

/// Everything the metrics need, on the deformed configuration at peak pressure.
#[derive(Debug, Clone)]
pub struct ClosureInput<'a> {
    /// Leaflet boundary surfaces.
    pub surface: &'a LeafletSurface,
    /// Contact pressure per surface point \[kPa\] (> 0 in contact).
    pub contact_pressure: &'a [f64],
    /// Cauchy stress per surface triangle \[kPa\], Voigt order xx, yy, zz, yz, xz, xy (of the tet under it).
    pub triangle_stress: &'a [[f64; 6]],
    /// Deformed annulus curve, closed, clockwise seen from the atrium.
    pub annulus: &'a [P3],
    /// Indices in `annulus` of the anterolateral (landmark 0) and posteromedial (landmark 8) commissures.
    pub commissures: (usize, usize),
    /// Deformed chordal insertion points (excluded from the stress statistics with `exclusion_radius`).
    pub insertions: &'a [P3],
    /// Cable force per chorda \[mN\] (tension ≥ 0).
    pub chordae_tension_mn: &'a [f64],
    /// Resultant force of each chorda on the leaflet \[mN\] (for the balance).
    pub chordae_forces_mn: &'a [P3],
    /// Reaction forces at the annulus (Dirichlet) nodes \[mN\].
    pub annulus_reactions_mn: &'a [P3],
    /// Peak ventricular pressure \[kPa\].
    pub peak_pressure_kpa: f64,
    /// Every load step converged.
    pub converged: bool,
    /// Largest contact penetration at the last step \[mm\].
    pub max_penetration_mm: f64,
    /// Raster cell size for the atrial view \[mm\] (≤ 0.1).
    pub raster_mm: f64,
    /// Stress exclusion radius around sutures and chordal insertions \[mm\] (2).
    pub exclusion_radius_mm: f64,
    /// Prolapse threshold above the annulus plane \[mm\] (2).
    pub prolapse_mm: f64,
    /// A valve is closed when the orifice area is below this \[mm²\] (1).
    pub closed_below_mm2: f64,
}

/// The `closure` object of summary.json (key names are a contract).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ClosureSummary {
    /// Orifice area below the closed threshold.
    pub closed: bool,
    /// Regurgitant orifice area \[mm²\].
    pub regurgitant_orifice_area_mm2: f64,
    /// Largest free-edge gap \[mm\].
    pub max_free_edge_gap_mm: f64,
    /// Contact area, mean of both leaflets \[mm²\].
    pub coaptation_area_mm2: f64,
    /// Coaptation length per plane \[mm\].
    pub coaptation_length_mm: cuts::CoaptationLengths,
    /// Annulus plane to the coaptation point in A2P2 \[mm\].
    pub coaptation_depth_mm: f64,
    /// Deepest point of the tent below the annulus chord in A2P2 \[mm\].
    pub tenting_height_mm: f64,
    /// Tented area in A2P2 \[mm²\].
    pub tenting_area_mm2: f64,
    /// Volume between the annulus plane and the leaflets \[mm³\].
    pub tenting_volume_mm3: f64,
    /// Atrial leaflet area more than 2 mm atrial of the annulus plane \[mm²\].
    pub prolapse_area_mm2: f64,
    /// Peak ventricular pressure reached \[kPa\].
    pub peak_pressure_kpa: f64,
    /// Every load step converged.
    pub converged: bool,
    /// Largest contact penetration \[mm\].
    pub max_penetration_mm: f64,
    /// Relative global force balance (N8).
    pub balance_residual: f64,
}

/// The `chordae` object of summary.json.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ChordaeSummary {
    /// Tension per chorda \[N\].
    pub forces_n: Vec<f64>,
    /// Sum of the tensions \[N\].
    pub total_n: f64,
}

/// All closure outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureReport {
    /// The `closure` object.
    pub closure: ClosureSummary,
    /// The `stress` object (per leaflet).
    pub stress: stress::StressSummary,
    /// The `chordae` object.
    pub chordae: ChordaeSummary,
    /// The atrial-view raster (for pictures).
    pub raster: raster::Raster,
    /// The annulus frame.
    pub frame: AnnulusFrame,
    /// The three cuts (for pictures).
    pub cuts: Vec<cuts::Cut>,
}

impl ClosureReport {
    /// The three summary.json objects, keyed `closure`, `stress`, `chordae`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "closure": self.closure,
            "stress": self.stress,
            "chordae": self.chordae,
        })
    }
}

/// Compute every closure metric.
pub fn evaluate(input: &ClosureInput) -> Result<ClosureReport, ClosureError> {
    let s = input.surface;
    s.validate()?;
    if input.contact_pressure.len() != s.points.len() {
        return Err(ClosureError::Input(format!(
            "{} contact pressures for {} surface points",
            input.contact_pressure.len(),
            s.points.len()
        )));
    }
    if input.triangle_stress.len() != s.triangles.len() {
        return Err(ClosureError::Input(format!(
            "{} stress tensors for {} surface triangles",
            input.triangle_stress.len(),
            s.triangles.len()
        )));
    }
    if input.chordae_tension_mn.iter().chain(input.contact_pressure).any(|v| !v.is_finite()) {
        return Err(ClosureError::NonFinite("chordae tension or contact pressure".into()));
    }
    if !(input.raster_mm > 0.0 && input.raster_mm <= 0.1) {
        return Err(ClosureError::Parameter(format!("raster {} mm must be in (0, 0.1]", input.raster_mm)));
    }
    let frame = AnnulusFrame::new(input.annulus, input.commissures.0, input.commissures.1)?;
    let raster = raster::Raster::new(&frame, input.annulus, s, input.raster_mm)?;
    let orifice = raster.orifice_area();
    let (_, _, coapt_area) = coaptation_area(s, input.contact_pressure);
    let planes = cuts::cut_all(s, input.contact_pressure, &frame, input.annulus);
    let lengths = cuts::CoaptationLengths::from_cuts(&planes);
    let a2p2 = &planes[1];
    let mut exclusion: Vec<[P3; 2]> =
        (0..input.annulus.len()).map(|i| [input.annulus[i], input.annulus[(i + 1) % input.annulus.len()]]).collect();
    exclusion.extend(input.insertions.iter().map(|&p| [p, p]));
    let stress = stress::StressSummary::new(s, input.triangle_stress, &exclusion, input.exclusion_radius_mm)?;
    let balance = balance_residual(
        s,
        input.peak_pressure_kpa,
        input.chordae_forces_mn,
        input.annulus_reactions_mn,
        raster.annulus_area(),
    );
    let forces_n: Vec<f64> = input.chordae_tension_mn.iter().map(|f| f * 1e-3).collect();
    let total_n = forces_n.iter().sum();
    let closure = ClosureSummary {
        closed: orifice < input.closed_below_mm2,
        regurgitant_orifice_area_mm2: orifice,
        max_free_edge_gap_mm: raster.max_gap(),
        coaptation_area_mm2: coapt_area,
        coaptation_length_mm: lengths,
        coaptation_depth_mm: a2p2.coaptation_depth,
        tenting_height_mm: a2p2.tenting_height,
        tenting_area_mm2: a2p2.tenting_area,
        tenting_volume_mm3: raster.tenting_volume(),
        prolapse_area_mm2: prolapse_area(s, &frame, input.prolapse_mm),
        peak_pressure_kpa: input.peak_pressure_kpa,
        converged: input.converged,
        max_penetration_mm: input.max_penetration_mm,
        balance_residual: balance,
    };
    Ok(ClosureReport { closure, stress, chordae: ChordaeSummary { forces_n, total_n }, raster, frame, cuts: planes })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Closed polygon of radius r at height z, clockwise seen from +z, starting at −x (landmark 0's position).
    pub(crate) fn circle(r: f64, n: usize, z: f64) -> Vec<P3> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::PI - k as f64 * 2.0 * std::f64::consts::PI / n as f64;
                [r * t.cos(), r * t.sin(), z]
            })
            .collect()
    }

    /// Polar grid between radii `r0` (0: a disc with a centre point) and `r1`, height z(ρ, θ), normals +z,
    /// every triangle anterior/atrial.
    pub(crate) fn annular_plate(r0: f64, r1: f64, nt: usize, nr: usize, z: impl Fn(f64, f64) -> f64) -> LeafletSurface {
        let mut s = LeafletSurface::default();
        let tau = 2.0 * std::f64::consts::PI;
        let ring0 = if r0 == 0.0 { 1 } else { 0 };
        if r0 == 0.0 {
            s.points.push([0.0, 0.0, z(0.0, 0.0)]);
        }
        for i in ring0..=nr {
            let rho = r0 + (r1 - r0) * i as f64 / nr as f64;
            for k in 0..nt {
                let t = tau * k as f64 / nt as f64;
                s.points.push([rho * t.cos(), rho * t.sin(), z(rho, t)]);
            }
        }
        let idx = |i: usize, k: usize| -> usize {
            if r0 == 0.0 {
                if i == 0 {
                    0
                } else {
                    1 + (i - 1) * nt + k % nt
                }
            } else {
                i * nt + k % nt
            }
        };
        for i in 0..nr {
            for k in 0..nt {
                let (a, b, c, d) = (idx(i, k), idx(i, k + 1), idx(i + 1, k), idx(i + 1, k + 1));
                if r0 == 0.0 && i == 0 {
                    s.triangles.push([a, c, d]);
                } else {
                    s.triangles.push([a, d, b]);
                    s.triangles.push([a, c, d]);
                }
            }
        }
        let n = s.triangles.len();
        s.leaflet = vec![Leaflet::Anterior; n];
        s.side = vec![Side::Atrial; n];
        s
    }

    /// Rectangular grid plate over [x0, x1] × [y0, y1] at height z(x, y), nx × ny cells.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn plate(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        z: impl Fn(f64, f64) -> f64,
        leaflet: Leaflet,
        side: Side,
    ) -> LeafletSurface {
        let mut s = LeafletSurface::default();
        for j in 0..=ny {
            for i in 0..=nx {
                let px = x.0 + (x.1 - x.0) * i as f64 / nx as f64;
                let py = y.0 + (y.1 - y.0) * j as f64 / ny as f64;
                s.points.push([px, py, z(px, py)]);
            }
        }
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        for j in 0..ny {
            for i in 0..nx {
                s.triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                s.triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let n = s.triangles.len();
        s.leaflet = vec![leaflet; n];
        s.side = vec![side; n];
        s
    }

    /// Two flat leaflets hanging from a circular annulus of radius 12 mm in a V: anterior from y = 12 down to the
    /// centre line at depth 8 mm, then a vertical coaptation band (the two plates overlapping) from depth 8 to
    /// 13 mm; posterior mirrored. Contact on the band: every cut measures 5 mm, the coaptation point is at depth 8,
    /// the tent is the triangle (chord 24 mm, height 8 mm) → area 96 mm².
    pub(crate) fn v_valve() -> (LeafletSurface, Vec<f64>, Vec<P3>) {
        let mut s = LeafletSurface::default();
        let r = 12.0;
        // Sloped parts z = −8 (1 − |y| / r), in y ∈ [0, r] (anterior) and [−r, 0] (posterior), wider than the
        // annulus in x (the cuts only see the section).
        s.append(&plate((-14.0, 14.0), (0.0, r), 28, 24, |_, y| -8.0 * (1.0 - y / r), Leaflet::Anterior, Side::Atrial));
        s.append(&plate(
            (-14.0, 14.0),
            (-r, 0.0),
            28,
            24,
            |_, y| -8.0 * (1.0 + y / r),
            Leaflet::Posterior,
            Side::Atrial,
        ));
        let n_sloped = s.points.len();
        // Vertical bands at y = 0: a plate in (x, z) built in the plate helper's (x, y) then mapped.
        for leaflet in [Leaflet::Anterior, Leaflet::Posterior] {
            let mut band = plate((-14.0, 14.0), (-13.0, -8.0), 28, 10, |_, _| 0.0, leaflet, Side::Atrial);
            for p in band.points.iter_mut() {
                *p = [p[0], 0.0, p[1]];
            }
            s.append(&band);
        }
        // Contact on the band nodes at z = −8.5 … −13 (not the top row at −8): χ ≥ ½ from z = −8.25 to −13, 4.75 mm.
        let p: Vec<f64> =
            s.points.iter().enumerate().map(|(i, q)| if i >= n_sloped && q[2] < -8.4 { 1.0 } else { 0.0 }).collect();
        (s, p, circle(r, 256, 0.0))
    }

    #[test]
    fn evaluate_a_closed_and_an_open_v_valve() {
        let (s, p, annulus) = v_valve();
        let stress = vec![[100.0, 0.0, 0.0, 0.0, 0.0, 0.0]; s.triangles.len()];
        let input = ClosureInput {
            surface: &s,
            contact_pressure: &p,
            triangle_stress: &stress,
            annulus: &annulus,
            commissures: (0, 128),
            insertions: &[],
            chordae_tension_mn: &[200.0, 300.0],
            chordae_forces_mn: &[],
            annulus_reactions_mn: &[],
            peak_pressure_kpa: 16.0,
            converged: true,
            max_penetration_mm: 0.004,
            raster_mm: 0.1,
            exclusion_radius_mm: 2.0,
            prolapse_mm: 2.0,
            closed_below_mm2: 1.0,
        };
        let r = evaluate(&input).unwrap();
        let c = &r.closure;
        assert!(c.closed && c.regurgitant_orifice_area_mm2 == 0.0 && c.max_free_edge_gap_mm == 0.0, "{c:?}");
        assert!((c.coaptation_length_mm.a2p2 - 4.75).abs() < 1e-9);
        assert!((c.coaptation_depth_mm - 8.25).abs() < 1e-9);
        // Cone-like tent: the V over a disc, volume ∫∫ 8 (1 − |y|/12) over the disc of radius 12.
        assert!(c.tenting_volume_mm3 > 0.0 && c.prolapse_area_mm2 == 0.0);
        assert_eq!(r.chordae.forces_n, vec![0.2, 0.3]);
        assert!((r.chordae.total_n - 0.5).abs() < 1e-15);
        let json = r.to_json();
        let keys: Vec<&String> = json["closure"].as_object().unwrap().keys().collect();
        let want = [
            "closed",
            "regurgitant_orifice_area_mm2",
            "max_free_edge_gap_mm",
            "coaptation_area_mm2",
            "coaptation_length_mm",
            "coaptation_depth_mm",
            "tenting_height_mm",
            "tenting_area_mm2",
            "tenting_volume_mm3",
            "prolapse_area_mm2",
            "peak_pressure_kpa",
            "converged",
            "max_penetration_mm",
            "balance_residual",
        ];
        let mut sorted_want: Vec<&str> = want.to_vec();
        sorted_want.sort();
        assert_eq!(keys, sorted_want);
        assert_eq!(json["stress"]["anterior"]["von_mises_kpa"]["p95"], 100.0);
        assert_eq!(json["chordae"]["forces_n"].as_array().unwrap().len(), 2);

        // Pull the posterior leaflet back by 2 mm (a slit orifice 2 mm wide across the annulus).
        let mut open = s.clone();
        for (t, tri) in s.triangles.iter().enumerate() {
            if s.leaflet[t] == Leaflet::Posterior {
                for &v in tri {
                    open.points[v][1] = s.points[v][1].min(0.0) - 2.0;
                }
            }
        }
        let none = vec![0.0; open.points.len()];
        let r = evaluate(&ClosureInput { surface: &open, contact_pressure: &none, ..input.clone() }).unwrap();
        let c = &r.closure;
        // The slit y ∈ (−2, 0) within the circle of radius 12: ∫ 2 √(144 − y²) dy ≈ 47.7 mm², to one raster row
        // (its edges fall on cell centres here: 19 of 20 rows open, 46.0 mm²; the gap reads 1.9 mm).
        let want = {
            let f = |y: f64| 2.0 * (144.0 - y * y).sqrt();
            (0..200).map(|k| f(-2.0 + (k as f64 + 0.5) * 0.01) * 0.01).sum::<f64>()
        };
        assert!(!c.closed && (c.regurgitant_orifice_area_mm2 - want).abs() < 24.0 * 0.1 + 0.1, "{c:?}");
        assert!((c.max_free_edge_gap_mm - 2.0).abs() <= 0.1 + 1e-9, "{}", c.max_free_edge_gap_mm);
        assert_eq!(c.coaptation_length_mm.min, 0.0);
    }

    #[test]
    fn gap_between_two_parallel_plates() {
        // Anterior plate at z = 0, posterior plate at z = 1.5 over the same square: every point 1.5 mm from the
        // other leaflet; a shared point (both leaflets) reads 0, a point on no triangle NaN.
        let mut s = plate((0.0, 4.0), (0.0, 4.0), 4, 4, |_, _| 0.0, Leaflet::Anterior, Side::Atrial);
        s.append(&plate((0.0, 4.0), (0.0, 4.0), 4, 4, |_, _| 1.5, Leaflet::Posterior, Side::Atrial));
        s.points.push([9.0, 9.0, 9.0]);
        let g = leaflet_gap(&s);
        assert!(g[..50].iter().all(|&d| (d - 1.5).abs() < 1e-12), "{g:?}");
        assert!(g[50].is_nan());
        // Move the posterior plate sideways by 6 mm: the corner nearest to the anterior plate is √(2² + 1.5²) away.
        for p in s.points[25..50].iter_mut() {
            p[0] += 6.0;
        }
        let g = leaflet_gap(&s);
        assert!((g[25] - (4.0f64 + 2.25).sqrt()).abs() < 1e-12, "{}", g[25]);
        // Weld point 0 into the posterior leaflet: it belongs to both.
        s.triangles.push([0, 25, 26]);
        s.leaflet.push(Leaflet::Posterior);
        s.side.push(Side::Atrial);
        assert_eq!(leaflet_gap(&s)[0], 0.0);
    }

    #[test]
    fn coaptation_area_of_a_band() {
        // Two 10 × 10 plates, h = 0.5; contact where 3 < x < 6 with the edges between node columns (3.25 ... no):
        // nodes at x = 0, 0.5, …; contact nodes x ∈ {3.5, …, 5.5} → the χ = ½ level at 3.25 and 5.75: 2.5 mm wide.
        let a = plate((0.0, 10.0), (0.0, 10.0), 20, 20, |_, _| 0.0, Leaflet::Anterior, Side::Atrial);
        let mut s = a.clone();
        s.append(&plate((0.0, 10.0), (0.0, 10.0), 20, 20, |_, _| 0.0, Leaflet::Posterior, Side::Atrial));
        let p: Vec<f64> = s.points.iter().map(|q| if q[0] > 3.2 && q[0] < 5.7 { 1.0 } else { 0.0 }).collect();
        let (ant, post, mean) = coaptation_area(&s, &p);
        assert!((ant - 25.0).abs() < 1e-9 && (post - 25.0).abs() < 1e-9 && (mean - 25.0).abs() < 1e-9, "{ant}");
        // Only the posterior in contact: the mean halves.
        let p2: Vec<f64> = p.iter().enumerate().map(|(i, &v)| if i < a.points.len() { 0.0 } else { v }).collect();
        let (ant, _, mean) = coaptation_area(&s, &p2);
        assert_eq!(ant, 0.0);
        assert!((mean - 12.5).abs() < 1e-9);
    }

    #[test]
    fn prolapse_area_of_a_tilted_plate() {
        // Plate z = 0.4 x over x ∈ [0, 10]: z > 2 for x > 5 → 5 × 4 mm in projection, × √(1 + 0.16) in 3-D.
        let annulus = circle(20.0, 64, 0.0);
        let frame = AnnulusFrame::new(&annulus, 0, 32).unwrap();
        let s = plate((0.0, 10.0), (0.0, 4.0), 7, 3, |x, _| 0.4 * x, Leaflet::Posterior, Side::Atrial);
        let want = 20.0 * (1.16f64).sqrt();
        assert!((prolapse_area(&s, &frame, 2.0) - want).abs() < 1e-9);
        let mut v = s.clone();
        v.side = vec![Side::Ventricular; v.triangles.len()];
        assert_eq!(prolapse_area(&v, &frame, 2.0), 0.0);
    }

    #[test]
    fn balance_of_a_pressurised_disc_held_at_its_rim() {
        // A flat disc of radius 10 mm under 16 kPa on its ventricular (−z-facing) side: the pressure pushes it up
        // with 16 π 100 mN; annulus reactions pulling down by the same amount balance it exactly.
        let mut s = annular_plate(0.0, 10.0, 64, 8, |_, _| 0.0);
        for t in s.triangles.iter_mut() {
            t.swap(1, 2); // outward normal −z: the ventricular face
        }
        s.side = vec![Side::Ventricular; s.triangles.len()];
        let area: f64 = (0..s.triangles.len()).map(|t| s.area(t)).sum();
        let up = 16.0 * area;
        let n = 64;
        let reactions: Vec<P3> = (0..n).map(|_| [0.0, 0.0, -up / n as f64]).collect();
        let r = balance_residual(&s, 16.0, &[], &reactions, area);
        assert!(r < 1e-14, "{r}");
        // Half of it carried by the chordae, half by the annulus: still balanced.
        let half: Vec<P3> = reactions.iter().map(|f| scale(*f, 0.5)).collect();
        let chordae = vec![[0.0, 0.0, -up / 4.0], [0.0, 0.0, -up / 4.0]];
        assert!(balance_residual(&s, 16.0, &chordae, &half, area) < 1e-14);
        // Missing the chordae: half the load unbalanced.
        assert!((balance_residual(&s, 16.0, &[], &half, area) - 0.5).abs() < 1e-12);
    }
}
