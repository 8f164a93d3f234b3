//! Exact geometric predicates (Shewchuk's adaptive arithmetic via the `robust` crate), in msml's orientation
//! convention: a tet `(a,b,c,d)` is positive when `(b−a)×(c−a)·(d−a) > 0`.

use robust::{Coord, Coord3D};

#[inline]
fn c3(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// Exact sign-correct orientation: positive when `d` lies on the side of plane `abc` that `(b−a)×(c−a)`
/// points to. The magnitude is only meaningful as a sign.
#[inline]
pub fn orient3d(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> f64 {
    // Shewchuk's orient3d is positive when d is *below* abc (counter-clockwise seen from above): the opposite.
    -robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// Exact in-sphere test for a positively oriented tet `abcd`: positive when `e` lies strictly inside the
/// circumsphere, zero when on it.
#[inline]
pub fn insphere(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3], e: &[f64; 3]) -> f64 {
    // Shewchuk's insphere expects his positive orientation (ours negated), so the sign flips as well.
    -robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e))
}

/// Exact 2-D orientation of the xy projections: positive when `abc` turns counter-clockwise.
#[inline]
pub fn orient2d_xy(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> f64 {
    robust::orient2d(Coord { x: a[0], y: a[1] }, Coord { x: b[0], y: b[1] }, Coord { x: c[0], y: c[1] })
}

/// Side of the projected, directed edge `ab` on which the projected point `p` lies, after the symbolic
/// perturbation `p + (ε, ε²)`: never zero unless `a` and `b` project to the same point. Swapping `a` and `b`
/// flips the sign, so two triangles sharing an edge classify a query point consistently.
#[inline]
pub fn side_perturbed(a: &[f64; 3], b: &[f64; 3], p: &[f64; 3]) -> i32 {
    let o = orient2d_xy(a, b, p);
    if o > 0.0 {
        return 1;
    }
    if o < 0.0 {
        return -1;
    }
    // d orient / d p.x = a.y − b.y; d orient / d p.y = b.x − a.x.
    let dy = a[1] - b[1];
    if dy > 0.0 {
        return 1;
    }
    if dy < 0.0 {
        return -1;
    }
    let dx = b[0] - a[0];
    if dx > 0.0 {
        1
    } else if dx < 0.0 {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conventions() {
        let o = [0.0, 0.0, 0.0];
        let x = [1.0, 0.0, 0.0];
        let y = [0.0, 1.0, 0.0];
        let z = [0.0, 0.0, 1.0];
        assert!(orient3d(&o, &x, &y, &z) > 0.0);
        assert!(orient3d(&o, &y, &x, &z) < 0.0);
        assert!(insphere(&o, &x, &y, &z, &[0.3, 0.3, 0.3]) > 0.0);
        assert!(insphere(&o, &x, &y, &z, &[2.0, 2.0, 2.0]) < 0.0);
        assert_eq!(insphere(&o, &x, &y, &z, &[1.0, 1.0, 0.0]), 0.0);
        assert!(orient2d_xy(&o, &x, &y) > 0.0);
        assert_eq!(side_perturbed(&o, &x, &[0.5, 0.0, 0.0]), -side_perturbed(&x, &o, &[0.5, 0.0, 0.0]));
    }
}
