//! Finite-element mesh: P1 (4-node) or P2 (10-node) tetrahedra and boundary facets with material ids.
//!
//! Node numbering: the P1 vertices keep the caller's indices `0..n_vertices`; P2 edge-midpoint nodes are
//! appended after them, numbered in the order of the sorted unique edge list `(min, max)`, so the numbering
//! depends only on the connectivity. Degrees of freedom are node-major: dof `3·node + component`.
//!
//! Local node order follows VTK: P2 tet edges (0,1) (1,2) (0,2) (0,3) (1,3) (2,3); P2 triangle edges
//! (0,1) (1,2) (2,0).

use crate::error::FemError;

/// Polynomial degree of the displacement field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementOrder {
    /// Linear tetrahedra (4 nodes).
    P1,
    /// Quadratic tetrahedra (10 nodes).
    P2,
}

impl ElementOrder {
    /// Nodes per tetrahedron.
    pub fn tet_nodes(self) -> usize {
        match self {
            ElementOrder::P1 => 4,
            ElementOrder::P2 => 10,
        }
    }
    /// Nodes per boundary triangle.
    pub fn facet_nodes(self) -> usize {
        match self {
            ElementOrder::P1 => 3,
            ElementOrder::P2 => 6,
        }
    }
}

/// Local vertex pairs of the six tet edges (VTK quadratic-tet order).
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]];
/// Local vertex pairs of the three triangle edges (VTK quadratic-triangle order).
pub const TRI_EDGES: [[usize; 2]; 3] = [[0, 1], [1, 2], [2, 0]];

/// A boundary triangle of the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFacet {
    /// 3 (P1) or 6 (P2) node indices, ordered so that the right-hand normal points out of the body.
    pub nodes: Vec<usize>,
    /// Boundary material id (e.g. 17, 18, 20 in the MVR meshes).
    pub material: i32,
    /// Index of the tetrahedron the facet belongs to.
    pub tet: usize,
}

/// A tetrahedral mesh ready for assembly.
#[derive(Debug, Clone)]
pub struct FemMesh {
    order: ElementOrder,
    nodes: Vec<[f64; 3]>,
    n_vertices: usize,
    /// Flat connectivity, `tet_nodes()` entries per tet.
    tets: Vec<usize>,
    facets: Vec<MeshFacet>,
    /// Sorted unique vertex edges (P2 only; midpoint node = n_vertices + index).
    edges: Vec<[usize; 2]>,
    reoriented_tets: usize,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Six times the signed volume of a tetrahedron.
pub fn tet_volume6(p: [[f64; 3]; 4]) -> f64 {
    dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0])))
}

/// Outward-oriented faces of a positively oriented tet, as (face, opposite local vertex).
const TET_FACES: [([usize; 3], usize); 4] = [([1, 2, 3], 0), ([0, 3, 2], 1), ([0, 1, 3], 2), ([0, 2, 1], 3)];

fn sorted3(f: [usize; 3]) -> [usize; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

/// Boundary faces of a tet mesh (faces that belong to exactly one tet), oriented outward, in the order
/// of their sorted vertex triple. Tets may have either orientation.
pub fn boundary_faces(nodes: &[[f64; 3]], tets: &[[usize; 4]]) -> Vec<[usize; 3]> {
    let mut faces: Vec<([usize; 3], [usize; 3])> = Vec::with_capacity(tets.len() * 4);
    for t in tets {
        let p = [nodes[t[0]], nodes[t[1]], nodes[t[2]], nodes[t[3]]];
        let positive = tet_volume6(p) > 0.0;
        for (f, _) in TET_FACES {
            let mut face = [t[f[0]], t[f[1]], t[f[2]]];
            if !positive {
                face.swap(1, 2);
            }
            faces.push((sorted3(face), face));
        }
    }
    faces.sort_unstable_by(|a, b| a.0.cmp(&b.0));
    let mut out = Vec::new();
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            j += 1;
        }
        if j - i == 1 {
            out.push(faces[i].1);
        }
        i = j;
    }
    out
}

