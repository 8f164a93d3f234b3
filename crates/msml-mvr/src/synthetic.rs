//! Parametric generators: an annotated open leaflet surface shaped like a segmentation (`SyntheticMitralValve`)
//! and a D-shaped annuloplasty ring polyline (`SyntheticAnnuloplastyRing`) placed on it.
//!
//! Frame: valve axis +z points to the atrium, the annulus centre is the origin, the commissures (IDs 0 and 8) lie
//! on the x axis (0 at −x), the anterior saddle horn (ID 4) at +y and the posterior annulus (ID 12) at −y.
//! Landmark k sits at angle θₖ = π − k·π/8, so IDs run clockwise seen from the atrium.

use std::f64::consts::PI;

use msml_geom::{CoordType, DataArray, TriSurface, P3, V3};

use crate::error::MvrError;
use crate::landmarks::{ANNULUS_OTHER, ANTERIOR, N_LANDMARKS, POSTERIOR, VERTEX_IDS};

/// Parameters of [`synthetic_valve`]; defaults describe a healthy-sized valve (docs/mvr.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveParams {
    /// Commissural width |P0 − P8| \[mm\].
    pub commissural_width: f64,
    /// Anteroposterior diameter |P4 − P12| \[mm\].
    pub ap_diameter: f64,
    /// Saddle height (range of landmark heights about the annulus plane) \[mm\].
    pub saddle_height: f64,
    /// Hinge-to-tip straight length of the anterior leaflet at the saddle horn \[mm\].
    pub anterior_leaflet_length: f64,
    /// Hinge-to-tip straight length of the posterior leaflet at ID 12 \[mm\].
    pub posterior_leaflet_length: f64,
    /// Annulus segments between consecutive landmarks.
    pub resolution: usize,
    /// Segments from the annulus to the free edge.
    pub radial_segments: usize,
}

impl Default for ValveParams {
    fn default() -> Self {
        ValveParams {
            commissural_width: 34.0,
            ap_diameter: 28.0,
            saddle_height: 6.0,
            anterior_leaflet_length: 23.0,
            posterior_leaflet_length: 14.0,
            resolution: 4,
            radial_segments: 16,
        }
    }
}

/// Leaflet length at the commissures relative to the central length.
const COMMISSURAL_FRACTION: f64 = 0.25;
/// Tangent angle of the leaflet profile from the downward axis at the hinge and at the free edge \[rad\]:
/// the leaflets hang into the ventricle and curve towards the valve centre.
const PROFILE_ANGLES: (f64, f64) = (15.0 * PI / 180.0, 65.0 * PI / 180.0);

fn param_check(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), MvrError> {
    if !(v >= lo && v <= hi) {
        return Err(MvrError::Parameter { name: name.into(), message: format!("{v} is outside [{lo}, {hi}]") });
    }
    Ok(())
}

/// Landmark angle of ID k.
pub fn landmark_angle(k: usize) -> f64 {
    PI - k as f64 * PI / 8.0
}

fn round_f32(p: P3) -> P3 {
    P3::new(p.x as f32 as f64, p.y as f32 as f64, p.z as f32 as f64)
}

