//! Mesh topology and measures: edge map, boundary and non-manifold edges, connected components, vertex
//! welding, the boundary surface of a tet mesh, areas, volumes, edge statistics and tet quality.
//!
//! Everything is built by sorting (no hash-map iteration order), so results are deterministic.
//! Functions assume indices are in range; run [`crate::validate`] first on untrusted meshes.

use rayon::prelude::*;

use crate::model::{TetMesh, TriSurface, P3};
use crate::query::{PointIndex, QueryError};

/// Undirected edges of a triangle list with their incident triangles.
#[derive(Debug, Clone)]
pub struct EdgeMap {
    /// Unique edges `[lo, hi]`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    offsets: Vec<u32>,
    incident: Vec<u32>,
}

impl EdgeMap {
    /// Build from triangles in O(n log n). Degenerate edges (`a == a`) are skipped.
    pub fn new(triangles: &[[u32; 3]]) -> Self {
        let mut all: Vec<([u32; 2], u32)> = Vec::with_capacity(triangles.len() * 3);
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if a != b {
                    all.push(([a.min(b), a.max(b)], t as u32));
                }
            }
        }
        all.sort_unstable();
        let mut edges = Vec::new();
        let mut offsets = vec![0u32];
        let mut incident = Vec::with_capacity(all.len());
        for (i, (e, t)) in all.iter().enumerate() {
            if i > 0 && all[i - 1].0 != *e {
                offsets.push(incident.len() as u32);
            }
            if i == 0 || all[i - 1].0 != *e {
                edges.push(*e);
            }
            // A triangle listing the same edge twice (e.g. [a,b,a]) counts once.
            if !(i > 0 && all[i - 1] == (*e, *t)) {
                incident.push(*t);
            }
        }
        if !all.is_empty() {
            offsets.push(incident.len() as u32);
        }
        EdgeMap { edges, offsets, incident }
    }

    /// Number of unique edges.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// True for an empty edge set.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Triangles incident to edge `e` (ascending).
    pub fn triangles_of(&self, e: usize) -> &[u32] {
        &self.incident[self.offsets[e] as usize..self.offsets[e + 1] as usize]
    }

    /// Index of edge `{a, b}`, if present.
    pub fn find(&self, a: u32, b: u32) -> Option<usize> {
        self.edges.binary_search(&[a.min(b), a.max(b)]).ok()
    }

    /// Edges with exactly one incident triangle (the surface boundary), sorted.
    pub fn boundary_edges(&self) -> Vec<[u32; 2]> {
        (0..self.len()).filter(|&e| self.triangles_of(e).len() == 1).map(|e| self.edges[e]).collect()
    }

    /// Edges with more than two incident triangles, sorted.
    pub fn non_manifold_edges(&self) -> Vec<[u32; 2]> {
        (0..self.len()).filter(|&e| self.triangles_of(e).len() > 2).map(|e| self.edges[e]).collect()
    }
}

/// Disjoint-set forest with union by lowest representative (so representatives are deterministic).
pub(crate) struct UnionFind(Vec<u32>);

impl UnionFind {
    pub fn new(n: usize) -> Self {
        UnionFind((0..n as u32).collect())
    }
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[x as usize];
            self.0[x as usize] = self.0[p as usize];
            x = p;
        }
        x
    }
    pub fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi as usize] = lo;
        }
    }
    /// Dense labels numbered in order of each set's lowest member; returns `(labels, count)`.
    pub fn labels(&mut self) -> (Vec<u32>, usize) {
        let n = self.0.len();
        let mut label = vec![u32::MAX; n];
        let mut count = 0u32;
        let mut out = vec![0u32; n];
        for i in 0..n as u32 {
            let r = self.find(i);
            if label[r as usize] == u32::MAX {
                label[r as usize] = count;
                count += 1;
            }
            out[i as usize] = label[r as usize];
        }
        (out, count as usize)
    }
}

/// Connected components of triangles joined through shared edges. Returns `(component of each triangle,
/// number of components)`; components are numbered by their lowest triangle index.
pub fn components_by_edges(triangles: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let em = EdgeMap::new(triangles);
    let mut uf = UnionFind::new(triangles.len());
    for e in 0..em.len() {
        let ts = em.triangles_of(e);
        for w in ts.windows(2) {
            uf.union(w[0], w[1]);
        }
    }
    uf.labels()
}

