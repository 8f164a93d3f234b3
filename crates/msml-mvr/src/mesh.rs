//! Mesh helpers the MVR operators need: validation of inputs, the boundary surface S of a tet mesh V (vertex ids
//! stay V's point ids), connected components of a triangle surface, and triangle normals.

use msml_geom::{TetMesh, TriSurface, P3, V3};

use crate::error::MvrError;

/// Check that every coordinate is finite; the error names the input and the point.
pub fn check_points(input: &str, points: &[P3]) -> Result<(), MvrError> {
    for (i, p) in points.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(MvrError::NonFinitePoint { input: input.into(), index: i, x: p.x, y: p.y, z: p.z });
        }
    }
    Ok(())
}

/// Validate a segmentation-like surface: finite points, triangle indices in range, at least one triangle.
pub fn check_surface(input: &str, s: &TriSurface) -> Result<(), MvrError> {
    check_points(input, &s.points)?;
    if s.triangles.is_empty() {
        return Err(MvrError::Degenerate { input: input.into(), message: "has no triangles".into() });
    }
    let n = s.points.len();
    for (c, t) in s.triangles.iter().enumerate() {
        for &v in t {
            if v as usize >= n {
                return Err(MvrError::BadIndex { input: input.into(), cell: c, point: v, count: n });
            }
        }
    }
    Ok(())
}

/// Validate a tet mesh: finite points, indices in range, at least one tet.
pub fn check_tet_mesh(input: &str, m: &TetMesh) -> Result<(), MvrError> {
    check_points(input, &m.points)?;
    if m.tets.is_empty() {
        return Err(MvrError::Degenerate { input: input.into(), message: "has no tetrahedra".into() });
    }
    let n = m.points.len();
    for (c, t) in m.tets.iter().enumerate() {
        for &v in t {
            if v as usize >= n {
                return Err(MvrError::BadIndex { input: input.into(), cell: c, point: v, count: n });
            }
        }
    }
    Ok(())
}

/// The closed boundary surface S of a tet mesh: facets used by exactly one tet, oriented outward, in the order
/// (tet index, local face). Vertex ids are the tet mesh's point ids.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundarySurface {
    /// Outward-oriented boundary triangles.
    pub facets: Vec<[u32; 3]>,
    /// The tet each facet belongs to.
    pub tet_of_facet: Vec<u32>,
    /// Sorted, deduplicated ids of the vertices on the boundary.
    pub vertices: Vec<u32>,
}

/// Extract the boundary of `mesh`. Tets with negative volume are treated as if their orientation were flipped,
/// so facets are outward for any input orientation.
pub fn boundary_surface(mesh: &TetMesh) -> BoundarySurface {
    let p = &mesh.points;
    // (sorted key, tet, oriented face)
    let mut faces: Vec<([u32; 3], u32, [u32; 3])> = Vec::with_capacity(mesh.tets.len() * 4);
    for (ti, t) in mesh.tets.iter().enumerate() {
        let [a, b, c, d] = *t;
        let vol = (p[b as usize] - p[a as usize])
            .cross(&(p[c as usize] - p[a as usize]))
            .dot(&(p[d as usize] - p[a as usize]));
        // Outward faces of a positively oriented tet.
        let mut f = [[b, c, d], [a, d, c], [a, b, d], [a, c, b]];
        if vol < 0.0 {
            for x in f.iter_mut() {
                x.swap(1, 2);
            }
        }
        for x in f {
            let mut k = x;
            k.sort_unstable();
            faces.push((k, ti as u32, x));
        }
    }
    let mut idx: Vec<usize> = (0..faces.len()).collect();
    idx.sort_unstable_by(|&i, &j| faces[i].0.cmp(&faces[j].0).then(i.cmp(&j)));
    let mut boundary: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i + 1;
        while j < idx.len() && faces[idx[j]].0 == faces[idx[i]].0 {
            j += 1;
        }
        if j - i == 1 {
            boundary.push(idx[i]);
        }
        i = j;
    }
    boundary.sort_unstable();
    let facets: Vec<[u32; 3]> = boundary.iter().map(|&i| faces[i].2).collect();
    let tet_of_facet = boundary.iter().map(|&i| faces[i].1).collect();
    let mut vertices: Vec<u32> = facets.iter().flatten().copied().collect();
    vertices.sort_unstable();
    vertices.dedup();
    BoundarySurface { facets, tet_of_facet, vertices }
}

