//! `mvrBCdataProducer`: pointwise Dirichlet BCs for the ring sutures (paper Algorithm 4, docs §7), with the
//! validation the original lacked.

use msml_geom::query::PointIndex;
use msml_geom::{P3, V3};

use crate::error::MvrError;
use crate::landmarks::{self, AnnulusLandmarks, N_LANDMARKS};

/// Where auxiliary (midpoint) BC points sit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MidpointMode {
    /// The evolved original: midpoints of the snapped landmarks, not mesh nodes (default, reproduces `bcdata.xml`).
    Compatible,
    /// The paper: each midpoint replaced by its closest boundary vertex of the mesh (displacement unchanged).
    SnapToNodes,
}

impl MidpointMode {
    /// Parse `compatible` / `snap`.
    pub fn parse(s: &str) -> Result<Self, MvrError> {
        match s.to_ascii_lowercase().as_str() {
            "compatible" | "compat" | "original" => Ok(MidpointMode::Compatible),
            "snap" | "nodes" | "snaptonodes" => Ok(MidpointMode::SnapToNodes),
            _ => Err(MvrError::Parameter {
                name: "midpointMode".into(),
                message: format!("`{s}` is not `compatible` or `snap`"),
            }),
        }
    }
}

/// Options of [`ring_dirichlet_bcs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirichletOptions {
    /// Largest accepted |d| \[mm\].
    pub max_displacement: f64,
    /// Accept a ring whose IDs run the other way, by using ring landmark (16 − k) mod 16 for valve landmark k.
    pub reverse_ring: bool,
    /// Midpoint placement.
    pub midpoints: MidpointMode,
}

impl Default for DirichletOptions {
    fn default() -> Self {
        DirichletOptions { max_displacement: 30.0, reverse_ring: false, midpoints: MidpointMode::Compatible }
    }
}

/// The Dirichlet BC set.
#[derive(Debug, Clone, PartialEq)]
pub struct DirichletBcs {
    /// Constrained positions on the valve (snapped landmarks, midpoints, extra points).
    pub points: Vec<P3>,
    /// Prescribed displacements d = ring − valve.
    pub displacements: Vec<V3>,
    /// What each point is (`landmark 3`, `midpoint 3-4`, `extra 30-31`).
    pub roles: Vec<String>,
    /// Nearest boundary node of the mesh per point (how a node-based solver applies it).
    pub nodes: Vec<u32>,
    /// Distance of each point to that node \[mm\] (0 for snapped points).
    pub node_distances: Vec<f64>,
    /// Landmark snapping distances \[mm\].
    pub snap_distances: [f64; N_LANDMARKS],
    /// Warnings (duplicate landmarks, reversed ring).
    pub warnings: Vec<String>,
}