/// Connected components of triangles joined through shared vertices (as [`components_by_edges`]).
pub fn components_by_vertices(triangles: &[[u32; 3]], num_points: usize) -> (Vec<u32>, usize) {
    let mut first = vec![u32::MAX; num_points];
    let mut uf = UnionFind::new(triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            let f = &mut first[v as usize];
            if *f == u32::MAX {
                *f = t as u32;
            } else {
                uf.union(*f, t as u32);
            }
        }
    }
    uf.labels()
}

/// Result of [`weld_vertices`].
#[derive(Debug, Clone, PartialEq)]
pub struct Weld {
    /// New index of every old point.
    pub old_to_new: Vec<u32>,
    /// Old index of the representative (lowest old index) of every new point.
    pub new_to_old: Vec<u32>,
}

impl Weld {
    /// Number of points after welding.
    pub fn num_new(&self) -> usize {
        self.new_to_old.len()
    }
}

/// Merge points closer than `tol` (transitively). New points keep the coordinates of their lowest old index
/// and are numbered in order of that index. O(n log n) with a k-d tree for reasonable tolerances.
pub fn weld_vertices(points: &[P3], tol: f64) -> Result<Weld, QueryError> {
    let index = PointIndex::new(points)?;
    let mut uf = UnionFind::new(points.len());
    for (i, p) in points.iter().enumerate() {
        for (j, _) in index.within_radius(p, tol) {
            if j as usize > i {
                uf.union(i as u32, j);
            }
        }
    }
    let (old_to_new, n) = uf.labels();
    let mut new_to_old = vec![u32::MAX; n];
    for (i, &c) in old_to_new.iter().enumerate() {
        if new_to_old[c as usize] == u32::MAX {
            new_to_old[c as usize] = i as u32;
        }
    }
    Ok(Weld { old_to_new, new_to_old })
}

/// Weld a surface's points (see [`weld_vertices`]) and re-index its triangles, lines and verts. Triangles that
/// collapse are kept (validation reports them); point data follows the representatives, cell data is kept.
pub fn weld_surface(s: &TriSurface, tol: f64) -> Result<(TriSurface, Weld), QueryError> {
    let w = weld_vertices(&s.points, tol)?;
    let m = |v: &u32| w.old_to_new[*v as usize];
    let mut out = s.clone();
    out.points = w.new_to_old.iter().map(|&o| s.points[o as usize]).collect();
    out.triangles = s.triangles.iter().map(|t| [m(&t[0]), m(&t[1]), m(&t[2])]).collect();
    out.lines = s.lines.iter().map(|l| l.iter().map(m).collect()).collect();
    out.verts = s.verts.iter().map(|l| l.iter().map(m).collect()).collect();
    for a in &mut out.point_data.arrays {
        let c = a.components;
        let idx: Vec<usize> = w.new_to_old.iter().flat_map(|&o| (0..c).map(move |k| o as usize * c + k)).collect();
        a.values = pick(&a.values, &idx);
    }
    Ok((out, w))
}

fn pick(v: &crate::model::ArrayValues, idx: &[usize]) -> crate::model::ArrayValues {
    use crate::model::ArrayValues as A;
    macro_rules! p {
        ($x:expr, $k:ident) => {
            A::$k(idx.iter().map(|&i| $x[i]).collect())
        };
    }
    match v {
        A::Int8(x) => p!(x, Int8),
        A::UInt8(x) => p!(x, UInt8),
        A::Int16(x) => p!(x, Int16),
        A::UInt16(x) => p!(x, UInt16),
        A::Int32(x) => p!(x, Int32),
        A::UInt32(x) => p!(x, UInt32),
        A::Int64(x) => p!(x, Int64),
        A::UInt64(x) => p!(x, UInt64),
        A::Float32(x) => p!(x, Float32),
        A::Float64(x) => p!(x, Float64),
    }
}

/// The boundary surface of a tet mesh.
#[derive(Debug, Clone)]
pub struct TetBoundary {
    /// Boundary triangles over compacted points, oriented outward (normal away from the owning tet).
    pub surface: TriSurface,
    /// Tet-mesh node index of every surface point (ascending).
    pub tet_vertex: Vec<u32>,
    /// Owning tet of every surface triangle.
    pub face_tet: Vec<u32>,
}

