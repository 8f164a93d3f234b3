//! Valve pictures and time plots built on [`crate::render`].
//!
//! A valve picture shows the deformed leaflets coloured by a nodal scalar (von Mises stress) with a labelled colour
//! bar, and the undeformed valve as a faint grey outline, from a chosen direction. A time plot shows one or more
//! curves in stacked panels with labelled axes.

use nalgebra::Vector3;

use msml_geom::{P3, V3};

use crate::render::{colormap, format_tick, nice_ticks, Camera, Canvas, Rgb, Viewport};

const BG: Rgb = [255, 255, 255];
const INK: Rgb = [30, 30, 30];
const OUTLINE: Rgb = [110, 110, 110];
const LABEL: Rgb = [90, 90, 160];

/// Triangles with their vertex coordinates, for drawing.
#[derive(Debug, Clone, Default)]
pub struct DrawMesh {
    /// Vertex positions \[mm\].
    pub points: Vec<P3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
}

/// The outer faces of a tetrahedral mesh (faces that belong to exactly one tet), oriented outward.
pub use msml_geom::topology::tet_boundary_faces as boundary_faces;

/// A named viewing direction.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// File-name friendly name, e.g. `atrial`.
    pub name: &'static str,
    /// Caption, e.g. `view from the atrium`.
    pub caption: &'static str,
    /// Viewing direction (eye → scene).
    pub direction: V3,
    /// Screen up.
    pub up: V3,
    /// Anatomical direction at the top of the picture (e.g. `anterior`).
    pub top_label: &'static str,
    /// Anatomical direction at the bottom of the picture.
    pub bottom_label: &'static str,
}

/// The two standard views for a valve whose axis points from the ventricle to the atrium: from the atrium (looking
/// along −axis, anterior up) and from the side (looking along the commissural direction).
pub fn standard_views(axis: V3, anterior: V3) -> [View; 2] {
    let a = axis.normalize();
    let mut ant = anterior - a * anterior.dot(&a);
    if ant.norm() < 1e-9 {
        ant = a.cross(&Vector3::x());
    }
    let ant = ant.normalize();
    let side = a.cross(&ant).normalize();
    [
        View {
            name: "atrial",
            caption: "view from the atrium",
            direction: -a,
            up: ant,
            top_label: "anterior",
            bottom_label: "posterior",
        },
        View {
            name: "side",
            caption: "side view",
            direction: side,
            up: a,
            top_label: "atrium",
            bottom_label: "ventricle",
        },
    ]
}

/// What to draw in one valve picture.
pub struct ValvePicture<'a> {
    /// The deformed boundary surface.
    pub deformed: &'a DrawMesh,
    /// One scalar per deformed vertex.
    pub scalars: &'a [f64],
    /// The undeformed boundary surface (drawn as a faint outline).
    pub undeformed: &'a DrawMesh,
    /// Colour range.
    pub range: (f64, f64),
    /// Picture title (first line).
    pub title: String,
    /// Colour-bar label, e.g. `von Mises [kPa]`.
    pub bar_label: String,
}

