//! Verification 1 (3-D patch test, irregular interior nodes) and rigid translation.

mod common;
use msml_fem::*;
use std::collections::BTreeMap;

/// The 7-hexahedron patch of the unit cube with the 8 irregular interior nodes of the standard test;
/// every hex is split into 24 tets around its centre and its face centres (conforming).
fn patch_mesh() -> (Vec<[f64; 3]>, Vec<[usize; 4]>) {
    let inner = [
        [0.249, 0.342, 0.192],
        [0.826, 0.288, 0.288],
        [0.850, 0.649, 0.263],
        [0.273, 0.750, 0.230],
        [0.320, 0.186, 0.643],
        [0.677, 0.305, 0.683],
        [0.788, 0.693, 0.644],
        [0.165, 0.745, 0.702],
    ];
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    // Cube corners C(i,j,k) = index i + 2j + 4k; inner nodes I(i,j,k) = 8 + position in `inner`.
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..2 {
                nodes.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    nodes.extend_from_slice(&inner);
    let c = |i: usize, j: usize, k: usize| i + 2 * j + 4 * k;
    let inner_idx = |i: usize, j: usize, k: usize| {
        8 + match (i, j, k) {
            (0, 0, 0) => 0,
            (1, 0, 0) => 1,
            (1, 1, 0) => 2,
            (0, 1, 0) => 3,
            (0, 0, 1) => 4,
            (1, 0, 1) => 5,
            (1, 1, 1) => 6,
            _ => 7,
        }
    };
    // Hexes as local (i,j,k) → global maps.
    let mut hexes: Vec<[usize; 8]> = Vec::new();
    let hex = |f: &dyn Fn(usize, usize, usize) -> usize| {
        let mut h = [0; 8];
        for k in 0..2 {
            for j in 0..2 {
                for i in 0..2 {
                    h[i + 2 * j + 4 * k] = f(i, j, k);
                }
            }
        }
        h
    };
    hexes.push(hex(&|i, j, k| inner_idx(i, j, k)));
    for axis in 0..3 {
        for side in 0..2 {
            hexes.push(hex(&|i, j, k| {
                let l = [i, j, k];
                let mut g = l;
                // Along `axis`, local 0/1 runs from the cube face (side 0) or inner face (side 1).
                let on_cube = if side == 0 { l[axis] == 0 } else { l[axis] == 1 };
                g[axis] = side;
                if on_cube {
                    c(g[0], g[1], g[2])
                } else {
                    inner_idx(g[0], g[1], g[2])
                }
            }));
        }
    }
    let faces: [[usize; 4]; 6] = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
    let mut face_centre: BTreeMap<[usize; 4], usize> = BTreeMap::new();
    let mut tets = Vec::new();
    for h in &hexes {
        let centre = nodes.len();
        let mut cx = [0.0; 3];
        for &v in h {
            for k in 0..3 {
                cx[k] += nodes[v][k] / 8.0;
            }
        }
        nodes.push(cx);
        for f in faces {
            let fv = f.map(|l| h[l]);
            let mut key = fv;
            key.sort_unstable();
            let fc = *face_centre.entry(key).or_insert_with(|| {
                let mut p = [0.0; 3];
                for &v in &fv {
                    for k in 0..3 {
                        p[k] += nodes[v][k] / 4.0;
                    }
                }
                nodes.push(p);
                nodes.len() - 1
            });
            for e in 0..4 {
                tets.push([fv[e], fv[(e + 1) % 4], fc, centre]);
            }
        }
    }
    (nodes, tets)
}

fn exact(p: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = p;
    [1e-3 * (2.0 * x + y + z) / 2.0, 1e-3 * (x + 2.0 * y + z) / 2.0, 1e-3 * (x + y + 2.0 * z) / 2.0]
}

fn on_cube_boundary(p: [f64; 3]) -> bool {
    p.iter().any(|c| c.abs() < 1e-12 || (c - 1.0).abs() < 1e-12)
}

fn patch_case(order: ElementOrder) {
    let (nodes, tets) = patch_mesh();
    let mut mesh = FemMesh::new_p1(&nodes, &tets, &[]).expect("patch mesh");
    assert!((mesh.volume() - 1.0).abs() < 1e-12, "patch mesh volume {}", mesh.volume());
    if order == ElementOrder::P2 {
        mesh = mesh.elevate_p2();
    }
    let material = Material { lambda: 4e5, mu: 4e5, density: 1.0 };
    let mut problem = Problem::new(mesh, material);
    let mut interior = Vec::new();
    for (i, p) in problem.mesh.nodes().iter().enumerate() {
        if on_cube_boundary(*p) {
            problem.constraints.push(NodeConstraint::fixed_value(i, exact(*p)));
        } else {
            interior.push(i);
        }
    }
    let u = common::run_static(&problem);
    let mut max_rel: f64 = 0.0;
    for &i in &interior {
        let e = exact(problem.mesh.nodes()[i]);
        let n = (e[0].powi(2) + e[1].powi(2) + e[2].powi(2)).sqrt();
        let d = ((u[i][0] - e[0]).powi(2) + (u[i][1] - e[1]).powi(2) + (u[i][2] - e[2]).powi(2)).sqrt();
        max_rel = max_rel.max(d / n);
    }
    println!("{order:?} patch: {} interior nodes, max rel error {max_rel:e}", interior.len());
    assert!(max_rel <= 1e-10, "{order:?}: interior displacement error {max_rel:e}");
    let flat: Vec<f64> = u.iter().flatten().copied().collect();
    let stress = centroid_stress(&problem.mesh, &problem.material, &flat);
    let want = [2000.0, 2000.0, 2000.0, 400.0, 400.0, 400.0];
    let mut max_s: f64 = 0.0;
    for s in &stress {
        for k in 0..6 {
            max_s = max_s.max((s[k] - want[k]).abs() / 2000.0);
        }
    }
    println!("{order:?} patch: max rel stress error {max_s:e}");
    assert!(max_s <= 1e-8, "{order:?}: stress error {max_s:e}");
}

#[test]
fn patch_test_p1_exact() {
    patch_case(ElementOrder::P1);
}

#[test]
fn patch_test_p2_exact() {
    patch_case(ElementOrder::P2);
}

#[test]
fn rigid_translation_has_zero_strain_energy() {
    for order in [ElementOrder::P1, ElementOrder::P2] {
        let g = generate::box_mesh([3, 3, 3], [1.0, 2.0, 1.5]);
        let mut mesh = FemMesh::new_p1(&g.nodes, &g.tets, &[]).unwrap();
        if order == ElementOrder::P2 {
            mesh = mesh.elevate_p2();
        }
        let material = Material::from_young_poisson(2350.0, 0.488, 1.04e-6);
        let mut problem = Problem::new(mesh, material);
        let d = [1.5, -2.0, 3.25];
        for (i, p) in problem.mesh.nodes().iter().enumerate() {
            let on = p[0].abs() < 1e-12
                || (p[0] - 1.0).abs() < 1e-12
                || p[1].abs() < 1e-12
                || (p[1] - 2.0).abs() < 1e-12
                || p[2].abs() < 1e-12
                || (p[2] - 1.5).abs() < 1e-12;
            if on {
                problem.constraints.push(NodeConstraint::fixed_value(i, d));
            }
        }
        let u = common::run_static(&problem);
        let flat: Vec<f64> = u.iter().flatten().copied().collect();
        for ui in &u {
            for k in 0..3 {
                assert!((ui[k] - d[k]).abs() < 1e-10, "{order:?}: node displacement {ui:?}");
            }
        }
        let sys = assemble(&problem.mesh, &problem.material, false);
        let energy = strain_energy(&sys.stiffness, &flat);
        let scale = problem.material.young() * problem.mesh.volume() * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        println!("{order:?} rigid translation: strain energy {energy:e} (scale {scale:e})");
        assert!(energy.abs() <= 1e-12 * scale);
        let stress = centroid_stress(&problem.mesh, &problem.material, &flat);
        let smax = stress.iter().flatten().fold(0.0f64, |m, s| m.max(s.abs()));
        assert!(smax <= 1e-8 * problem.material.young(), "{order:?}: stress {smax:e}");
    }
}