/// Generate the annotated leaflet surface: two unwelded components (anterior IDs 0–8 + 17, posterior 8–15, 0 + 18),
/// annulus points 16 between the landmarks, Float32 points, Int32 `VertexIDs`, normals towards the atrium.
pub fn synthetic_valve(p: &ValveParams) -> Result<TriSurface, MvrError> {
    param_check("commissuralWidth", p.commissural_width, 10.0, 80.0)?;
    param_check("apDiameter", p.ap_diameter, 10.0, 80.0)?;
    param_check("saddleHeight", p.saddle_height, 0.0, 30.0)?;
    param_check("anteriorLeafletLength", p.anterior_leaflet_length, 2.0, 60.0)?;
    param_check("posteriorLeafletLength", p.posterior_leaflet_length, 2.0, 60.0)?;
    param_check("resolution", p.resolution as f64, 1.0, 64.0)?;
    param_check("radialSegments", p.radial_segments as f64, 1.0, 256.0)?;
    let (a, b, h) = (p.commissural_width / 2.0, p.ap_diameter / 2.0, p.saddle_height);
    let annulus = |t: f64| P3::new(a * t.cos(), b * t.sin(), -0.5 * h * (2.0 * t).cos());
    // Inward normal of the ellipse in the xy plane.
    let inward = |t: f64| {
        let n = V3::new(-t.cos() / a, -t.sin() / b, 0.0);
        n / n.norm()
    };
    let (g0, g1) = PROFILE_ANGLES;
    let dg = g1 - g0;
    // Profile offsets (inward, down) per unit curve length; the chord at s = 1 is scaled to the leaflet length.
    let prof = |s: f64| ((g0.cos() - (g0 + dg * s).cos()) / dg, ((g0 + dg * s).sin() - g0.sin()) / dg);
    let (ci, cd) = prof(1.0);
    let chord = (ci * ci + cd * cd).sqrt();
    let cols = 8 * p.resolution;
    let rows = p.radial_segments;
    let mut surf = TriSurface { coord_type: CoordType::Float32, ..Default::default() };
    let mut ids: Vec<i32> = Vec::new();
    for (leaflet, length, label, first_id) in
        [(0usize, p.anterior_leaflet_length, ANTERIOR, 0usize), (1, p.posterior_leaflet_length, POSTERIOR, 8)]
    {
        let base = surf.points.len() as u32;
        for j in 0..=cols {
            // Anterior: θ from π to 0; posterior: θ from 0 to −π (the last column repeats the ID-0 commissure).
            let t = if leaflet == 0 { PI - j as f64 * PI / cols as f64 } else { -(j as f64) * PI / cols as f64 };
            let psi = j as f64 * PI / cols as f64;
            let ell = length * (COMMISSURAL_FRACTION + (1.0 - COMMISSURAL_FRACTION) * psi.sin()) / chord;
            let (a0, u) = if leaflet == 1 && j == cols { (annulus(PI), inward(PI)) } else { (annulus(t), inward(t)) };
            let id = if j % p.resolution == 0 {
                ((first_id + j / p.resolution) % N_LANDMARKS) as i32
            } else {
                ANNULUS_OTHER as i32
            };
            for i in 0..=rows {
                let s = i as f64 / rows as f64;
                let (di, dd) = prof(s);
                surf.points.push(round_f32(a0 + u * (ell * di) - V3::z() * (ell * dd)));
                ids.push(if i == 0 { id } else { label as i32 });
            }
        }
        let idx = |j: usize, i: usize| base + (j * (rows + 1) + i) as u32;
        for j in 0..cols {
            for i in 0..rows {
                let (p00, p01, p10, p11) = (idx(j, i), idx(j, i + 1), idx(j + 1, i), idx(j + 1, i + 1));
                surf.triangles.push([p00, p10, p11]);
                surf.triangles.push([p00, p11, p01]);
            }
        }
    }
    // Orient like the real segmentation: mean normal towards the atrium (+z) and the axis.
    let mut mean = V3::zeros();
    for t in &surf.triangles {
        mean += crate::mesh::area_vector(&surf.points, t);
    }
    if mean.z < 0.0 {
        for t in surf.triangles.iter_mut() {
            t.swap(1, 2);
        }
    }
    surf.point_data.set(DataArray::int32(VERTEX_IDS, ids));
    Ok(surf)
}

/// Parameters of [`synthetic_ring`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingParams {
    /// Ring size = commissural (intertrigonal) width \[mm\], 24–40.
    pub size: f64,
    /// AP / commissural ratio (≈ 3:4 for Physio-like rings).
    pub ap_ratio: f64,
    /// Saddle-shaped (true) or planar ring.
    pub saddle: bool,
    /// Saddle height when `saddle` \[mm\].
    pub saddle_height: f64,
    /// Segments of the closed polyline (512 like the real ring: 513 points, the last repeating the first).
    pub segments: usize,
    /// Ring plane offset along the axis from the annulus plane \[mm\].
    pub offset_z: f64,
}

impl Default for RingParams {
    fn default() -> Self {
        RingParams { size: 34.0, ap_ratio: 0.75, saddle: true, saddle_height: 4.5, segments: 512, offset_z: 0.0 }
    }
}

/// Share of the AP diameter on the anterior side of the ring's commissural line: the anterior segment of a
/// Physio-like ring is flatter than the posterior one (D shape).
const ANTERIOR_SHARE: f64 = 0.35;

