//! Annulus landmarks (`VertexIDs` 0–15, docs §1): extraction with validation, orientation, LSQ plane.

use msml_geom::{ArrayValues, TriSurface, P3, V3};
use nalgebra::Matrix3;

use crate::error::MvrError;

/// Name of the landmark point array on segmentations and rings.
pub const VERTEX_IDS: &str = "VertexIDs";
/// Number of annulus landmarks (IDs 0–15).
pub const N_LANDMARKS: usize = 16;
/// Label of "other annulus points".
pub const ANNULUS_OTHER: i64 = 16;
/// Label of the anterior leaflet.
pub const ANTERIOR: i64 = 17;
/// Label of the posterior leaflet.
pub const POSTERIOR: i64 = 18;

/// The `VertexIDs` array of `s` as integers, validated (present, one component, one value per point, integer type).
pub fn vertex_ids(input: &str, s: &TriSurface) -> Result<Vec<i64>, MvrError> {
    let a = s.point_data.get(VERTEX_IDS).ok_or_else(|| MvrError::VertexIds {
        input: input.into(),
        message: format!("no `{VERTEX_IDS}` point array (the landmark annotation is required)"),
    })?;
    if a.components != 1 || a.values.len() != s.points.len() {
        return Err(MvrError::VertexIds {
            input: input.into(),
            message: format!(
                "`{VERTEX_IDS}` has {} components × {} values, expected 1 × {} (one per point)",
                a.components,
                a.values.len() / a.components.max(1),
                s.points.len()
            ),
        });
    }
    match &a.values {
        ArrayValues::Float32(_) | ArrayValues::Float64(_) => {
            let v = a.values.to_f64_vec();
            if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| x.fract() != 0.0 || !x.is_finite()) {
                return Err(MvrError::VertexIds {
                    input: input.into(),
                    message: format!("`{VERTEX_IDS}` value {x} at point {i} is not an integer"),
                });
            }
            Ok(v.into_iter().map(|x| x as i64).collect())
        }
        _ => Ok(a.values.to_i64_vec()),
    }
}

/// The 16 annulus landmarks of one input, plus what validation noticed.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnulusLandmarks {
    /// Landmark k at index k.
    pub points: [P3; N_LANDMARKS],
    /// Point index (in the input) each landmark was taken from (the last occurrence, as the original).
    pub source_index: [usize; N_LANDMARKS],
    /// Human-readable warnings (duplicate IDs with differing coordinates).
    pub warnings: Vec<String>,
}

/// Duplicates closer than this are the same point (the commissures occur once per unwelded leaflet).
const SAME_POINT: f64 = 1e-6;

/// Collect landmarks 0–15 from `points`/`ids`. The last occurrence wins (compatibility); differing duplicates
/// produce a warning; any missing ID is an error listing all missing IDs with their anatomical names.
pub fn collect_landmarks(input: &str, points: &[P3], ids: &[i64]) -> Result<AnnulusLandmarks, MvrError> {
    let mut found: [Option<usize>; N_LANDMARKS] = [None; N_LANDMARKS];
    let mut warnings = Vec::new();
    for (i, &id) in ids.iter().enumerate() {
        if (0..N_LANDMARKS as i64).contains(&id) {
            let k = id as usize;
            if let Some(prev) = found[k] {
                let d = (points[prev] - points[i]).norm();
                if d > SAME_POINT {
                    warnings.push(format!(
                        "{input}: landmark {k} occurs at points {prev} and {i}, {d:.4} mm apart; using point {i} (the last)"
                    ));
                }
            }
            found[k] = Some(i);
        }
    }
    let missing: Vec<u32> = (0..N_LANDMARKS as u32).filter(|&k| found[k as usize].is_none()).collect();
    if !missing.is_empty() {
        return Err(MvrError::MissingLandmarks { input: input.into(), missing });
    }
    let source_index: [usize; N_LANDMARKS] = std::array::from_fn(|k| found[k].unwrap_or(0));
    let pts: [P3; N_LANDMARKS] = std::array::from_fn(|k| points[source_index[k]]);
    Ok(AnnulusLandmarks { points: pts, source_index, warnings })
}

