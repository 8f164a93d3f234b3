//! The kept sub-complex of the Delaunay tetrahedralisation: boundary faces, the vertex-link manifold test, the
//! local repair of non-manifold vertices and the peeling of boundary slivers.

use rayon::prelude::*;

use super::delaunay::NONE;
use super::quality::min_dihedral_deg;

/// Outward faces of a positive tet: the face opposite vertex `k` is `FACES[k]` (msml-geom's convention).
pub use msml_geom::topology::TET_FACES as FACES;

/// A Delaunay tetrahedralisation with a "kept" flag per tet (the volume mesh is the kept set).
pub struct Complex<'a> {
    /// Point coordinates.
    pub pts: &'a [[f64; 3]],
    /// Tets (positive).
    pub tets: Vec<[u32; 4]>,
    /// Face neighbours ([`NONE`] on the hull).
    pub nbr: Vec<[u32; 4]>,
    /// Kept flag.
    pub kept: Vec<bool>,
    /// Vertex → incident tets (CSR over all tets, kept or not).
    v_start: Vec<u32>,
    v_tets: Vec<u32>,
}

impl<'a> Complex<'a> {
    /// Wrap a triangulation.
    pub fn new(pts: &'a [[f64; 3]], tets: Vec<[u32; 4]>, nbr: Vec<[u32; 4]>, kept: Vec<bool>) -> Self {
        let n = pts.len();
        let mut start = vec![0u32; n + 1];
        for t in &tets {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut vt = vec![0u32; start[n] as usize];
        for (ti, t) in tets.iter().enumerate() {
            for &v in t {
                vt[fill[v as usize] as usize] = ti as u32;
                fill[v as usize] += 1;
            }
        }
        Complex { pts, tets, nbr, kept, v_start: start, v_tets: vt }
    }

    /// Tets incident to vertex `v`.
    #[inline]
    pub fn star(&self, v: u32) -> &[u32] {
        &self.v_tets[self.v_start[v as usize] as usize..self.v_start[v as usize + 1] as usize]
    }

    /// Coordinates of tet `t`.
    #[inline]
    pub fn coords(&self, t: u32) -> [[f64; 3]; 4] {
        self.tets[t as usize].map(|v| self.pts[v as usize])
    }

    /// Is face `k` of kept tet `t` on the boundary of the kept set?
    #[inline]
    pub fn is_boundary_face(&self, t: u32, k: usize) -> bool {
        let m = self.nbr[t as usize][k];
        m == NONE || !self.kept[m as usize]
    }

    /// Number of boundary faces of kept tet `t`.
    pub fn boundary_faces(&self, t: u32) -> usize {
        (0..4).filter(|&k| self.is_boundary_face(t, k)).count()
    }

    /// Is the kept set a 2-manifold-with-boundary around `v`? True when `v` is unused, interior, or when its
    /// boundary link (the edges opposite `v` in its boundary faces) is one simple cycle — this rejects pinched
    /// vertices, non-manifold edges and tets touching only at `v`.
    pub fn vertex_ok(&self, v: u32) -> bool {
        let mut link: Vec<(u32, u32)> = Vec::new();
        let mut any = false;
        for &t in self.star(v) {
            if !self.kept[t as usize] {
                continue;
            }
            any = true;
            let tv = self.tets[t as usize];
            for k in 0..4 {
                if tv[k] == v || !self.is_boundary_face(t, k) {
                    continue;
                }
                let mut e = [0u32; 2];
                let mut c = 0;
                for l in 0..4 {
                    if l != k && tv[l] != v {
                        e[c] = tv[l];
                        c += 1;
                    }
                }
                link.push((e[0], e[1]));
            }
        }
        if !any || link.is_empty() {
            return true;
        }
        // Each link vertex must have degree 2 and the link must be a single cycle.
        let mut deg: Vec<(u32, u32)> = link.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
        deg.sort_unstable();
        let m = deg.len();
        let mut i = 0;
        while i < m {
            let mut j = i;
            while j < m && deg[j].0 == deg[i].0 {
                j += 1;
            }
            if j - i != 2 {
                return false;
            }
            i = j;
        }
        // Walk the cycle from the first link vertex.
        let nodes = m / 2;
        let start = deg[0].0;
        let mut prev = start;
        let mut cur = deg[0].1;
        let mut steps = 1;
        let next_of = |x: u32, from: u32| -> u32 {
            let p = deg.partition_point(|e| e.0 < x);
            if deg[p].1 != from {
                deg[p].1
            } else {
                deg[p + 1].1
            }
        };
        while cur != start {
            let nx = next_of(cur, prev);
            prev = cur;
            cur = nx;
            steps += 1;
            if steps > nodes {
                return false;
            }
        }
        steps == nodes
    }

    /// Vertices used by kept tets whose neighbourhood is not manifold (sorted).
    pub fn bad_vertices(&self) -> Vec<u32> {
        (0..self.pts.len() as u32).into_par_iter().filter(|&v| !self.vertex_ok(v)).collect()
    }

    fn bad_count(&self, vs: &[u32]) -> usize {
        vs.iter().filter(|&&v| !self.vertex_ok(v)).count()
    }

    /// Greedy local repair of non-manifold vertices: at each bad vertex try removing a kept boundary tet or
    /// adding an adjacent outside tet (the most ambiguous first, by `score`, lower = try first) and keep the
    /// change when it reduces the number of bad vertices among the tet's corners. Returns the bad vertices left.
    pub fn repair_manifold(&mut self, score: &(dyn Fn(u32) -> f64 + Sync), passes: usize) -> Vec<u32> {
        let mut bad = self.bad_vertices();
        for _ in 0..passes {
            if bad.is_empty() {
                break;
            }
            let mut changed = false;
            for &v in &bad {
                if self.vertex_ok(v) {
                    continue;
                }
                let mut ops: Vec<(f64, u32)> = Vec::new();
                for &t in self.star(v) {
                    let touches_kept = self.kept[t as usize]
                        || (0..4).any(|k| {
                            let m = self.nbr[t as usize][k];
                            m != NONE && self.kept[m as usize]
                        });
                    if !touches_kept || (self.kept[t as usize] && self.boundary_faces(t) == 0) {
                        continue;
                    }
                    ops.push((score(t), t));
                }
                ops.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                for &(_, t) in &ops {
                    let corners = self.tets[t as usize];
                    let before = self.bad_count(&corners);
                    self.kept[t as usize] = !self.kept[t as usize];
                    let after = self.bad_count(&corners);
                    if after < before {
                        changed = true;
                        break;
                    }
                    self.kept[t as usize] = !self.kept[t as usize];
                }
            }
            bad = self.bad_vertices();
            if !changed {
                break;
            }
        }
        bad
    }

    /// Remove kept boundary tets whose smallest dihedral angle is below `min_deg`, as long as the boundary stays
    /// manifold around their corners; newly exposed slivers are peeled too. Returns the number removed.
    pub fn peel_slivers(&mut self, min_deg: f64) -> usize {
        let q: Vec<f64> =
            (0..self.tets.len() as u32).into_par_iter().map(|t| min_dihedral_deg(&self.coords(t))).collect();
        let mut queue: std::collections::VecDeque<u32> = (0..self.tets.len() as u32)
            .filter(|&t| self.kept[t as usize] && q[t as usize] < min_deg && self.boundary_faces(t) > 0)
            .collect();
        let mut removed = 0;
        while let Some(t) = queue.pop_front() {
            if !self.kept[t as usize] || self.boundary_faces(t) == 0 {
                continue;
            }
            let corners = self.tets[t as usize];
            let before = self.bad_count(&corners);
            self.kept[t as usize] = false;
            if self.bad_count(&corners) > before {
                self.kept[t as usize] = true;
                continue;
            }
            removed += 1;
            for k in 0..4 {
                let m = self.nbr[t as usize][k];
                if m != NONE && self.kept[m as usize] && q[m as usize] < min_deg {
                    queue.push_back(m);
                }
            }
        }
        removed
    }

    /// Kept tets with a smallest dihedral angle below `min_deg` (sorted).
    pub fn slivers(&self, min_deg: f64) -> Vec<u32> {
        (0..self.tets.len() as u32)
            .into_par_iter()
            .filter(|&t| self.kept[t as usize] && min_dihedral_deg(&self.coords(t)) < min_deg)
            .collect()
    }
}

/// Sliver removal by local topological flips inside the kept set (the union of the tets, hence the boundary and
/// the conformity, is unchanged): a 2-3 flip replaces a sliver and a face neighbour by three tets around the
/// edge joining their apexes; a 3-2 flip replaces the three tets around an interior edge of a sliver by two.
/// A flip is applied only when every new tet is strictly positive (exact predicates) and the smallest dihedral
/// angle strictly improves. Returns the number of flips.
pub fn flip_slivers(pts: &[[f64; 3]], tets: &mut Vec<[u32; 4]>, min_deg: f64, passes: usize) -> usize {
    use super::predicates::orient3d;
    use std::collections::HashMap;
    let p = |v: u32| &pts[v as usize];
    let q = |t: &[u32; 4]| min_dihedral_deg(&t.map(|v| pts[v as usize]));
    let positive = |t: [u32; 4]| -> Option<[u32; 4]> {
        let o = orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[3]));
        if o > 0.0 {
            Some(t)
        } else if o < 0.0 {
            Some([t[1], t[0], t[2], t[3]])
        } else {
            None
        }
    };
    // Does segment de cross the interior of triangle abc?
    let crosses = |d: u32, e: u32, a: u32, b: u32, c: u32| {
        let s1 = orient3d(p(d), p(e), p(a), p(b));
        let s2 = orient3d(p(d), p(e), p(b), p(c));
        let s3 = orient3d(p(d), p(e), p(c), p(a));
        (s1 > 0.0 && s2 > 0.0 && s3 > 0.0) || (s1 < 0.0 && s2 < 0.0 && s3 < 0.0)
    };
    let mut total = 0;
    for _ in 0..passes {
        let mut face_map: HashMap<[u32; 3], Vec<u32>, std::hash::BuildHasherDefault<super::sampling::CellHasher>> =
            HashMap::default();
        let mut edge_map: HashMap<[u32; 2], Vec<u32>, std::hash::BuildHasherDefault<super::sampling::CellHasher>> =
            HashMap::default();
        for (i, t) in tets.iter().enumerate() {
            for k in 0..4 {
                let mut f = [t[(k + 1) % 4], t[(k + 2) % 4], t[(k + 3) % 4]];
                f.sort_unstable();
                face_map.entry(f).or_default().push(i as u32);
            }
            for a in 0..4 {
                for b in a + 1..4 {
                    let e = [t[a].min(t[b]), t[a].max(t[b])];
                    edge_map.entry(e).or_default().push(i as u32);
                }
            }
        }
        let slivers: Vec<u32> = (0..tets.len() as u32).filter(|&t| q(&tets[t as usize]) < min_deg).collect();
        if slivers.is_empty() {
            break;
        }
        let mut touched = vec![false; tets.len()];
        let mut removed: Vec<u32> = Vec::new();
        let mut added: Vec<[u32; 4]> = Vec::new();
        for &s in &slivers {
            if touched[s as usize] {
                continue;
            }
            let ts = tets[s as usize];
            let old_q = q(&ts);
            let mut best: Option<(f64, Vec<u32>, Vec<[u32; 4]>)> = None;
            // 2-3 flips with each face neighbour.
            for k in 0..4 {
                let mut f = [ts[(k + 1) % 4], ts[(k + 2) % 4], ts[(k + 3) % 4]];
                f.sort_unstable();
                let Some(owners) = face_map.get(&f) else {
                    continue;
                };
                let Some(&u) = owners.iter().find(|&&u| u != s) else {
                    continue;
                };
                if touched[u as usize] {
                    continue;
                }
                let tu = tets[u as usize];
                let d = ts[k];
                let e = *tu.iter().find(|v| !f.contains(v)).expect("apex");
                if !crosses(d, e, f[0], f[1], f[2]) {
                    continue;
                }
                let new: Option<Vec<[u32; 4]>> =
                    [[f[0], f[1], d, e], [f[1], f[2], d, e], [f[2], f[0], d, e]].into_iter().map(positive).collect();
                let Some(new) = new else { continue };
                let nq = new.iter().map(|t| q(t)).fold(f64::INFINITY, f64::min);
                let oq = old_q.min(q(&tu));
                if nq > oq && best.as_ref().is_none_or(|b| nq > b.0) {
                    best = Some((nq, vec![s, u], new));
                }
            }
            // 3-2 flips around each edge of the sliver with exactly three tets in a closed ring.
            for a in 0..4 {
                for b in a + 1..4 {
                    let e = [ts[a].min(ts[b]), ts[a].max(ts[b])];
                    let Some(star) = edge_map.get(&e) else {
                        continue;
                    };
                    if star.len() != 3 || star.iter().any(|&t| touched[t as usize]) {
                        continue;
                    }
                    let mut ring: Vec<u32> =
                        star.iter().flat_map(|&t| tets[t as usize]).filter(|v| !e.contains(v)).collect();
                    ring.sort_unstable();
                    ring.dedup();
                    if ring.len() != 3 || !crosses(e[0], e[1], ring[0], ring[1], ring[2]) {
                        continue;
                    }
                    // The *segment* must cross the ring's triangle, not only its line: with both ends on one
                    // side the two new tets would overlap (and `positive` would hide it by reorienting them).
                    let (o0, o1) = (
                        orient3d(p(ring[0]), p(ring[1]), p(ring[2]), p(e[0])),
                        orient3d(p(ring[0]), p(ring[1]), p(ring[2]), p(e[1])),
                    );
                    if !((o0 > 0.0 && o1 < 0.0) || (o0 < 0.0 && o1 > 0.0)) {
                        continue;
                    }
                    let new: Option<Vec<[u32; 4]>> =
                        [[ring[0], ring[1], ring[2], e[0]], [ring[0], ring[1], ring[2], e[1]]]
                            .into_iter()
                            .map(positive)
                            .collect();
                    let Some(new) = new else { continue };
                    let nq = new.iter().map(|t| q(t)).fold(f64::INFINITY, f64::min);
                    let oq = star.iter().map(|&t| q(&tets[t as usize])).fold(f64::INFINITY, f64::min);
                    if nq > oq && best.as_ref().is_none_or(|b| nq > b.0) {
                        best = Some((nq, star.clone(), new));
                    }
                }
            }
            if let Some((_, old, new)) = best {
                // Touch the old tets and their face neighbours so this pass's adjacency stays valid.
                for &t in &old {
                    touched[t as usize] = true;
                    let tv = tets[t as usize];
                    for k in 0..4 {
                        let mut f = [tv[(k + 1) % 4], tv[(k + 2) % 4], tv[(k + 3) % 4]];
                        f.sort_unstable();
                        if let Some(o) = face_map.get(&f) {
                            for &x in o {
                                touched[x as usize] = true;
                            }
                        }
                    }
                    for a in 0..4 {
                        for b in a + 1..4 {
                            let e = [tv[a].min(tv[b]), tv[a].max(tv[b])];
                            if let Some(o) = edge_map.get(&e) {
                                for &x in o {
                                    touched[x as usize] = true;
                                }
                            }
                        }
                    }
                }
                removed.extend_from_slice(&old);
                added.extend(new);
                total += 1;
            }
        }
        if removed.is_empty() {
            break;
        }
        removed.sort_unstable();
        let mut keep = vec![true; tets.len()];
        for &r in &removed {
            keep[r as usize] = false;
        }
        let mut next: Vec<[u32; 4]> = tets.iter().zip(&keep).filter(|(_, k)| **k).map(|(t, _)| *t).collect();
        next.extend(added);
        *tets = next;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tetmesh::mesher::folded_faces;
    use crate::tetmesh::quality::tet_volume;

    fn positive(pts: &[[f64; 3]], t: [u32; 4]) -> [u32; 4] {
        if tet_volume(&t.map(|v| pts[v as usize])) < 0.0 {
            [t[1], t[0], t[2], t[3]]
        } else {
            t
        }
    }

    /// Three tets around an edge whose *line* crosses the ring triangle but whose segment lies on one side of
    /// it (a "tent"): the 3-2 flip would put two overlapping tets there and must be refused.
    #[test]
    fn refuses_a_3_2_flip_when_the_edge_does_not_pierce_the_ring() {
        let pts = vec![[1.0, 0.0, 0.0], [-0.5, 0.866, 0.0], [-0.5, -0.866, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 2.0]];
        let mut tets: Vec<[u32; 4]> = (0..3).map(|i| positive(&pts, [3, 4, i, (i + 1) % 3])).collect();
        let volume = |tets: &[[u32; 4]]| tets.iter().map(|t| tet_volume(&t.map(|v| pts[v as usize]))).sum::<f64>();
        let v0 = volume(&tets);
        assert_eq!(folded_faces(&tets), 0);
        // A threshold above every angle makes all three tets "slivers", so only validity can stop the flip.
        flip_slivers(&pts, &mut tets, 89.0, 2);
        assert_eq!(folded_faces(&tets), 0, "{tets:?}");
        assert!((volume(&tets) - v0).abs() < 1e-12);
    }

    /// The same ring pierced by the edge (a tall bipyramid, worst angle 39° → 63° after the flip): the 3-2 flip
    /// is valid and keeps the volume.
    #[test]
    fn flips_3_2_in_a_bipyramid() {
        let pts = vec![[1.0, 0.0, 0.0], [-0.5, 0.866, 0.0], [-0.5, -0.866, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
        let mut tets: Vec<[u32; 4]> = (0..3).map(|i| positive(&pts, [3, 4, i, (i + 1) % 3])).collect();
        let volume = |tets: &[[u32; 4]]| tets.iter().map(|t| tet_volume(&t.map(|v| pts[v as usize]))).sum::<f64>();
        let v0 = volume(&tets);
        assert_eq!(flip_slivers(&pts, &mut tets, 45.0, 2), 1);
        assert_eq!(tets.len(), 2);
        assert_eq!(folded_faces(&tets), 0);
        assert!((volume(&tets) - v0).abs() < 1e-12);
    }
}