/// Generate the ring polyline: one line through `segments + 1` points, ID k at index `segments/16 · k`, the last
/// point repeating point 0 with ID 0, 16 elsewhere. Same centre (AP extent centred on the origin), axis and
/// landmark angles as [`synthetic_valve`].
pub fn synthetic_ring(p: &RingParams) -> Result<TriSurface, MvrError> {
    param_check("size", p.size, 24.0, 40.0)?;
    param_check("apRatio", p.ap_ratio, 0.4, 1.2)?;
    param_check("saddleHeight", p.saddle_height, 0.0, 20.0)?;
    param_check("offsetZ", p.offset_z, -50.0, 50.0)?;
    #[allow(clippy::manual_is_multiple_of)]
    // `is_multiple_of` is newer than the workspace's rust-version
    if p.segments < 16 || p.segments % 16 != 0 || p.segments > 1 << 20 {
        return Err(MvrError::Parameter {
            name: "numberOfPoints".into(),
            message: format!("segments {} must be a positive multiple of 16", p.segments),
        });
    }
    let a = p.size / 2.0;
    let ap = p.size * p.ap_ratio;
    let (ba, bp) = (ANTERIOR_SHARE * ap, (1.0 - ANTERIOR_SHARE) * ap);
    let shift = 0.5 * (bp - ba);
    let h = if p.saddle { p.saddle_height } else { 0.0 };
    let step = p.segments / N_LANDMARKS;
    let point = |t: f64, amp: f64| {
        let s = t.sin();
        let y = if s >= 0.0 { ba * s } else { bp * s } + shift;
        P3::new(a * t.cos(), y, p.offset_z - 0.5 * amp * (2.0 * t).cos())
    };
    // The D shape tilts the landmarks' LSQ plane slightly, so the amplitude that gives the requested saddle
    // height (measured about that plane) is found by a few fixed-point steps.
    let mut amp = h;
    if h > 0.0 {
        for _ in 0..8 {
            let lm: [P3; N_LANDMARKS] = std::array::from_fn(|k| point(landmark_angle(k), amp));
            let measured = crate::analytics::annulus_metrics(&lm).saddle_height;
            if measured > 0.0 {
                amp *= h / measured;
            }
        }
    }
    let mut surf = TriSurface { coord_type: CoordType::Float32, ..Default::default() };
    let mut ids = Vec::with_capacity(p.segments + 1);
    for i in 0..p.segments {
        let t = PI - i as f64 * 2.0 * PI / p.segments as f64;
        surf.points.push(round_f32(point(t, amp)));
        ids.push(if i % step == 0 { (i / step) as i32 } else { ANNULUS_OTHER as i32 });
    }
    surf.points.push(surf.points[0]);
    ids.push(0);
    surf.lines.push((0..=p.segments as u32).collect());
    surf.point_data.set(DataArray::int32(VERTEX_IDS, ids));
    Ok(surf)
}

/// A one-layer tetrahedral shell of thickness `thickness` around an oriented triangle surface: every vertex is
/// duplicated at ±thickness/2 along its area-weighted normal (copy `i + n` on the side the normals point to) and
/// every prism is split into three tets with index-based diagonals, so neighbouring prisms conform. All vertices
/// lie on the boundary, like the CGAL leaflet meshes. Meant for tests and quick runs without a mesher.
pub fn shell_tet_mesh(s: &TriSurface, thickness: f64) -> msml_geom::TetMesh {
    let n = s.points.len();
    let mut normals = vec![V3::zeros(); n];
    for t in &s.triangles {
        let a = crate::mesh::area_vector(&s.points, t);
        for &v in t {
            normals[v as usize] += a;
        }
    }
    let mut points = Vec::with_capacity(2 * n);
    for (p, m) in s.points.iter().zip(&normals) {
        let u = if m.norm() > 0.0 { m.normalize() } else { V3::z() };
        points.push(p - u * (0.5 * thickness));
    }
    for (p, m) in s.points.iter().zip(&normals) {
        let u = if m.norm() > 0.0 { m.normalize() } else { V3::z() };
        points.push(p + u * (0.5 * thickness));
    }
    let top = |v: u32| v + n as u32;
    let mut tets = Vec::with_capacity(3 * s.triangles.len());
    for t in &s.triangles {
        let mut v = *t;
        v.sort_unstable();
        let [a, b, c] = v;
        for mut tet in [[a, b, c, top(c)], [a, b, top(b), top(c)], [a, top(a), top(b), top(c)]] {
            let [p0, p1, p2, p3] = tet.map(|i| points[i as usize]);
            if (p1 - p0).cross(&(p2 - p0)).dot(&(p3 - p0)) < 0.0 {
                tet.swap(0, 1);
            }
            tets.push(tet);
        }
    }
    msml_geom::TetMesh { points, tets, ..Default::default() }
}
