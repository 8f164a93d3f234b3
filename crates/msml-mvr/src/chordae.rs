//! `mvrBCdataExtender`: chordae attachment points on the lower leaflet rim by farthest-first traversal and
//! their force vectors (paper Algorithms 5–6, docs §8).

use msml_geom::query::PointIndex;
use msml_geom::{P3, V3};

use crate::classify::Segmentation;
use crate::error::MvrError;
use crate::landmarks::ANTERIOR;
use crate::mesh::{self, BoundarySurface};

/// Where the chordae pull.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectionModel {
    /// fᵢ = Q − xᵢ with Q below the mesh's bbox centre (what the original exported; default).
    SinglePoint,
    /// fᵢ = tip − xᵢ with the anterior / posterior papillary-muscle tip.
    PmTips,
}

impl DirectionModel {
    /// Parse `single-point` / `pm-tips`.
    pub fn parse(s: &str) -> Result<Self, MvrError> {
        match s.to_ascii_lowercase().as_str() {
            "single-point" | "singlepoint" | "single" => Ok(DirectionModel::SinglePoint),
            "pm-tips" | "pmtips" | "tips" => Ok(DirectionModel::PmTips),
            _ => Err(MvrError::Parameter {
                name: "directionModel".into(),
                message: format!("`{s}` is not `single-point` or `pm-tips`"),
            }),
        }
    }
}

/// Options of [`chordae_bcs`] (compatibility defaults: 16, 15 mm, 1.5, single point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChordaeOptions {
    /// Number of attachment points.
    pub k: usize,
    /// How far below the mesh (or the leaflet centroids) the pulling point sits \[mm\].
    pub delta_z: f64,
    /// Spread of the two papillary-muscle tips.
    pub tip_factor: f64,
    /// Force direction model.
    pub direction: DirectionModel,
    /// Rim facets with a vertex closer than this to an annulus point of the segmentation (IDs 0–16) are left
    /// out, so chordae attach to the free edge only \[mm\]; 0 keeps the original's rim (default).
    pub annulus_clearance: f64,
}

impl Default for ChordaeOptions {
    fn default() -> Self {
        ChordaeOptions {
            k: 16,
            delta_z: 15.0,
            tip_factor: 1.5,
            direction: DirectionModel::SinglePoint,
            annulus_clearance: 0.0,
        }
    }
}

/// The chordae BC set.
#[derive(Debug, Clone, PartialEq)]
pub struct ChordaeBcs {
    /// Attachment mesh node ids in farthest-first order.
    pub nodes: Vec<u32>,
    /// Their coordinates.
    pub points: Vec<P3>,
    /// Whether each is on the anterior leaflet (nearest segmentation point labelled 17).
    pub anterior: Vec<bool>,
    /// Force vectors (unnormalised, mm) per the chosen model.
    pub forces: Vec<V3>,
    /// Anterior and posterior papillary-muscle tips (absent if all points lie on one leaflet).
    pub tips: Option<(P3, P3)>,
    /// The single pulling point Q.
    pub single_point: P3,
    /// Number of facets in C′ and in the seed's component C, and vertices of C.
    pub rim_facets: usize,
    /// Facets of the connected rim C.
    pub rim_component_facets: usize,
    /// Vertices of C.
    pub rim_vertices: usize,
    /// Smallest distance between two attachment points \[mm\].
    pub min_separation: f64,
}

