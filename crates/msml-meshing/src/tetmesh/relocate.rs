//! Sliver removal by vertex relocation: the connectivity is fixed, vertices of slivers move to where the worst
//! tet around them is best (a derivative-free pattern search on the smallest dihedral angle of the vertex star).
//!
//! Why this stage exists: on a marching-cubes shell the surface samples of a 0.5 mm leaflet come in nearly
//! coplanar groups, and some Delaunay tets between them stay flat whatever the re-sampling does. Moving one of
//! their vertices a few hundredths of a millimetre off the input surface (bounded by `max_offset`, a fraction of
//! `facetDistance`) or along it makes them fat, without touching the boundary's topology: the boundary stays the
//! same closed 2-manifold, every tet stays positive, and the Hausdorff distance grows by at most `max_offset`.

use super::quality::{min_dihedral_deg, tet_volume};

/// The pattern of search directions: the 26 neighbours of a cube centre, normalised.
fn directions() -> Vec<[f64; 3]> {
    let mut d = Vec::with_capacity(26);
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    let l = ((x * x + y * y + z * z) as f64).sqrt();
                    d.push([x as f64 / l, y as f64 / l, z as f64 / l]);
                }
            }
        }
    }
    d
}

/// What the relocation did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RelocationStats {
    /// Vertex moves accepted.
    pub moves: usize,
    /// Passes run.
    pub passes: usize,
    /// Tets below the target that remain.
    pub slivers_left: usize,
}

