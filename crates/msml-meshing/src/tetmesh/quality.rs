//! Tet quality measures: dihedral angles, radius–edge ratio, volume.

use super::surface::{cross, dot, norm, sub};

/// Signed volume of tet `abcd` (positive for msml's orientation).
#[inline]
pub fn tet_volume(p: &[[f64; 3]; 4]) -> f64 {
    dot(&cross(&sub(&p[1], &p[0]), &sub(&p[2], &p[0])), &sub(&p[3], &p[0])) / 6.0
}

/// The six dihedral angles of a tet in radians (edge order 01, 02, 03, 12, 13, 23).
pub fn dihedral_angles(p: &[[f64; 3]; 4]) -> [f64; 6] {
    // Outward normals of the faces opposite each vertex.
    let faces = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let mut n = [[0.0; 3]; 4];
    for k in 0..4 {
        let f = faces[k];
        let v = cross(&sub(&p[f[1]], &p[f[0]]), &sub(&p[f[2]], &p[f[0]]));
        let l = norm(&v);
        n[k] = if l > 0.0 { v.map(|x| x / l) } else { v };
    }
    // The edge (i, j) is shared by the faces opposite the other two vertices (k, l).
    let pairs = [(2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1)];
    pairs.map(|(k, l)| std::f64::consts::PI - dot(&n[k], &n[l]).clamp(-1.0, 1.0).acos())
}

/// Smallest dihedral angle in degrees.
pub fn min_dihedral_deg(p: &[[f64; 3]; 4]) -> f64 {
    dihedral_angles(p).iter().fold(f64::INFINITY, |a, &b| a.min(b)).to_degrees()
}

/// Circumradius divided by the shortest edge (√6/4 ≈ 0.612 for the regular tet).
pub fn radius_edge_ratio(p: &[[f64; 3]; 4]) -> f64 {
    let a = sub(&p[1], &p[0]);
    let b = sub(&p[2], &p[0]);
    let c = sub(&p[3], &p[0]);
    let det = 2.0 * dot(&a, &cross(&b, &c));
    let num = {
        let t1 = cross(&b, &c).map(|x| x * dot(&a, &a));
        let t2 = cross(&c, &a).map(|x| x * dot(&b, &b));
        let t3 = cross(&a, &b).map(|x| x * dot(&c, &c));
        [t1[0] + t2[0] + t3[0], t1[1] + t2[1] + t3[1], t1[2] + t2[2] + t3[2]]
    };
    let r = norm(&num) / det.abs();
    let mut lmin = f64::INFINITY;
    for i in 0..4 {
        for j in i + 1..4 {
            lmin = lmin.min(norm(&sub(&p[i], &p[j])));
        }
    }
    r / lmin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_tet() {
        let p = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
        let p = if tet_volume(&p) < 0.0 { [p[1], p[0], p[2], p[3]] } else { p };
        for a in dihedral_angles(&p) {
            assert!((a.to_degrees() - 70.528_779).abs() < 1e-5);
        }
        assert!((radius_edge_ratio(&p) - 6f64.sqrt() / 4.0).abs() < 1e-12);
        assert!((tet_volume(&p) - 8.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn right_corner_tet() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let d = dihedral_angles(&p).map(|a| a.to_degrees());
        // Edges at the corner are right angles; the others are acos(1/√3) = 54.7356°.
        for k in 0..3 {
            assert!((d[k] - 90.0).abs() < 1e-9);
        }
        for k in 3..6 {
            assert!((d[k] - 54.735_610).abs() < 1e-5);
        }
    }
}