/// Algorithm 4. `mesh_points` are the volume mesh's points and `boundary_vertices` the ids of its boundary
/// vertices (S); valve landmarks are snapped to the closest of them, ring landmarks are used as they are.
pub fn ring_dirichlet_bcs(
    mesh_points: &[P3],
    boundary_vertices: &[u32],
    valve: &AnnulusLandmarks,
    ring: &AnnulusLandmarks,
    opts: &DirichletOptions,
) -> Result<DirichletBcs, MvrError> {
    if opts.max_displacement.is_nan() || opts.max_displacement <= 0.0 {
        return Err(MvrError::Parameter {
            name: "maxDisplacement".into(),
            message: format!("must be > 0, got {}", opts.max_displacement),
        });
    }
    if boundary_vertices.is_empty() {
        return Err(MvrError::Degenerate { input: "volumeMesh".into(), message: "has no boundary vertices".into() });
    }
    let mut warnings = valve.warnings.clone();
    warnings.extend(ring.warnings.iter().cloned());
    // Orientation (docs §1): both vector areas must point the same way along the valve axis.
    let (_, axis) = landmarks::atrial_axis(&valve.points);
    let va = landmarks::vector_area(&valve.points).dot(&axis);
    let ra = landmarks::vector_area(&ring.points).dot(&axis);
    let mut ring_pts = ring.points;
    if va * ra <= 0.0 {
        if !opts.reverse_ring {
            return Err(MvrError::OrientationMismatch { valve: va, ring: ra });
        }
        ring_pts = std::array::from_fn(|k| ring.points[(N_LANDMARKS - k) % N_LANDMARKS]);
        warnings.push(format!(
            "ring landmarks run opposite to the valve's (vector areas {va:.1} vs {ra:.1} mm²); reversed as requested"
        ));
    }
    for (k, p) in ring_pts.iter().enumerate() {
        if p.coords.norm() < 1e-9 {
            return Err(MvrError::TargetAtOrigin { index: 2 * k, what: format!("ring landmark {k}") });
        }
    }
    let tree = PointIndex::with_subset(mesh_points, boundary_vertices)
        .map_err(|e| MvrError::from_query("volumeMesh", mesh_points, e))?;
    let mut valve_pts = [P3::origin(); N_LANDMARKS];
    let mut snap = [0.0; N_LANDMARKS];
    for k in 0..N_LANDMARKS {
        let (v, d) = tree.nearest(&valve.points[k]).expect("non-empty");
        valve_pts[k] = mesh_points[v as usize];
        snap[k] = d;
    }
    // Interleave L0, M01, L1, …, L15, M15,0 on both arrays.
    let mut vp = Vec::with_capacity(2 * N_LANDMARKS + 4);
    let mut rp = Vec::with_capacity(2 * N_LANDMARKS + 4);
    let mut roles = Vec::new();
    for k in 0..N_LANDMARKS {
        let n = (k + 1) % N_LANDMARKS;
        vp.push(valve_pts[k]);
        rp.push(ring_pts[k]);
        roles.push(format!("landmark {k}"));
        vp.push(P3::from((valve_pts[k].coords + valve_pts[n].coords) * 0.5));
        rp.push(P3::from((ring_pts[k].coords + ring_pts[n].coords) * 0.5));
        roles.push(format!("midpoint {k}-{n}"));
    }
    // Extra points on long segments: squared length exceeds the mean squared length by more than 75 %.
    let m = vp.len();
    let d2: Vec<f64> = (0..m).map(|i| (vp[(i + 1) % m] - vp[i]).norm_squared()).collect();
    let mean = d2.iter().sum::<f64>() / m as f64;
    for i in 0..m {
        if d2[i] - mean > 0.75 * mean {
            let j = (i + 1) % m;
            vp.push(P3::from((vp[i].coords + vp[j].coords) * 0.5));
            rp.push(P3::from((rp[i].coords + rp[j].coords) * 0.5));
            roles.push(format!("extra {i}-{j}"));
        }
    }
    if opts.midpoints == MidpointMode::SnapToNodes {
        for (i, p) in vp.iter_mut().enumerate() {
            if !roles[i].starts_with("landmark") {
                let (v, _) = tree.nearest(p).expect("non-empty");
                *p = mesh_points[v as usize];
            }
        }
    }
    let mut disp = Vec::with_capacity(vp.len());
    for i in 0..vp.len() {
        let d = rp[i] - vp[i];
        let mag = d.norm();
        if mag.is_nan() || mag > opts.max_displacement {
            return Err(MvrError::DisplacementTooLarge {
                index: i,
                what: roles[i].clone(),
                magnitude: mag,
                bound: opts.max_displacement,
            });
        }
        disp.push(d);
    }
    // Node map and conflict check: sort by node so conflicts are found without a hash map.
    let mut nodes = Vec::with_capacity(vp.len());
    let mut node_distances = Vec::with_capacity(vp.len());
    for p in &vp {
        let (v, d2) = tree.nearest(p).expect("non-empty");
        nodes.push(v);
        node_distances.push(d2.sqrt());
    }
    let mut order: Vec<usize> = (0..vp.len()).collect();
    order.sort_by_key(|&i| (nodes[i], i));
    for w in order.windows(2) {
        let (a, b) = (w[0], w[1]);
        if nodes[a] == nodes[b] {
            let delta = (disp[a] - disp[b]).norm();
            if delta > 1e-9 {
                return Err(MvrError::ConflictingNodeConstraint { first: a, second: b, node: nodes[a], delta });
            }
        }
    }
    Ok(DirichletBcs { points: vp, displacements: disp, roles, nodes, node_distances, snap_distances: snap, warnings })
}