impl FemMesh {
    /// Builds a P1 mesh from vertex coordinates, tets and boundary facets `(vertices, material)`.
    ///
    /// Negatively oriented tets are reoriented (vertices 1 and 2 swapped, counted in
    /// [`FemMesh::reoriented_tets`]); degenerate tets are an error. Each facet must be a face of a tet; its
    /// vertex order is changed if needed so that its normal points out of that tet.
    pub fn new_p1(nodes: &[[f64; 3]], tets: &[[usize; 4]], facets: &[([usize; 3], i32)]) -> Result<FemMesh, FemError> {
        let n = nodes.len();
        if n == 0 || tets.is_empty() {
            return Err(FemError::InvalidConfig {
                key: "mesh",
                reason: format!("{} nodes and {} tets; need at least one tet", n, tets.len()),
            });
        }
        let mut flat = Vec::with_capacity(tets.len() * 4);
        let mut reoriented = 0;
        // Scale for the degeneracy test: bounding-box diagonal cubed.
        let mut lo = nodes[0];
        let mut hi = nodes[0];
        for p in nodes {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let diag = dot(sub(hi, lo), sub(hi, lo)).sqrt();
        let vol_eps = 1e-14 * diag.powi(3).max(f64::MIN_POSITIVE);
        for (i, t) in tets.iter().enumerate() {
            for &v in t {
                if v >= n {
                    return Err(FemError::NodeIndexOutOfRange { entity: "tetrahedron", index: i, node: v, n_nodes: n });
                }
            }
            let v6 = tet_volume6([nodes[t[0]], nodes[t[1]], nodes[t[2]], nodes[t[3]]]);
            if !(v6.abs() > vol_eps) {
                return Err(FemError::DegenerateTet { index: i, volume: v6 / 6.0 });
            }
            if v6 < 0.0 {
                reoriented += 1;
                flat.extend_from_slice(&[t[0], t[2], t[1], t[3]]);
            } else {
                flat.extend_from_slice(t);
            }
        }
        // Face lookup: (sorted key, tet, opposite local vertex).
        let mut faces: Vec<([usize; 3], usize, usize)> = Vec::with_capacity(tets.len() * 4);
        for t in 0..tets.len() {
            let tv = &flat[4 * t..4 * t + 4];
            for (f, opp) in TET_FACES {
                faces.push((sorted3([tv[f[0]], tv[f[1]], tv[f[2]]]), t, opp));
            }
        }
        faces.sort_unstable();
        let mut out_facets = Vec::with_capacity(facets.len());
        for (i, (f, mat)) in facets.iter().enumerate() {
            for &v in f {
                if v >= n {
                    return Err(FemError::NodeIndexOutOfRange {
                        entity: "boundary facet",
                        index: i,
                        node: v,
                        n_nodes: n,
                    });
                }
            }
            let key = sorted3(*f);
            let pos = faces.partition_point(|e| e.0 < key);
            if pos >= faces.len() || faces[pos].0 != key {
                return Err(FemError::FacetNotOnMesh { index: i, nodes: *f });
            }
            let (_, t, opp) = faces[pos];
            let x_opp = nodes[flat[4 * t + opp]];
            let mut fv = *f;
            let nrm = cross(sub(nodes[fv[1]], nodes[fv[0]]), sub(nodes[fv[2]], nodes[fv[0]]));
            if dot(nrm, sub(nodes[fv[0]], x_opp)) < 0.0 {
                fv.swap(1, 2);
            }
            out_facets.push(MeshFacet { nodes: fv.to_vec(), material: *mat, tet: t });
        }
        Ok(FemMesh {
            order: ElementOrder::P1,
            nodes: nodes.to_vec(),
            n_vertices: n,
            tets: flat,
            facets: out_facets,
            edges: Vec::new(),
            reoriented_tets: reoriented,
        })
    }

    /// Quadratic version of a P1 mesh with edge midpoints at the straight-edge midpoints.
    pub fn elevate_p2(&self) -> FemMesh {
        self.elevate_p2_with(|a, b| [(a[0] + b[0]) * 0.5, (a[1] + b[1]) * 0.5, (a[2] + b[2]) * 0.5])
    }

    /// Quadratic version of a P1 mesh; `midpoint(x_a, x_b)` places the edge node (e.g. on a curved
    /// boundary, which makes the elements isoparametric). Calling it on a P2 mesh returns a clone.
    pub fn elevate_p2_with(&self, midpoint: impl Fn([f64; 3], [f64; 3]) -> [f64; 3]) -> FemMesh {
        if self.order == ElementOrder::P2 {
            return self.clone();
        }
        let nt = self.n_tets();
        let mut edges: Vec<[usize; 2]> = Vec::with_capacity(nt * 6);
        for t in 0..nt {
            let tv = &self.tets[4 * t..4 * t + 4];
            for e in TET_EDGES {
                let (a, b) = (tv[e[0]], tv[e[1]]);
                edges.push([a.min(b), a.max(b)]);
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let nv = self.n_vertices;
        let mut nodes = self.nodes.clone();
        nodes.extend(edges.iter().map(|e| midpoint(self.nodes[e[0]], self.nodes[e[1]])));
        let edge_node = |a: usize, b: usize| -> usize {
            let key = [a.min(b), a.max(b)];
            nv + edges.binary_search(&key).expect("edge of the mesh")
        };
        let mut tets = Vec::with_capacity(nt * 10);
        for t in 0..nt {
            let tv = &self.tets[4 * t..4 * t + 4];
            tets.extend_from_slice(tv);
            for e in TET_EDGES {
                tets.push(edge_node(tv[e[0]], tv[e[1]]));
            }
        }
        let facets = self
            .facets
            .iter()
            .map(|f| {
                let mut v = f.nodes.clone();
                for e in TRI_EDGES {
                    v.push(edge_node(f.nodes[e[0]], f.nodes[e[1]]));
                }
                MeshFacet { nodes: v, material: f.material, tet: f.tet }
            })
            .collect();
        FemMesh {
            order: ElementOrder::P2,
            nodes,
            n_vertices: nv,
            tets,
            facets,
            edges,
            reoriented_tets: self.reoriented_tets,
        }
    }

    /// Element order.
    pub fn order(&self) -> ElementOrder {
        self.order
    }
    /// All node coordinates (vertices first, then P2 edge nodes).
    pub fn nodes(&self) -> &[[f64; 3]] {
        &self.nodes
    }
    /// Number of nodes (including P2 edge nodes).
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
    /// Number of P1 vertices (the caller's nodes).
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }
    /// Number of degrees of freedom (3 per node).
    pub fn n_dofs(&self) -> usize {
        3 * self.nodes.len()
    }
    /// Number of tetrahedra.
    pub fn n_tets(&self) -> usize {
        self.tets.len() / self.order.tet_nodes()
    }
    /// Node indices of tet `t` (4 or 10).
    pub fn tet(&self, t: usize) -> &[usize] {
        let k = self.order.tet_nodes();
        &self.tets[k * t..k * t + k]
    }
    /// Boundary facets in input order.
    pub fn facets(&self) -> &[MeshFacet] {
        &self.facets
    }
    /// Sorted unique vertex edges whose midpoints are the P2 nodes (empty for P1).
    pub fn edges(&self) -> &[[usize; 2]] {
        &self.edges
    }
    /// How many input tets had negative orientation and were reoriented.
    pub fn reoriented_tets(&self) -> usize {
        self.reoriented_tets
    }
    /// Indices of facets whose material is in `materials` (ascending).
    pub fn facets_with_material(&self, materials: &[i32]) -> Vec<usize> {
        (0..self.facets.len()).filter(|&i| materials.contains(&self.facets[i].material)).collect()
    }
    /// Total volume of the tets (straight-sided measure).
    pub fn volume(&self) -> f64 {
        (0..self.n_tets())
            .map(|t| {
                let v = self.tet(t);
                tet_volume6([self.nodes[v[0]], self.nodes[v[1]], self.nodes[v[2]], self.nodes[v[3]]]) / 6.0
            })
            .sum()
    }
    /// Area of the corner triangle of facet `f` (reference configuration).
    pub fn facet_area(&self, f: usize) -> f64 {
        let v = &self.facets[f].nodes;
        let n = cross(sub(self.nodes[v[1]], self.nodes[v[0]]), sub(self.nodes[v[2]], self.nodes[v[0]]));
        0.5 * dot(n, n).sqrt()
    }
}
