//! The MVR scene on a mesh, shared by every consumer (the HiFlow3 solver driver, the calculix and abaqus
//! exporters): ring suture points → prescribed node displacements, chordae vectors → forces on facet corners.

use std::collections::BTreeMap;

use msml_fem::{FemMesh, PointForce, PointTarget, TimeProfile};

/// Chordae pull strength of the MVR scene template \[mN per unit vector of `pointwiseForceConstraint`\]
/// (HiFlow3 `ChordaePullStrength`, hiflow3-formats.md §1; docs/physics.md). The one definition in the workspace.
pub const CHORDAE_PULL_STRENGTH: f64 = 120.0;

/// Ring suture points → prescribed displacements on mesh vertices: each point goes to its nearest vertex; several
/// points on one vertex are averaged (and reported when they differ). Returns (node, displacement) sorted by node,
/// and human-readable notes.
pub fn suture_nodes(mesh: &FemMesh, displaced: &[([f64; 3], [f64; 3])]) -> (Vec<(usize, [f64; 3])>, Vec<String>) {
    let pts: Vec<[f64; 3]> = displaced.iter().map(|d| d.0).collect();
    let mapped = msml_fem::map_points_to_nodes(mesh, &pts);
    let mut by_node: std::collections::BTreeMap<usize, Vec<[f64; 3]>> = Default::default();
    let mut max_snap: f64 = 0.0;
    for (m, d) in mapped.iter().zip(displaced) {
        max_snap = max_snap.max(m.distance);
        by_node.entry(m.node).or_default().push(d.1);
    }
    let mut notes = Vec::new();
    if !displaced.is_empty() {
        notes.push(format!(
            "{} ring suture points on {} mesh nodes (largest snap distance {:.3} mm)",
            displaced.len(),
            by_node.len(),
            max_snap
        ));
    }
    let mut out = Vec::with_capacity(by_node.len());
    for (node, ds) in by_node {
        let n = ds.len() as f64;
        let mean = [0, 1, 2].map(|k| ds.iter().map(|d| d[k]).sum::<f64>() / n);
        let spread = ds
            .iter()
            .map(|d| ((d[0] - mean[0]).powi(2) + (d[1] - mean[1]).powi(2) + (d[2] - mean[2]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        if spread > 1e-9 {
            notes.push(format!("warning: {} suture points fall on node {node} with different displacements (spread {spread:.3} mm); using their mean", ds.len()));
        }
        out.push((node, mean));
    }
    (out, notes)
}

/// Chordae (pointwise Neumann) forces: `scale × vector` \[mN\] applied at the closest point of the closest
/// boundary facet (barycentric weights on its corners; the nearest vertex when the mesh has no facets), constant
/// in time. The `calculix` exporter distributes the same weights as `*CLOAD`s.
pub fn chordae_forces(mesh: &FemMesh, forces: &[([f64; 3], [f64; 3])], scale: f64) -> Vec<PointForce> {
    if forces.is_empty() {
        return Vec::new();
    }
    let all: Vec<usize> = (0..mesh.facets().len()).collect();
    let pts: Vec<[f64; 3]> = forces.iter().map(|f| f.0).collect();
    let targets = msml_fem::map_points_to_facets(mesh, &all, &pts);
    targets
        .into_iter()
        .zip(forces)
        .map(|(t, f)| {
            let target = t
                .map(|(target, _distance)| target)
                .unwrap_or_else(|| PointTarget::Node(msml_fem::map_points_to_nodes(mesh, &[f.0])[0].node));
            PointForce {
                target,
                force: [f.1[0] * scale, f.1[1] * scale, f.1[2] * scale],
                profile: TimeProfile::constant(1.0),
            }
        })
        .collect()
}

/// The forces of [`chordae_forces`] summed per mesh node (facet targets split with their barycentric weights),
/// in node order: the `*CLOAD`s of a deck.
pub fn nodal_forces(mesh: &FemMesh, forces: &[PointForce]) -> BTreeMap<usize, [f64; 3]> {
    let mut out: BTreeMap<usize, [f64; 3]> = BTreeMap::new();
    for pf in forces {
        let mut add = |n: usize, w: f64| {
            let f = out.entry(n).or_insert([0.0; 3]);
            for k in 0..3 {
                f[k] += w * pf.force[k];
            }
        };
        match &pf.target {
            PointTarget::Node(n) => add(*n, 1.0),
            PointTarget::Facet { facet, weights } => {
                let corners = &mesh.facets()[*facet].nodes;
                for m in 0..3 {
                    add(corners[m], weights[m]);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> FemMesh {
        let nodes = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let tets = vec![[0, 1, 2, 3]];
        let facets: Vec<([usize; 3], i32)> =
            msml_fem::boundary_faces(&nodes, &tets).into_iter().map(|f| (f, 17)).collect();
        FemMesh::new_p1(&nodes, &tets, &facets).unwrap()
    }

    #[test]
    fn sutures_snap_and_average_chordae_spread_by_barycentric_weights() {
        let mesh = cube();
        // Two points on node 1 (averaged, reported), one on node 3.
        let (s, notes) = suture_nodes(
            &mesh,
            &[
                ([0.9, 0.0, 0.0], [1.0, 0.0, 0.0]),
                ([1.05, 0.0, 0.0], [3.0, 0.0, 0.0]),
                ([0.0, 0.0, 1.1], [0.0, 0.0, 2.0]),
            ],
        );
        assert_eq!(s, vec![(1, [2.0, 0.0, 0.0]), (3, [0.0, 0.0, 2.0])]);
        assert!(notes[0].contains("3 ring suture points on 2 mesh nodes"), "{notes:?}");
        assert!(notes[1].contains("node 1"), "{notes:?}");
        // A chordae vector at the centroid of face (0,1,2) (z = 0): a third of pull × vector on each corner.
        let p = [1.0 / 3.0, 1.0 / 3.0, 0.0];
        let f = chordae_forces(&mesh, &[(p, [0.0, 0.0, -1.0])], CHORDAE_PULL_STRENGTH);
        let n = nodal_forces(&mesh, &f);
        assert_eq!(n.keys().copied().collect::<Vec<_>>(), vec![0, 1, 2]);
        for v in n.values() {
            assert!((v[2] + CHORDAE_PULL_STRENGTH / 3.0).abs() < 1e-9 && v[0] == 0.0, "{v:?}");
        }
        let total: f64 = n.values().map(|v| v[2]).sum();
        assert!((total + 120.0).abs() < 1e-9);
    }
}