/// Algorithms 5–6 on the boundary `b` of a mesh with points `points`, given the up/low classification of its
/// facets and the prepared segmentation.
pub fn chordae_bcs(
    points: &[P3],
    b: &BoundarySurface,
    upper: &[bool],
    seg: &Segmentation,
    opts: &ChordaeOptions,
) -> Result<ChordaeBcs, MvrError> {
    let (seg_points, seg_ids) = (&seg.points[..], &seg.ids[..]);
    if opts.k == 0 {
        return Err(MvrError::Parameter { name: "k".into(), message: "must be at least 1".into() });
    }
    if !(opts.tip_factor.is_finite() && opts.delta_z.is_finite()) {
        return Err(MvrError::Parameter { name: "deltaZ/tipFactor".into(), message: "must be finite".into() });
    }
    if !(opts.annulus_clearance >= 0.0 && opts.annulus_clearance.is_finite()) {
        return Err(MvrError::Parameter {
            name: "annulusClearance".into(),
            message: format!("must be ≥ 0, got {}", opts.annulus_clearance),
        });
    }
    let near_annulus: Vec<bool> = if opts.annulus_clearance > 0.0 {
        let ann: Vec<u32> = (0..seg_ids.len() as u32).filter(|&i| (0..=16).contains(&seg_ids[i as usize])).collect();
        let tree = PointIndex::with_subset(seg_points, &ann)
            .map_err(|e| MvrError::from_query("segmentation", seg_points, e))?;
        let r2 = opts.annulus_clearance * opts.annulus_clearance;
        // The squared distance is recomputed from the point so the strict `< r²` test is exact.
        points
            .iter()
            .map(|p| tree.nearest(p).is_some_and(|(i, _)| (seg_points[i as usize] - p).norm_squared() < r2))
            .collect()
    } else {
        vec![false; points.len()]
    };
    let n = points.len();
    // C′: lower facets sharing a vertex with an upper facet.
    let mut touches_upper = vec![false; n];
    for (f, &u) in b.facets.iter().zip(upper) {
        if u {
            for &v in f {
                touches_upper[v as usize] = true;
            }
        }
    }
    let rim: Vec<usize> = (0..b.facets.len())
        .filter(|&i| {
            let f = &b.facets[i];
            !upper[i] && f.iter().any(|&v| touches_upper[v as usize]) && !f.iter().any(|&v| near_annulus[v as usize])
        })
        .collect();
    if rim.is_empty() {
        return Err(MvrError::RimTooSmall { found: 0, k: opts.k });
    }
    // Seed: exact argmin of vertex z over C′ (lower facet index wins ties).
    let mut seed = 0usize; // index into rim
    let mut zmin = f64::INFINITY;
    for (ri, &fi) in rim.iter().enumerate() {
        let z = b.facets[fi].iter().map(|&v| points[v as usize].z).fold(f64::INFINITY, f64::min);
        if z < zmin {
            zmin = z;
            seed = ri;
        }
    }
    // Vertex → rim facets (CSR), then a flood fill over shared vertices.
    let mut pairs: Vec<(u32, u32)> =
        rim.iter().enumerate().flat_map(|(ri, &fi)| b.facets[fi].map(|v| (v, ri as u32))).collect();
    pairs.sort_unstable();
    let mut start = vec![0usize; n + 1];
    for &(v, _) in &pairs {
        start[v as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut in_c = vec![false; rim.len()];
    in_c[seed] = true;
    let mut stack = vec![seed];
    while let Some(ri) = stack.pop() {
        for &v in &b.facets[rim[ri]] {
            for &(_, rj) in &pairs[start[v as usize]..start[v as usize + 1]] {
                if !in_c[rj as usize] {
                    in_c[rj as usize] = true;
                    stack.push(rj as usize);
                }
            }
        }
    }
    let mut verts: Vec<u32> = rim.iter().zip(&in_c).filter(|(_, &c)| c).flat_map(|(&fi, _)| b.facets[fi]).collect();
    verts.sort_unstable();
    verts.dedup();
    let rim_component_facets = in_c.iter().filter(|&&c| c).count();
    if verts.len() < opts.k {
        return Err(MvrError::RimTooSmall { found: verts.len(), k: opts.k });
    }
    // Farthest-first traversal from the seed facet's first vertex; the first index wins ties.
    let first = b.facets[rim[seed]][0];
    let pos: Vec<P3> = verts.iter().map(|&v| points[v as usize]).collect();
    let p0 = points[first as usize];
    let mut dist: Vec<f64> = pos.iter().map(|p| (p - p0).norm()).collect();
    let mut chosen = vec![first];
    while chosen.len() < opts.k {
        let mut best = 0usize;
        for i in 1..dist.len() {
            if dist[i] > dist[best] {
                best = i;
            }
        }
        let q = pos[best];
        chosen.push(verts[best]);
        for (d, p) in dist.iter_mut().zip(&pos) {
            *d = d.min((p - q).norm());
        }
    }
    let att: Vec<P3> = chosen.iter().map(|&v| points[v as usize]).collect();
    let mut min_sep = f64::INFINITY;
    for i in 0..att.len() {
        for j in i + 1..att.len() {
            min_sep = min_sep.min((att[i] - att[j]).norm());
        }
    }
    // Leaflet of each attachment point: the label at its closest point on the segmentation (a nearest-point
    // query is ambiguous at the commissures, where the unwelded leaflets have coincident points).
    let anterior: Vec<bool> = att.iter().map(|p| seg.leaflet_at(p) == ANTERIOR).collect();
    let mean = |sel: bool| -> Option<P3> {
        let v: Vec<&P3> = att.iter().zip(&anterior).filter(|(_, &a)| a == sel).map(|(p, _)| p).collect();
        if v.is_empty() {
            None
        } else {
            Some(P3::from(v.iter().fold(V3::zeros(), |s, p| s + p.coords) / v.len() as f64))
        }
    };
    let tips = match (mean(true), mean(false)) {
        (Some(a), Some(p)) => {
            let mut m = P3::from((a.coords + p.coords) * 0.5);
            let t = (a - m) * opts.tip_factor;
            m.z -= opts.delta_z;
            Some((m + t, m - t))
        }
        _ => None,
    };
    let (lo, hi) = mesh::bounding_box(points).expect("mesh has points");
    let q = P3::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), lo.z - opts.delta_z);
    let forces = match opts.direction {
        DirectionModel::SinglePoint => att.iter().map(|x| q - x).collect(),
        DirectionModel::PmTips => {
            let (ta, tp) = tips.ok_or_else(|| MvrError::Degenerate {
                input: "volumeMesh".into(),
                message: "all chordae attachment points lie on one leaflet; the pm-tips model needs both".into(),
            })?;
            att.iter().zip(&anterior).map(|(x, &a)| if a { ta - x } else { tp - x }).collect()
        }
    };
    Ok(ChordaeBcs {
        nodes: chosen,
        points: att,
        anterior,
        forces,
        tips,
        single_point: q,
        rim_facets: rim.len(),
        rim_component_facets,
        rim_vertices: verts.len(),
        min_separation: min_sep,
    })
}
