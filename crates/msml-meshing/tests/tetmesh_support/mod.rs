//! Closed analytic test surfaces for the tet mesher tests, with their exact volumes and areas.
#![allow(dead_code)]

use std::f64::consts::PI;

use msml_geom::{TriSurface, P3};

/// A closed surface and the exact volume/area of the shape it approximates.
pub struct Shape {
    pub surface: TriSurface,
    pub exact_volume: f64,
    pub exact_area: f64,
}

fn surface(points: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> TriSurface {
    TriSurface {
        points: points.into_iter().map(|p| P3::new(p[0], p[1], p[2])).collect(),
        triangles,
        ..Default::default()
    }
}

/// Icosphere of radius `r` centred at `c`, `levels` midpoint subdivisions.
pub fn sphere(r: f64, c: [f64; 3], levels: usize) -> Shape {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::BTreeMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut midpoint = |a: u32, b: u32, pts: &mut Vec<[f64; 3]>| -> u32 {
            let k = (a.min(b), a.max(b));
            *mid.entry(k).or_insert_with(|| {
                let p = [0, 1, 2].map(|i| (pts[a as usize][i] + pts[b as usize][i]) / 2.0);
                pts.push(p);
                (pts.len() - 1) as u32
            })
        };
        for t in &tris {
            let ab = midpoint(t[0], t[1], &mut pts);
            let bc = midpoint(t[1], t[2], &mut pts);
            let ca = midpoint(t[2], t[0], &mut pts);
            next.extend_from_slice(&[[t[0], ab, ca], [t[1], bc, ab], [t[2], ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    let pts = pts
        .into_iter()
        .map(|p| {
            let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            [c[0] + r * p[0] / l, c[1] + r * p[1] / l, c[2] + r * p[2] / l]
        })
        .collect();
    Shape { surface: surface(pts, tris), exact_volume: 4.0 / 3.0 * PI * r.powi(3), exact_area: 4.0 * PI * r * r }
}

/// Torus with tube centre radius `big_r` and tube radius `r` around the z axis, `nu × nv` quads.
pub fn torus(big_r: f64, r: f64, nu: usize, nv: usize) -> Shape {
    let mut pts = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = 2.0 * PI * i as f64 / nu as f64;
        for j in 0..nv {
            let v = 2.0 * PI * j as f64 / nv as f64;
            let rho = big_r + r * v.cos();
            pts.push([rho * u.cos(), rho * u.sin(), r * v.sin()]);
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut tris = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            // (u, v) → outward normal ∝ ∂v × ∂u; order the quad so that it turns counter-clockwise outside.
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    Shape {
        surface: surface(pts, tris),
        exact_volume: 2.0 * PI * PI * big_r * r * r,
        exact_area: 4.0 * PI * PI * big_r * r,
    }
}

/// A spherical-cap shell: outer radius `r_out`, thickness `t`, polar half-angle `alpha` (radians), closed by a
/// conical rim. `n_theta` rings per cap, `n_phi` vertices per ring, `n_rim` segments across the rim.
pub fn cap_shell(r_out: f64, t: f64, alpha: f64, n_theta: usize, n_phi: usize, n_rim: usize) -> Shape {
    let r_in = r_out - t;
    let mut pts: Vec<[f64; 3]> = Vec::new();
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let sph = |r: f64, th: f64, ph: f64| [r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos()];
    // ring index helpers: rings[k] = first vertex id of ring k (n_phi vertices each).
    let cap = |r: f64, pts: &mut Vec<[f64; 3]>, tris: &mut Vec<[u32; 3]>, outward_up: bool| -> u32 {
        let pole = pts.len() as u32;
        pts.push([0.0, 0.0, r]);
        let mut first = Vec::new();
        for k in 1..=n_theta {
            first.push(pts.len() as u32);
            let th = alpha * k as f64 / n_theta as f64;
            for j in 0..n_phi {
                // Stagger alternate rings to keep triangles well shaped.
                let ph = 2.0 * PI * (j as f64 + 0.5 * (k % 2) as f64) / n_phi as f64;
                pts.push(sph(r, th, ph));
            }
        }
        let push = |tri: [u32; 3], tris: &mut Vec<[u32; 3]>| {
            if outward_up {
                tris.push(tri)
            } else {
                tris.push([tri[0], tri[2], tri[1]])
            }
        };
        let np = n_phi as u32;
        for j in 0..np {
            push([pole, first[0] + j, first[0] + (j + 1) % np], tris);
        }
        for k in 0..n_theta - 1 {
            let a = first[k];
            let b = first[k + 1];
            for j in 0..np {
                let j1 = (j + 1) % np;
                if (k + 1) % 2 == 1 {
                    // ring k even-staggered (offset 0.5 on odd k+1): outer ring vertex j sits between j and j+1.
                    push([a + j, b + j, a + j1], tris);
                    push([a + j1, b + j, b + j1], tris);
                } else {
                    push([a + j, b + j1, a + j1], tris);
                    push([a + j, b + j, b + j1], tris);
                }
            }
        }
        *first.last().unwrap()
    };
    let outer_last = cap(r_out, &mut pts, &mut tris, true);
    let inner_last = cap(r_in, &mut pts, &mut tris, false);
    // Rim: rings interpolated between the outer and inner last rings (same angles: same stagger parity).
    let np = n_phi as u32;
    let mut rings = vec![outer_last];
    for s in 1..n_rim {
        let f = s as f64 / n_rim as f64;
        let first = pts.len() as u32;
        for j in 0..np {
            let a = pts[(outer_last + j) as usize];
            let b = pts[(inner_last + j) as usize];
            pts.push([0, 1, 2].map(|k| a[k] + f * (b[k] - a[k])));
        }
        rings.push(first);
    }
    rings.push(inner_last);
    for w in rings.windows(2) {
        for j in 0..np {
            let j1 = (j + 1) % np;
            let (a, b) = (w[0], w[1]);
            tris.push([a + j, b + j, b + j1]);
            tris.push([a + j, b + j1, a + j1]);
        }
    }
    let h = 1.0 - alpha.cos();
    let exact_volume = 2.0 * PI / 3.0 * (r_out.powi(3) - r_in.powi(3)) * h;
    let exact_area = 2.0 * PI * (r_out * r_out + r_in * r_in) * h + PI * (r_out + r_in) * alpha.sin() * t;
    Shape { surface: surface(pts, tris), exact_volume, exact_area }
}

/// Independent checks of a tet mesh: every tet positive, boundary a closed oriented 2-manifold (each boundary
/// edge in exactly two boundary facets, once per direction), and the mesh volume / boundary area.
pub struct MeshFacts {
    pub volume: f64,
    pub area: f64,
    pub min_signed_volume: f64,
    pub boundary_faces: usize,
    pub closed_oriented: bool,
}

pub fn mesh_facts(m: &msml_geom::TetMesh) -> MeshFacts {
    use std::collections::BTreeMap;
    let p = |i: u32| m.points[i as usize].coords;
    let mut volume = 0.0;
    let mut min_signed_volume = f64::INFINITY;
    let mut faces: BTreeMap<[u32; 3], (u32, [u32; 3])> = BTreeMap::new();
    for t in &m.tets {
        let v = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0]))).dot(&(p(t[3]) - p(t[0]))) / 6.0;
        volume += v;
        min_signed_volume = min_signed_volume.min(v);
        // Outward faces of a positive tet.
        for f in [[t[1], t[2], t[3]], [t[0], t[3], t[2]], [t[0], t[1], t[3]], [t[0], t[2], t[1]]] {
            let mut k = f;
            k.sort_unstable();
            let e = faces.entry(k).or_insert((0, f));
            e.0 += 1;
        }
    }
    let boundary: Vec<[u32; 3]> = faces.values().filter(|(c, _)| *c == 1).map(|(_, f)| *f).collect();
    let interior_ok = faces.values().all(|(c, _)| *c <= 2);
    let mut directed: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    let mut area = 0.0;
    for f in &boundary {
        area += (p(f[1]) - p(f[0])).cross(&(p(f[2]) - p(f[0]))).norm() / 2.0;
        for k in 0..3 {
            *directed.entry((f[k], f[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    let edges_ok = directed.iter().all(|(&(a, b), &c)| c == 1 && directed.get(&(b, a)) == Some(&1));
    // Vertex links: the boundary facets around each vertex form a single fan.
    let mut around: BTreeMap<u32, Vec<(u32, u32)>> = BTreeMap::new();
    for f in &boundary {
        for k in 0..3 {
            around.entry(f[k]).or_default().push((f[(k + 1) % 3], f[(k + 2) % 3]));
        }
    }
    let fans_ok = around.values().all(|link| {
        let next: BTreeMap<u32, u32> = link.iter().copied().collect();
        let start = link[0].0;
        let mut cur = start;
        let mut n = 0;
        loop {
            match next.get(&cur) {
                Some(&x) => cur = x,
                None => return false,
            }
            n += 1;
            if cur == start || n > link.len() {
                break;
            }
        }
        n == link.len()
    });
    MeshFacts {
        volume,
        area,
        min_signed_volume,
        boundary_faces: boundary.len(),
        closed_oriented: interior_ok && edges_ok && fans_ok,
    }
}