/// Move vertices of tets whose smallest dihedral angle is below `target_deg` so that the smallest dihedral
/// angle of their star increases. A boundary vertex (`on_boundary`) may end at most `max_offset` from the input
/// surface (`dist_to_input`); interior vertices move freely within their star. A move is accepted only when
/// every tet of the star stays positive (volume above a relative floor) and the star's worst angle strictly
/// improves, so the global smallest angle never decreases. Sequential and index-ordered: deterministic.
pub fn relocate_sliver_vertices(
    pts: &mut [[f64; 3]],
    tets: &[[u32; 4]],
    on_boundary: &[bool],
    dist_to_input: &dyn Fn(&[f64; 3]) -> f64,
    max_offset: f64,
    target_deg: f64,
    max_passes: usize,
) -> RelocationStats {
    let n = pts.len();
    let mut start = vec![0usize; n + 1];
    for t in tets {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut star = vec![0u32; start[n]];
    for (ti, t) in tets.iter().enumerate() {
        for &v in t {
            star[fill[v as usize]] = ti as u32;
            fill[v as usize] += 1;
        }
    }
    let dirs = directions();
    let q = |pts: &[[f64; 3]], t: u32| min_dihedral_deg(&tets[t as usize].map(|v| pts[v as usize]));
    let mut stats = RelocationStats::default();
    for _ in 0..max_passes {
        stats.passes += 1;
        let mut slivers: Vec<(f64, u32)> =
            (0..tets.len() as u32).map(|t| (q(pts, t), t)).filter(|&(a, _)| a < target_deg).collect();
        if slivers.is_empty() {
            break;
        }
        slivers.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut moved_this_pass = 0;
        for &(_, s) in &slivers {
            if q(pts, s) >= target_deg {
                continue; // fixed by an earlier move of this pass
            }
            let mut verts = tets[s as usize];
            verts.sort_unstable();
            for v in verts {
                let st = &star[start[v as usize]..start[v as usize + 1]];
                moved_this_pass +=
                    relocate_one(pts, tets, st, v, on_boundary[v as usize], dist_to_input, max_offset, &dirs);
            }
        }
        stats.moves += moved_this_pass;
        if moved_this_pass == 0 {
            break;
        }
    }
    stats.slivers_left = (0..tets.len() as u32).filter(|&t| q(pts, t) < target_deg).count();
    stats
}

/// Pattern search for one vertex; returns the number of accepted moves.
#[allow(clippy::too_many_arguments)]
fn relocate_one(
    pts: &mut [[f64; 3]],
    tets: &[[u32; 4]],
    star: &[u32],
    v: u32,
    boundary: bool,
    dist_to_input: &dyn Fn(&[f64; 3]) -> f64,
    max_offset: f64,
    dirs: &[[f64; 3]],
) -> usize {
    let p0 = pts[v as usize];
    // Local length scale: mean edge from v within its star; volumes must stay above a relative floor.
    let (mut lsum, mut lcount) = (0.0, 0);
    for &t in star {
        for &u in &tets[t as usize] {
            if u != v {
                let d = pts[u as usize];
                lsum += ((d[0] - p0[0]).powi(2) + (d[1] - p0[1]).powi(2) + (d[2] - p0[2]).powi(2)).sqrt();
                lcount += 1;
            }
        }
    }
    if lcount == 0 {
        return 0;
    }
    let h = lsum / lcount as f64;
    let vol_floor = 1e-6 * h * h * h;
    let eval = |pts: &[[f64; 3]], x: &[f64; 3]| -> Option<f64> {
        let mut worst = f64::INFINITY;
        for &t in star {
            let c = tets[t as usize].map(|u| if u == v { *x } else { pts[u as usize] });
            if tet_volume(&c) <= vol_floor {
                return None;
            }
            worst = worst.min(min_dihedral_deg(&c));
        }
        Some(worst)
    };
    let Some(mut best) = eval(pts, &p0) else {
        return 0;
    };
    let mut x = p0;
    let mut moves = 0;
    for scale in [0.2, 0.1, 0.05, 0.025, 0.0125] {
        let step = scale * h;
        for _ in 0..6 {
            let mut cand: Option<(f64, [f64; 3])> = None;
            for d in dirs {
                let y = [x[0] + step * d[0], x[1] + step * d[1], x[2] + step * d[2]];
                if boundary && dist_to_input(&y) > max_offset {
                    continue;
                }
                if let Some(f) = eval(pts, &y) {
                    if f > best + 1e-9 && cand.is_none_or(|c| f > c.0) {
                        cand = Some((f, y));
                    }
                }
            }
            match cand {
                Some((f, y)) => {
                    best = f;
                    x = y;
                }
                None => break,
            }
        }
    }
    if x != p0 {
        pts[v as usize] = x;
        moves += 1;
    }
    moves
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat "cap" (apex almost in the base plane) inside a fan of good tets: relocating the apex, free
    /// (interior), makes every tet fat; constrained to stay within 0.01 of the plane z = 0 it can only improve
    /// within that band — and never makes the worst angle worse.
    #[test]
    fn lifts_a_flat_apex() {
        // Base triangle, a flat apex just above it, and a top vertex closing the star from above.
        let mut pts = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.9, 0.0], [0.5, 0.3, 0.001], [0.5, 0.3, 1.0]];
        let tets = vec![[0, 1, 2, 3], [0, 1, 3, 4], [1, 2, 3, 4], [2, 0, 3, 4]];
        let tets: Vec<[u32; 4]> = tets
            .into_iter()
            .map(|t: [u32; 4]| {
                let c = t.map(|v| pts[v as usize]);
                if tet_volume(&c) < 0.0 {
                    [t[1], t[0], t[2], t[3]]
                } else {
                    t
                }
            })
            .collect();
        let q0 = tets.iter().map(|t| min_dihedral_deg(&t.map(|v| pts[v as usize]))).fold(f64::INFINITY, f64::min);
        assert!(q0 < 1.0);
        let plane = |p: &[f64; 3]| p[2].abs();
        let on_boundary = vec![true, true, true, false, true];
        let mut constrained = pts.clone();
        relocate_sliver_vertices(&mut constrained, &tets, &[true; 5], &plane, 0.01, 10.0, 4);
        assert!(constrained[3][2].abs() <= 0.01 + 1e-12);
        let qc =
            tets.iter().map(|t| min_dihedral_deg(&t.map(|v| constrained[v as usize]))).fold(f64::INFINITY, f64::min);
        assert!(qc > q0);
        let s = relocate_sliver_vertices(&mut pts, &tets, &on_boundary, &plane, 0.01, 10.0, 4);
        assert!(s.moves >= 1);
        let q1 = tets.iter().map(|t| min_dihedral_deg(&t.map(|v| pts[v as usize]))).fold(f64::INFINITY, f64::min);
        assert!(q1 >= 10.0, "min dihedral after relocation {q1}");
        assert!(tets.iter().all(|t| tet_volume(&t.map(|v| pts[v as usize])) > 0.0));
        // Boundary vertices stayed where they were (within the band): here they are all on z = 0 or the top.
        for v in [0, 1, 2] {
            assert!(pts[v][2].abs() <= 0.01 + 1e-12);
        }
    }
}