/// Unit normal of triangle `t` following its winding (zero vector for a degenerate triangle).
pub fn triangle_normal(points: &[P3], t: &[u32; 3]) -> V3 {
    let n = area_vector(points, t);
    let l = n.norm();
    if l > 0.0 {
        n / l
    } else {
        V3::zeros()
    }
}

/// Twice-area-free area vector ½(b−a)×(c−a) of triangle `t`.
pub fn area_vector(points: &[P3], t: &[u32; 3]) -> V3 {
    let a = points[t[0] as usize];
    (points[t[1] as usize] - a).cross(&(points[t[2] as usize] - a)) * 0.5
}

/// Connected components of a triangle surface (triangles sharing a vertex index are connected). Returns the
/// component of every triangle, numbered in order of their first triangle, and the number of components.
pub fn triangle_components(n_points: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..n_points as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for t in triangles {
        for &v in &t[1..] {
            let r0 = find(&mut parent, t[0]);
            let r = find(&mut parent, v);
            if r != r0 {
                let (lo, hi) = if r < r0 { (r, r0) } else { (r0, r) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut label: Vec<u32> = vec![u32::MAX; n_points];
    let mut count = 0u32;
    let mut comp = Vec::with_capacity(triangles.len());
    for t in triangles {
        let r = find(&mut parent, t[0]);
        if label[r as usize] == u32::MAX {
            label[r as usize] = count;
            count += 1;
        }
        comp.push(label[r as usize]);
    }
    (comp, count as usize)
}

/// Axis-aligned bounding box (min, max) of points; `None` for an empty set.
pub fn bounding_box(points: &[P3]) -> Option<(P3, P3)> {
    let mut it = points.iter();
    let first = *it.next()?;
    let (mut lo, mut hi) = (first, first);
    for p in it {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets sharing a face: 6 boundary facets, all outward.
    #[test]
    fn boundary_of_two_tets_is_outward() {
        let points = vec![
            P3::new(0.0, 0.0, 0.0),
            P3::new(1.0, 0.0, 0.0),
            P3::new(0.0, 1.0, 0.0),
            P3::new(0.0, 0.0, 1.0),
            P3::new(0.0, 0.0, -1.0),
        ];
        // Second tet is negatively oriented on purpose.
        let mesh = TetMesh { points: points.clone(), tets: vec![[0, 1, 2, 3], [0, 1, 2, 4]], ..Default::default() };
        let b = boundary_surface(&mesh);
        assert_eq!(b.facets.len(), 6);
        assert_eq!(b.vertices, vec![0, 1, 2, 3, 4]);
        let centroid = P3::new(0.2, 0.2, 0.0);
        let mut total = V3::zeros();
        for f in &b.facets {
            let n = area_vector(&points, f);
            let c = (points[f[0] as usize].coords + points[f[1] as usize].coords + points[f[2] as usize].coords) / 3.0;
            assert!(n.dot(&(c - centroid.coords)) > 0.0, "facet {f:?} points inward");
            total += n;
        }
        assert!(total.norm() < 1e-12, "closed surface has zero total area vector");
    }

    #[test]
    fn components_are_numbered_by_first_triangle() {
        let tris = vec![[3, 4, 5], [0, 1, 2], [5, 6, 3], [2, 1, 7]];
        let (c, n) = triangle_components(8, &tris);
        assert_eq!(n, 2);
        assert_eq!(c, vec![0, 1, 0, 1]);
    }
}
