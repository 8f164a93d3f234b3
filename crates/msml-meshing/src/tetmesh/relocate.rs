//! Sliver removal by vertex relocation: the connectivity is fixed, vertices of slivers move to where the worst
//! tet around them is best (a derivative-free pattern search on the smallest dihedral angle of the vertex star).
//!
//! Why this stage exists: on a marching-cubes shell the surface samples of a 0.5 mm leaflet come in nearly
//! coplanar groups, and some Delaunay tets between them stay flat whatever the re-sampling does. Moving one of
//! their vertices a few hundredths of a millimetre off the input surface (bounded by `max_offset`, a fraction of
//! `facetDistance`) or along it makes them fat, without touching the boundary's topology: the boundary stays the
//! same closed 2-manifold, every tet stays positive, and every boundary vertex stays within `max_offset` of the
//! input. (Vertices may also slide along the input, which changes the chord error of their facets; the mesher
//! measures the resulting Hausdorff distance and reports it.)

use super::quality::{min_dihedral_deg, tet_volume};
use super::surface::{dot, norm, sub};

/// The pattern of search directions: the 26 neighbours of a cube centre, normalised.
static DIRECTIONS: std::sync::LazyLock<Vec<[f64; 3]>> = std::sync::LazyLock::new(|| {
    let mut d = Vec::with_capacity(26);
    for x in -1i32..=1 {
        for y in -1i32..=1 {
            for z in -1i32..=1 {
                if (x, y, z) != (0, 0, 0) {
                    let l = ((x * x + y * y + z * z) as f64).sqrt();
                    d.push([x as f64 / l, y as f64 / l, z as f64 / l]);
                }
            }
        }
    }
    d
});

/// What the relocation did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RelocationStats {
    /// Vertex moves accepted.
    pub moves: usize,
    /// Passes run.
    pub passes: usize,
    /// Elements below the target that remain (tets for slivers, boundary facets for facet angles).
    pub slivers_left: usize,
}

/// Vertex → incident tets (CSR).
struct Stars {
    start: Vec<usize>,
    tets: Vec<u32>,
}

impl Stars {
    fn new(n: usize, tets: &[[u32; 4]]) -> Stars {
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
        Stars { start, tets: star }
    }

    fn of(&self, v: u32) -> &[u32] {
        &self.tets[self.start[v as usize]..self.start[v as usize + 1]]
    }
}

/// Where a vertex may go and what it must keep.
struct Constraint<'a> {
    boundary: bool,
    dist_to_input: &'a dyn Fn(&[f64; 3]) -> f64,
    max_offset: f64,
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
    let stars = Stars::new(pts.len(), tets);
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
                let star = stars.of(v);
                let c = Constraint { boundary: on_boundary[v as usize], dist_to_input, max_offset };
                moved_this_pass += pattern_search(pts, tets, star, v, &c, &|pts, x| {
                    star_min_dihedral(pts, tets, star, v, x).map(|d| (d, 0.0))
                });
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