/// Faces of a tet (a,b,c,d) that point outward when the tet is positively oriented: face `k` is opposite vertex `k`.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// The faces used by exactly one tet, as node triples in the outward orientation of a positive tet
/// ([`TET_FACES`] order), sorted by their sorted-node key. The index-level counterpart of [`tet_boundary`] for
/// meshers and renderers that keep their own point arrays. O(n log n).
pub fn tet_boundary_faces(tets: &[[u32; 4]]) -> Vec<[u32; 3]> {
    let mut keyed: Vec<([u32; 3], [u32; 3])> = Vec::with_capacity(tets.len() * 4);
    for t in tets {
        for f in TET_FACES {
            let tri = [t[f[0]], t[f[1]], t[f[2]]];
            let mut key = tri;
            key.sort_unstable();
            keyed.push((key, tri));
        }
    }
    keyed.par_sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i + 1;
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            j += 1;
        }
        if j - i == 1 {
            out.push(keyed[i].1);
        }
        i = j;
    }
    out
}

/// Extract the faces used by exactly one tet, oriented outward (inverted tets are accounted for), ordered by
/// (owning tet, local face). O(n log n).
pub fn tet_boundary(mesh: &TetMesh) -> TetBoundary {
    let mut faces: Vec<([u32; 3], u32, u8)> = Vec::with_capacity(mesh.tets.len() * 4);
    for (t, tet) in mesh.tets.iter().enumerate() {
        for (f, lf) in TET_FACES.iter().enumerate() {
            let mut key = [tet[lf[0]], tet[lf[1]], tet[lf[2]]];
            key.sort_unstable();
            faces.push((key, t as u32, f as u8));
        }
    }
    faces.sort_unstable();
    let mut bnd: Vec<(u32, u8)> = Vec::new();
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            j += 1;
        }
        if j - i == 1 {
            bnd.push((faces[i].1, faces[i].2));
        }
        i = j;
    }
    bnd.sort_unstable();
    let mut used = vec![u32::MAX; mesh.points.len()];
    let mut tris = Vec::with_capacity(bnd.len());
    for &(t, f) in &bnd {
        let tet = mesh.tets[t as usize];
        let lf = TET_FACES[f as usize];
        let mut tri = [tet[lf[0]], tet[lf[1]], tet[lf[2]]];
        if tet_signed_volume(&tet.map(|v| mesh.points[v as usize])) < 0.0 {
            tri.swap(1, 2);
        }
        for &v in &tri {
            used[v as usize] = 0;
        }
        tris.push(tri);
    }
    let mut tet_vertex = Vec::new();
    for (v, u) in used.iter_mut().enumerate() {
        if *u == 0 {
            *u = tet_vertex.len() as u32;
            tet_vertex.push(v as u32);
        }
    }
    let surface = TriSurface {
        points: tet_vertex.iter().map(|&v| mesh.points[v as usize]).collect(),
        triangles: tris.iter().map(|t| t.map(|v| used[v as usize])).collect(),
        coord_type: mesh.coord_type,
        ..Default::default()
    };
    TetBoundary { surface, tet_vertex, face_tet: bnd.iter().map(|b| b.0).collect() }
}

/// Signed volume of a tet, `(b−a)×(c−a)·(d−a)/6` \[mm³\].
pub fn tet_signed_volume(p: &[P3; 4]) -> f64 {
    (p[1] - p[0]).cross(&(p[2] - p[0])).dot(&(p[3] - p[0])) / 6.0
}

/// Area of triangle `abc` \[mm²\].
pub fn triangle_area(a: &P3, b: &P3, c: &P3) -> f64 {
    0.5 * (b - a).cross(&(c - a)).norm()
}

/// Total triangle area of a surface \[mm²\].
pub fn surface_area(s: &TriSurface) -> f64 {
    s.triangles
        .iter()
        .map(|t| triangle_area(&s.points[t[0] as usize], &s.points[t[1] as usize], &s.points[t[2] as usize]))
        .sum()
}