/// Render a valve picture of `width × height` pixels from `view`.
pub fn render_valve(pic: &ValvePicture<'_>, view: &View, width: usize, height: usize) -> Canvas {
    let mut canvas = Canvas::new(width, height, BG);
    let cam = Camera::looking(view.direction, view.up);
    let proj_d: Vec<Vector3<f64>> = pic.deformed.points.iter().map(|p| cam.project(p.coords)).collect();
    let proj_u: Vec<Vector3<f64>> = pic.undeformed.points.iter().map(|p| cam.project(p.coords)).collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in proj_d.iter().chain(&proj_u) {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let bar_w = 190.0;
    let top = 90.0;
    let margin = 24.0;
    let rect = (margin, top, width as f64 - bar_w - 2.0 * margin, height as f64 - top - margin - 60.0);
    let vp = Viewport::fit(lo, hi, rect);

    // Undeformed silhouette: rasterise into a mask, then draw its border.
    let mut mask = Canvas::new(width, height, BG);
    for t in &pic.undeformed.triangles {
        let v = t.map(|i| vp.to_pixel(proj_u[i as usize]));
        mask.triangle(v, [[0.0; 3]; 3], 1.0);
    }

    let (s0, s1) = pic.range;
    let span = if s1 > s0 { s1 - s0 } else { 1.0 };
    for t in &pic.deformed.triangles {
        let p = t.map(|i| pic.deformed.points[i as usize].coords);
        let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
        let nn = n.norm();
        if nn < 1e-20 {
            continue;
        }
        let shade = 0.45 + 0.55 * (n.dot(&view.direction.normalize()) / nn).abs();
        let v = t.map(|i| vp.to_pixel(proj_d[i as usize]));
        let col = t.map(|i| colormap((pic.scalars.get(i as usize).copied().unwrap_or(s0) - s0) / span));
        canvas.triangle(v, col, shade);
    }
    // Border pixels of the undeformed silhouette, thickened to 2 px so they read at report size; drawn
    // faintly over the deformed valve and solid where the valve has moved away.
    let is_border = |x: usize, y: usize| {
        mask.covered(x, y)
            && (!mask.covered(x - 1, y)
                || !mask.covered(x + 1, y)
                || !mask.covered(x, y - 1)
                || !mask.covered(x, y + 1))
    };
    let mut border = vec![false; width * height];
    for y in 1..height - 1 {
        for x in 1..width - 1 {
            if is_border(x, y) {
                border[y * width + x] = true;
                border[y * width + x + 1] = true;
                border[(y + 1) * width + x] = true;
            }
        }
    }
    for y in 0..height {
        for x in 0..width {
            if border[y * width + x] {
                if canvas.covered(x, y) {
                    canvas.blend(x as i64, y as i64, OUTLINE, 0.45);
                } else {
                    canvas.put(x as i64, y as i64, OUTLINE);
                }
            }
        }
    }

    canvas.text(margin as i64, 14, &pic.title, INK, 2);
    canvas.text(margin as i64, 40, view.caption, INK, 2);
    // Anatomical orientation, centred above and below the drawing area.
    let cx = (rect.0 + rect.2 / 2.0) as i64;
    let lab_top = view.top_label.to_uppercase();
    let lab_bot = view.bottom_label.to_uppercase();
    canvas.text(cx - Canvas::text_width(&lab_top, 2) / 2, 66, &lab_top, LABEL, 2);
    canvas.text(cx - Canvas::text_width(&lab_bot, 2) / 2, height as i64 - 74, &lab_bot, LABEL, 2);
    let legend_y = height as i64 - 30;
    canvas.fill_rect(margin as i64, legend_y + 6, 30, 3, OUTLINE);
    let x = margin as i64 + 38 + canvas.text(margin as i64 + 38, legend_y, "undeformed outline", INK, 2);
    // Scale bar: 10 mm.
    let ten_mm = (10.0 * vp.scale()).round() as i64;
    let sx = x.max(margin as i64 + 330) + 30;
    canvas.fill_rect(sx, legend_y + 5, ten_mm, 5, INK);
    canvas.text(sx + ten_mm + 10, legend_y, "10 mm", INK, 2);

    draw_colour_bar(
        &mut canvas,
        width as i64 - bar_w as i64 + 10,
        top as i64 + 10,
        (height as i64 - 230).max(60),
        pic.range,
        &pic.bar_label,
    );
    canvas
}

fn draw_colour_bar(c: &mut Canvas, x: i64, y: i64, h: i64, range: (f64, f64), label: &str) {
    let w = 28;
    for row in 0..h {
        let t = 1.0 - row as f64 / (h - 1).max(1) as f64;
        let col = colormap(t);
        c.fill_rect(x, y + row, w, 1, [col[0] as u8, col[1] as u8, col[2] as u8]);
    }
    c.line(x as f64, y as f64, (x + w) as f64, y as f64, INK, 1);
    c.line(x as f64, (y + h) as f64, (x + w) as f64, (y + h) as f64, INK, 1);
    c.line(x as f64, y as f64, x as f64, (y + h) as f64, INK, 1);
    c.line((x + w) as f64, y as f64, (x + w) as f64, (y + h) as f64, INK, 1);
    let (lo, hi) = range;
    if hi > lo {
        for t in nice_ticks(lo, hi, 6) {
            let yy = y + ((1.0 - (t - lo) / (hi - lo)) * (h - 1) as f64).round() as i64;
            c.line((x + w) as f64, yy as f64, (x + w + 6) as f64, yy as f64, INK, 1);
            c.text(x + w + 10, yy - 8, &format_tick(t), INK, 2);
        }
    }
    // Label lines (split at `|`) under the bar.
    // The first two lines large (quantity, unit), further notes small.
    let mut yy = y + h + 16;
    for (i, part) in label.split('|').enumerate() {
        let scale = if i < 2 { 2 } else { 1 };
        c.text(x - 4, yy, part.trim(), INK, scale);
        yy += 10 * scale + 2;
    }
}

/// One curve of a time plot.
pub struct Curve<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Colour.
    pub colour: Rgb,
    /// (x, y) samples.
    pub points: &'a [(f64, f64)],
}