/// Vector area ½ Σ (Pᵢ − c) × (Pᵢ₊₁ − c) of the closed polygon (docs §1). Seen from the side it points to, the
/// polygon runs counter-clockwise.
pub fn vector_area(poly: &[P3]) -> V3 {
    if poly.is_empty() {
        return V3::zeros();
    }
    let c = centroid(poly);
    let mut a = V3::zeros();
    for i in 0..poly.len() {
        let p = poly[i] - c;
        let q = poly[(i + 1) % poly.len()] - c;
        a += p.cross(&q) * 0.5;
    }
    a
}

/// Arithmetic mean of points.
pub fn centroid(pts: &[P3]) -> P3 {
    let mut s = V3::zeros();
    for p in pts {
        s += p.coords;
    }
    P3::from(s / pts.len().max(1) as f64)
}

/// Least-squares plane through points: (centroid, unit normal). The normal's sign is arbitrary here; see
/// [`atrial_axis`].
pub fn lsq_plane(pts: &[P3]) -> (P3, V3) {
    let c = centroid(pts);
    let mut m = Matrix3::<f64>::zeros();
    for p in pts {
        let d = p - c;
        m += d * d.transpose();
    }
    let e = m.symmetric_eigen();
    let mut imin = 0;
    for i in 1..3 {
        if e.eigenvalues[i] < e.eigenvalues[imin] {
            imin = i;
        }
    }
    let n: V3 = e.eigenvectors.column(imin).into_owned();
    // Deterministic sign before orientation: largest component positive.
    let n = if n[n.iamax()] < 0.0 { -n } else { n };
    (c, n.normalize())
}

/// The atrial axis: the LSQ-plane normal of the 16 landmarks oriented towards the atrium. IDs 0–15 run clockwise
/// seen from the atrium (docs §1), so the landmark polygon's vector area points away from the atrium.
pub fn atrial_axis(landmarks: &[P3; N_LANDMARKS]) -> (P3, V3) {
    let (c, n) = lsq_plane(landmarks);
    let a = vector_area(landmarks);
    if a.dot(&n) > 0.0 {
        (c, -n)
    } else {
        (c, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(clockwise_from_top: bool) -> Vec<P3> {
        (0..16)
            .map(|k| {
                let t = std::f64::consts::PI - k as f64 * std::f64::consts::TAU / 16.0;
                let t = if clockwise_from_top { t } else { -t };
                P3::new(10.0 * t.cos(), 10.0 * t.sin(), 0.5 * (2.0 * t).cos())
            })
            .collect()
    }

    #[test]
    fn clockwise_polygon_gives_plus_z_atrial_axis() {
        let p = circle(true);
        let a = vector_area(&p);
        assert!(a.z < 0.0, "clockwise seen from +z has vector area along -z: {a:?}");
        let lm: [P3; 16] = std::array::from_fn(|k| p[k]);
        let (_, n) = atrial_axis(&lm);
        assert!((n.z - 1.0).abs() < 1e-12);
        let q = circle(false);
        let lm: [P3; 16] = std::array::from_fn(|k| q[k]);
        assert!((atrial_axis(&lm).1.z + 1.0).abs() < 1e-12);
    }

    #[test]
    fn missing_landmarks_are_listed_by_name() {
        let pts = vec![P3::new(1.0, 2.0, 3.0); 3];
        let e = collect_landmarks("ring.vtp", &pts, &[0, 16, 16]).unwrap_err();
        match &e {
            MvrError::MissingLandmarks { missing, .. } => {
                assert_eq!(missing, &(1..16).collect::<Vec<u32>>())
            }
            _ => panic!("{e}"),
        }
        let s = e.to_string();
        assert!(
            s.contains("ring.vtp")
                && s.contains("4 (anterior saddle horn)")
                && s.contains("15 (annulus control point)"),
            "{s}"
        );
        assert!(!s.contains(" 0 ("), "{s}");
    }

    #[test]
    fn differing_duplicates_warn_and_last_wins() {
        let mut pts: Vec<P3> = (0..17).map(|k| P3::new(k as f64, 0.0, 0.0)).collect();
        let mut ids: Vec<i64> = (0..16).collect();
        ids.push(3);
        pts[16] = P3::new(3.5, 0.0, 0.0);
        let l = collect_landmarks("s", &pts, &ids).unwrap();
        assert_eq!(l.source_index[3], 16);
        assert_eq!(l.warnings.len(), 1);
        assert!(l.warnings[0].contains("landmark 3"));
    }
}