/// Signed volume enclosed by a surface, Σ a·(b×c)/6 \[mm³\]: positive for a closed outward surface, translation
/// invariant only when closed. Accumulated relative to the first point to limit cancellation.
pub fn surface_signed_volume(s: &TriSurface) -> f64 {
    let Some(o) = s.points.first() else {
        return 0.0;
    };
    s.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| s.points[v as usize] - o);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// Volume enclosed by a closed surface (absolute value of [`surface_signed_volume`]) \[mm³\].
pub fn enclosed_volume(s: &TriSurface) -> f64 {
    surface_signed_volume(s).abs()
}

/// Length statistics over unique edges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeLengthStats {
    /// Number of unique edges.
    pub count: usize,
    /// Shortest edge \[mm\].
    pub min: f64,
    /// Longest edge \[mm\].
    pub max: f64,
    /// Mean edge length \[mm\].
    pub mean: f64,
}

/// Edge length statistics of a surface (`None` without edges).
pub fn edge_length_stats(s: &TriSurface) -> Option<EdgeLengthStats> {
    let em = EdgeMap::new(&s.triangles);
    if em.is_empty() {
        return None;
    }
    let (mut min, mut max, mut sum) = (f64::INFINITY, 0.0f64, 0.0);
    for e in &em.edges {
        let l = (s.points[e[0] as usize] - s.points[e[1] as usize]).norm();
        min = min.min(l);
        max = max.max(l);
        sum += l;
    }
    Some(EdgeLengthStats { count: em.len(), min, max, mean: sum / em.len() as f64 })
}

/// Shape measures of one tetrahedron.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetQuality {
    /// Signed volume \[mm³\] (negative = inverted).
    pub volume: f64,
    /// Smallest dihedral angle \[degrees\] (70.53° for a regular tet).
    pub min_dihedral_deg: f64,
    /// Largest dihedral angle \[degrees\].
    pub max_dihedral_deg: f64,
    /// Circumradius / shortest edge (√6/4 ≈ 0.612 for a regular tet; ∞ for a flat tet).
    pub radius_edge_ratio: f64,
}

/// Quality of the tet with corners `p`.
pub fn tet_quality(p: &[P3; 4]) -> TetQuality {
    let volume = tet_signed_volume(p);
    // Unnormalised outward normals of the faces opposite each vertex (outward for positive volume).
    let s = if volume < 0.0 { -1.0 } else { 1.0 };
    let n: Vec<_> = TET_FACES.iter().map(|f| (p[f[1]] - p[f[0]]).cross(&(p[f[2]] - p[f[0]])) * s).collect();
    // Any two faces of a tet share an edge; their dihedral angle is π minus the angle between outward normals.
    let mut min_d = f64::INFINITY;
    let mut max_d = 0.0f64;
    for i in 0..4 {
        for j in i + 1..4 {
            let (a, b) = (&n[i], &n[j]);
            let den = a.norm() * b.norm();
            let ang = if den > 0.0 { std::f64::consts::PI - (a.dot(b) / den).clamp(-1.0, 1.0).acos() } else { 0.0 };
            min_d = min_d.min(ang);
            max_d = max_d.max(ang);
        }
    }
    let a = p[1] - p[0];
    let b = p[2] - p[0];
    let c = p[3] - p[0];
    let det = a.dot(&b.cross(&c));
    let num = b.cross(&c) * a.norm_squared() + c.cross(&a) * b.norm_squared() + a.cross(&b) * c.norm_squared();
    let r = if det != 0.0 { num.norm() / (2.0 * det.abs()) } else { f64::INFINITY };
    let mut lmin = f64::INFINITY;
    for i in 0..4 {
        for j in i + 1..4 {
            lmin = lmin.min((p[i] - p[j]).norm());
        }
    }
    TetQuality {
        volume,
        min_dihedral_deg: min_d.to_degrees(),
        max_dihedral_deg: max_d.to_degrees(),
        radius_edge_ratio: if lmin > 0.0 { r / lmin } else { f64::INFINITY },
    }
}

/// Quality of every tet (parallel, order-preserving).
pub fn tet_mesh_quality(mesh: &TetMesh) -> Vec<TetQuality> {
    mesh.tets.par_iter().map(|t| tet_quality(&t.map(|v| mesh.points[v as usize]))).collect()
}