/// Move boundary vertices of boundary facets whose smallest angle is below `facet_target_deg` (CGAL's
/// `facetAngle`) to enlarge that angle, without letting the smallest dihedral angle of any star drop below
/// `min(its current value, dihedral_floor_deg)` and within `max_offset` of the input. `faces` are the boundary
/// facets (any orientation). Returns the facets still below the target.
#[allow(clippy::too_many_arguments)]
pub fn relocate_for_facet_angles(
    pts: &mut [[f64; 3]],
    tets: &[[u32; 4]],
    faces: &[[u32; 3]],
    dist_to_input: &dyn Fn(&[f64; 3]) -> f64,
    max_offset: f64,
    dihedral_floor_deg: f64,
    facet_target_deg: f64,
    max_passes: usize,
) -> RelocationStats {
    let stars = Stars::new(pts.len(), tets);
    // Vertex → boundary facets (CSR).
    let n = pts.len();
    let mut fstart = vec![0usize; n + 1];
    for f in faces {
        for &v in f {
            fstart[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        fstart[i + 1] += fstart[i];
    }
    let mut fill = fstart.clone();
    let mut vfaces = vec![0u32; fstart[n]];
    for (fi, f) in faces.iter().enumerate() {
        for &v in f {
            vfaces[fill[v as usize]] = fi as u32;
            fill[v as usize] += 1;
        }
    }
    let angle = |pts: &[[f64; 3]], f: u32| min_triangle_angle_deg(&faces[f as usize].map(|v| pts[v as usize]));
    let mut stats = RelocationStats::default();
    for _ in 0..max_passes {
        stats.passes += 1;
        let mut verts: Vec<u32> = (0..faces.len() as u32)
            .filter(|&f| angle(pts, f) < facet_target_deg)
            .flat_map(|f| faces[f as usize])
            .collect();
        if verts.is_empty() {
            break;
        }
        verts.sort_unstable();
        verts.dedup();
        let mut moved_this_pass = 0;
        for v in verts {
            let star = stars.of(v);
            let fan = &vfaces[fstart[v as usize]..fstart[v as usize + 1]];
            let c = Constraint { boundary: true, dist_to_input, max_offset };
            let p0 = pts[v as usize];
            let Some(d0) = star_min_dihedral(pts, tets, star, v, &p0) else { continue };
            let floor = d0.min(dihedral_floor_deg);
            let fan_angle = |pts: &[[f64; 3]], x: &[f64; 3]| {
                fan.iter()
                    .map(|&f| {
                        min_triangle_angle_deg(&faces[f as usize].map(|u| if u == v { *x } else { pts[u as usize] }))
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let a0 = fan_angle(pts, &p0);
            moved_this_pass += pattern_search(pts, tets, star, v, &c, &|pts, x| {
                let d = star_min_dihedral(pts, tets, star, v, x)?;
                let a = fan_angle(pts, x);
                // Neither the star's dihedral floor nor the fan's smallest facet angle may get worse.
                if d < floor || a < a0.min(facet_target_deg) {
                    return None;
                }
                Some((d.min(dihedral_floor_deg), a.min(facet_target_deg)))
            });
        }
        stats.moves += moved_this_pass;
        if moved_this_pass == 0 {
            break;
        }
    }
    stats.slivers_left = (0..faces.len() as u32).filter(|&f| angle(pts, f) < facet_target_deg).count();
    stats
}

/// Smallest angle of a triangle in degrees.
pub fn min_triangle_angle_deg(p: &[[f64; 3]; 3]) -> f64 {
    let mut m = f64::INFINITY;
    for k in 0..3 {
        let u = sub(&p[(k + 1) % 3], &p[k]);
        let w = sub(&p[(k + 2) % 3], &p[k]);
        let c = dot(&u, &w) / (norm(&u) * norm(&w));
        m = m.min(c.clamp(-1.0, 1.0).acos().to_degrees());
    }
    m
}

/// Smallest dihedral angle of `v`'s star with `v` at `x` (`pts` holds `v` at its current position); `None` when
/// a tet would get flatter than `min(its current volume, 1e-6·h³)` or not stay positive. The current position is
/// therefore always feasible, even for the flattest slivers — which are the ones that need moving.
fn star_min_dihedral(pts: &[[f64; 3]], tets: &[[u32; 4]], star: &[u32], v: u32, x: &[f64; 3]) -> Option<f64> {
    let h = star_scale(pts, tets, star, v);
    let vol_floor = 1e-6 * h * h * h;
    let mut worst = f64::INFINITY;
    for &t in star {
        let tv = tets[t as usize];
        let c = tv.map(|u| if u == v { *x } else { pts[u as usize] });
        let vol = tet_volume(&c);
        let vol0 = tet_volume(&tv.map(|u| pts[u as usize]));
        if vol <= 0.0 || vol < vol0.min(vol_floor) {
            return None;
        }
        worst = worst.min(min_dihedral_deg(&c));
    }
    Some(worst)
}

/// Local length scale: mean edge length from `v` within its star.
fn star_scale(pts: &[[f64; 3]], tets: &[[u32; 4]], star: &[u32], v: u32) -> f64 {
    let p0 = pts[v as usize];
    let (mut lsum, mut lcount) = (0.0, 0);
    for &t in star {
        for &u in &tets[t as usize] {
            if u != v {
                lsum += norm(&sub(&pts[u as usize], &p0));
                lcount += 1;
            }
        }
    }
    if lcount == 0 {
        0.0
    } else {
        lsum / lcount as f64
    }
}

/// Derivative-free pattern search for one vertex on a lexicographic objective (`None` = infeasible); a step
/// is taken only when it strictly improves. Returns 1 if the vertex moved.
fn pattern_search(
    pts: &mut [[f64; 3]],
    tets: &[[u32; 4]],
    star: &[u32],
    v: u32,
    c: &Constraint<'_>,
    objective: &dyn Fn(&[[f64; 3]], &[f64; 3]) -> Option<(f64, f64)>,
) -> usize {
    let h = star_scale(pts, tets, star, v);
    if h == 0.0 {
        return 0;
    }
    let p0 = pts[v as usize];
    let Some(mut best) = objective(pts, &p0) else {
        return 0;
    };
    let better = |a: (f64, f64), b: (f64, f64)| a.0 > b.0 + 1e-9 || (a.0 >= b.0 && a.1 > b.1 + 1e-9);
    let mut x = p0;
    for scale in [0.2, 0.1, 0.05, 0.025, 0.0125] {
        let step = scale * h;
        for _ in 0..6 {
            let mut cand: Option<((f64, f64), [f64; 3])> = None;
            for d in DIRECTIONS.iter() {
                let y = [x[0] + step * d[0], x[1] + step * d[1], x[2] + step * d[2]];
                if c.boundary && (c.dist_to_input)(&y) > c.max_offset {
                    continue;
                }
                if let Some(f) = objective(pts, &y) {
                    if better(f, best) && cand.is_none_or(|(g, _)| better(f, g)) {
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
        1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat "cap" (apex almost in the base plane) inside a fan of good tets: relocating the apex, free
    /// (interior), makes every tet fat; constrained to stay within 0.01 of the plane z = 0 it can only improve
    /// within that band — and never makes the worst angle worse.
    #[test]
    fn lifts_a_flat_apex() {
        lift_apex_at(0.001);
    }

    /// The flattest slivers (volume far below the 1e-6·h³ floor) are the ones that most need moving: their
    /// current position must count as feasible.
    #[test]
    fn lifts_an_apex_below_the_volume_floor() {
        lift_apex_at(1e-9);
    }

    fn lift_apex_at(height: f64) {
        // Base triangle, a flat apex just above it, and a top vertex closing the star from above.
        let mut pts = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.9, 0.0], [0.5, 0.3, height], [0.5, 0.3, 1.0]];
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