/// One panel of a time plot.
pub struct Panel<'a> {
    /// Y-axis label with units.
    pub y_label: &'a str,
    /// Curves.
    pub curves: Vec<Curve<'a>>,
}

/// Stacked panels sharing the x axis (`x_label` with units).
pub fn plot_panels(title: &str, x_label: &str, panels: &[Panel<'_>], width: usize, height: usize) -> Canvas {
    let mut c = Canvas::new(width, height, BG);
    c.text(20, 12, title, INK, 2);
    let n = panels.len().max(1) as i64;
    let (left, right, top, bottom) = (110i64, 30i64, 56i64, 56i64);
    let ph = (height as i64 - top - bottom) / n;
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in panels {
        for cv in &p.curves {
            for &(x, _) in cv.points {
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
        }
    }
    if !(x1 > x0) {
        x1 = x0 + 1.0;
    }
    for (k, p) in panels.iter().enumerate() {
        let py = top + k as i64 * ph + 16;
        let h = ph - 56;
        let w = width as i64 - left - right;
        let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
        for cv in &p.curves {
            for &(_, y) in cv.points {
                if y.is_finite() {
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if !y0.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        y0 = y0.min(0.0);
        if !(y1 > y0) {
            y1 = y0 + 1.0;
        }
        y1 += 0.05 * (y1 - y0);
        let tx = |x: f64| left as f64 + (x - x0) / (x1 - x0) * w as f64;
        let ty = |y: f64| (py + h) as f64 - (y - y0) / (y1 - y0) * h as f64;
        for t in nice_ticks(y0, y1, 5) {
            let yy = ty(t);
            c.line(left as f64, yy, (left + w) as f64, yy, [225, 225, 225], 1);
            let s = format_tick(t);
            c.text(left - 8 - Canvas::text_width(&s, 2), yy as i64 - 8, &s, INK, 2);
        }
        for t in nice_ticks(x0, x1, 8) {
            let xx = tx(t);
            c.line(xx, (py + h) as f64, xx, (py + h + 5) as f64, INK, 1);
            let s = format_tick(t);
            c.text(xx as i64 - Canvas::text_width(&s, 2) / 2, py + h + 9, &s, INK, 2);
        }
        c.line(left as f64, py as f64, left as f64, (py + h) as f64, INK, 1);
        c.line(left as f64, (py + h) as f64, (left + w) as f64, (py + h) as f64, INK, 1);
        c.text(left + 6, py - 6, p.y_label, INK, 2);
        let mut lx = left + w - 10;
        for cv in p.curves.iter().rev() {
            lx -= Canvas::text_width(cv.label, 2) + 36;
            c.fill_rect(lx, py + 1, 24, 4, cv.colour);
            c.text(lx + 30, py - 6, cv.label, INK, 2);
        }
        for cv in &p.curves {
            for win in cv.points.windows(2) {
                let (a, b) = (win[0], win[1]);
                if a.1.is_finite() && b.1.is_finite() {
                    c.line(tx(a.0), ty(a.1), tx(b.0), ty(b.1), cv.colour, 2);
                }
            }
            if cv.points.len() == 1 {
                let (x, y) = cv.points[0];
                c.fill_rect(tx(x) as i64 - 2, ty(y) as i64 - 2, 5, 5, cv.colour);
            }
        }
    }
    let s = x_label;
    c.text(left + (width as i64 - left - right) / 2 - Canvas::text_width(s, 2) / 2, height as i64 - 22, s, INK, 2);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_tet() -> Vec<[u32; 4]> {
        vec![[0, 1, 2, 3]]
    }

    #[test]
    fn boundary_of_one_tet_is_four_outward_faces() {
        let pts = [V3::new(0.0, 0.0, 0.0), V3::x(), V3::y(), V3::z()];
        let faces = boundary_faces(&unit_tet());
        assert_eq!(faces.len(), 4);
        let centroid = (pts[0] + pts[1] + pts[2] + pts[3]) / 4.0;
        for f in faces {
            let p = f.map(|i| pts[i as usize]);
            let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
            assert!(n.dot(&(p[0] - centroid)) > 0.0, "face {f:?} points inward");
        }
        // Two tets sharing a face: 6 boundary faces.
        assert_eq!(boundary_faces(&[[0, 1, 2, 3], [1, 2, 3, 4]]).len(), 6);
    }

    #[test]
    fn valve_picture_has_colour_and_outline() {
        let mesh = DrawMesh {
            points: vec![
                P3::new(0.0, 0.0, 0.0),
                P3::new(10.0, 0.0, 0.0),
                P3::new(0.0, 10.0, 0.0),
                P3::new(10.0, 10.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
        };
        let moved =
            DrawMesh { points: mesh.points.iter().map(|p| p + V3::new(2.0, 0.0, 0.0)).collect(), ..mesh.clone() };
        let scalars = [0.0, 50.0, 50.0, 100.0];
        let pic = ValvePicture {
            deformed: &moved,
            scalars: &scalars,
            undeformed: &mesh,
            range: (0.0, 100.0),
            title: "test".into(),
            bar_label: "von Mises [kPa]".into(),
        };
        let views = standard_views(V3::z(), V3::y());
        let c = render_valve(&pic, &views[0], 400, 300);
        let red = c.pixels.iter().filter(|p| p[0] > 150 && p[1] < 120 && p[2] < 120).count();
        let blue = c.pixels.iter().filter(|p| p[2] > 120 && p[0] < 90).count();
        let grey = c.pixels.iter().filter(|p| **p == OUTLINE).count();
        assert!(red > 50 && blue > 50 && grey > 20, "red {red} blue {blue} grey {grey}");
    }

    #[test]
    fn plot_draws_curves() {
        let pts: Vec<(f64, f64)> = (0..20).map(|i| (i as f64 * 0.25, (i as f64).sqrt())).collect();
        let c = plot_panels(
            "t",
            "time [s]",
            &[Panel {
                y_label: "area [mm2]",
                curves: vec![Curve { label: "coaptation", colour: [200, 0, 0], points: &pts }],
            }],
            600,
            300,
        );
        assert!(c.pixels.iter().filter(|p| **p == [200, 0, 0]).count() > 100);
    }
}
