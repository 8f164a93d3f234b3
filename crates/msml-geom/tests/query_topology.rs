//! Topology, measures, tet quality and validation on crafted meshes.

mod query_support;

use msml_geom::topology::*;
use msml_geom::validate::{validate_surface, validate_tet_mesh, Entity, Severity};
use msml_geom::{TetMesh, TriSurface, P3};
use query_support::{icosphere, kuhn_cube, random_cube, Rng};

#[test]
fn edge_map_counts_on_closed_and_open_surfaces() {
    let s = icosphere(2); // V − E + F = 2 with F = 320
    let em = EdgeMap::new(&s.triangles);
    assert_eq!(em.len(), 480);
    assert!(em.boundary_edges().is_empty());
    assert!(em.non_manifold_edges().is_empty());
    let e = em.find(s.triangles[0][1], s.triangles[0][0]).unwrap();
    assert_eq!(em.triangles_of(e).len(), 2);
    let mut open = s.clone();
    open.triangles.remove(0);
    let em = EdgeMap::new(&open.triangles);
    assert_eq!(em.boundary_edges().len(), 3);
}

#[test]
fn area_volume_and_edges_of_random_cube() {
    let mut rng = Rng(21);
    let s = random_cube(5, &mut rng);
    assert!((surface_area(&s) - 24.0).abs() < 1e-12);
    assert!((surface_signed_volume(&s) - 8.0).abs() < 1e-12);
    assert!((enclosed_volume(&s) - 8.0).abs() < 1e-12);
    let st = edge_length_stats(&s).unwrap();
    assert_eq!(st.count, 3 * s.triangles.len() / 2);
    assert!(st.min > 0.0 && st.max < 2.0 * 2f64.sqrt() && st.mean > st.min);
}

#[test]
fn components_by_edges_vs_vertices() {
    // Two triangles sharing only a vertex: one vertex-component, two edge-components.
    let tris = [[0, 1, 2], [2, 3, 4], [5, 6, 7]];
    assert_eq!(components_by_edges(&tris), (vec![0, 1, 2], 3));
    assert_eq!(components_by_vertices(&tris, 8), (vec![0, 0, 1], 2));
}

#[test]
fn weld_merges_duplicates_deterministically() {
    let s = icosphere(2);
    // Unweld: every triangle gets its own three points.
    let mut soup = TriSurface::default();
    for t in &s.triangles {
        let b = soup.points.len() as u32;
        soup.points.extend(t.iter().map(|&v| s.points[v as usize] + msml_geom::V3::new(1e-9, 0.0, 0.0)));
        soup.triangles.push([b, b + 1, b + 2]);
    }
    assert_eq!(components_by_edges(&soup.triangles).1, s.triangles.len());
    let (welded, w) = weld_surface(&soup, 1e-6).unwrap();
    assert_eq!(w.num_new(), s.points.len());
    assert_eq!(welded.points.len(), s.points.len());
    assert!(EdgeMap::new(&welded.triangles).boundary_edges().is_empty());
    assert_eq!(components_by_edges(&welded.triangles).1, 1);
    // Representatives are the lowest old indices, numbered in order.
    assert!(w.new_to_old.windows(2).all(|p| p[0] < p[1]));
    assert_eq!(w.old_to_new[0], 0);
    assert_eq!(weld_vertices(&soup.points, 1e-6).unwrap(), w);
    // The tolerance is inclusive: 0 still merges exact duplicates …
    assert_eq!(weld_vertices(&soup.points, 0.0).unwrap().num_new(), s.points.len());
    // … and a tolerance below the point spacing merges nothing else.
    let mut jitter = soup.points.clone();
    for (i, p) in jitter.iter_mut().enumerate() {
        p.x += 1e-7 * i as f64;
    }
    assert_eq!(weld_vertices(&jitter, 1e-8).unwrap().num_new(), jitter.len());
    assert_eq!(weld_vertices(&jitter, 1e-3).unwrap().num_new(), s.points.len());
}

#[test]
fn tet_boundary_of_kuhn_cube() {
    let m = kuhn_cube();
    let b = tet_boundary(&m);
    assert_eq!(b.surface.triangles.len(), 12);
    assert_eq!(b.tet_vertex, (0..8).collect::<Vec<u32>>());
    assert!((surface_signed_volume(&b.surface) - 1.0).abs() < 1e-12);
    assert!((surface_area(&b.surface) - 6.0).abs() < 1e-12);
    let em = EdgeMap::new(&b.surface.triangles);
    assert!(em.boundary_edges().is_empty() && em.non_manifold_edges().is_empty());
    let rep = validate_surface(&b.surface);
    assert!(rep.is_ok() && rep.findings.is_empty(), "{rep}");
    for (t, &tet) in b.face_tet.iter().enumerate() {
        let tv = m.tets[tet as usize];
        assert!(b.surface.triangles[t].iter().all(|&v| tv.contains(&b.tet_vertex[v as usize])));
    }
    // Inverting one tet does not change the outward orientation of the boundary.
    let mut inv = m.clone();
    inv.tets[2].swap(0, 1);
    let bi = tet_boundary(&inv);
    assert!((surface_signed_volume(&bi.surface) - 1.0).abs() < 1e-12);
    // Dropping the points of an unused node compacts the map.
    let mut m2 = m.clone();
    m2.points.push(P3::new(5.0, 5.0, 5.0));
    let tv: Vec<u32> = tet_boundary(&m2).tet_vertex;
    assert_eq!(tv.len(), 8);
}

#[test]
fn tet_boundary_faces_agree_with_tet_boundary() {
    let m = kuhn_cube();
    let faces = tet_boundary_faces(&m.tets);
    assert_eq!(faces.len(), 12);
    let keys: Vec<[u32; 3]> = faces
        .iter()
        .map(|f| {
            let mut k = *f;
            k.sort_unstable();
            k
        })
        .collect();
    assert!(keys.windows(2).all(|w| w[0] < w[1]), "sorted by key, no duplicates");
    // Same faces, same orientation as the compacted extraction (the Kuhn cube's nodes are all used, in order).
    let b = tet_boundary(&m);
    let rotations = |f: [u32; 3]| [f, [f[1], f[2], f[0]], [f[2], f[0], f[1]]];
    for t in &b.surface.triangles {
        let t = t.map(|v| b.tet_vertex[v as usize]);
        assert!(faces.iter().any(|f| rotations(*f).contains(&t)), "{t:?} missing or reversed");
    }
    let s = TriSurface { points: m.points.clone(), triangles: faces, ..Default::default() };
    assert!((surface_signed_volume(&s) - 1.0).abs() < 1e-12, "outward");
    assert!(tet_boundary_faces(&[]).is_empty());
}

#[test]
fn tet_quality_regular_and_sliver() {
    let reg = [P3::new(1.0, 1.0, 1.0), P3::new(1.0, -1.0, -1.0), P3::new(-1.0, 1.0, -1.0), P3::new(-1.0, -1.0, 1.0)];
    let q = tet_quality(&reg);
    let dihedral = (1.0f64 / 3.0).acos().to_degrees();
    assert!((q.min_dihedral_deg - dihedral).abs() < 1e-9 && (q.max_dihedral_deg - dihedral).abs() < 1e-9);
    assert!((q.radius_edge_ratio - 6f64.sqrt() / 4.0).abs() < 1e-12);
    assert!((q.volume.abs() - 8.0 / 3.0).abs() < 1e-12);
    // Corner tet of the unit cube: right dihedral angles at the corner, volume 1/6.
    let c = [P3::origin(), P3::new(1.0, 0.0, 0.0), P3::new(0.0, 1.0, 0.0), P3::new(0.0, 0.0, 1.0)];
    let q = tet_quality(&c);
    assert!((q.volume - 1.0 / 6.0).abs() < 1e-15);
    assert!((q.max_dihedral_deg - 90.0).abs() < 1e-9);
    assert!((q.min_dihedral_deg - (1.0f64 / 3f64.sqrt()).acos().to_degrees()).abs() < 1e-9);
    // A sliver: four nearly coplanar points.
    let s = [P3::new(0.0, 0.0, 0.0), P3::new(1.0, 0.0, 0.0), P3::new(0.0, 1.0, 0.0), P3::new(1.0, 1.0, 1e-4)];
    let q = tet_quality(&s);
    assert!(q.min_dihedral_deg < 0.1 && q.max_dihedral_deg > 179.9, "{q:?}");
    let all = tet_mesh_quality(&kuhn_cube());
    assert_eq!(all.len(), 6);
    assert!(all.iter().all(|q| (q.volume - 1.0 / 6.0).abs() < 1e-15));
}

#[test]
fn validation_finds_each_surface_defect() {
    let good = icosphere(1);
    let r = validate_surface(&good);
    assert!(r.is_ok() && r.findings.is_empty(), "{r}");
    assert_eq!((r.stats.boundary, r.stats.non_manifold, r.stats.components), (0, 0, 1));

    let mut s = good.clone();
    s.points[3].x = f64::NAN;
    s.points[5].z = f64::INFINITY;
    let r = validate_surface(&s);
    assert_eq!(r.count("G101"), 2);
    assert_eq!(r.with_code("G101").next().unwrap().entity, Entity::Point(3));

    let mut s = good.clone();
    s.triangles[7] = [0, 1, 999];
    let r = validate_surface(&s);
    assert_eq!(r.count("G102"), 1);
    assert_eq!(r.with_code("G102").next().unwrap().entity, Entity::Triangle(7));
    assert!(r.count("G107") > 0, "removing the triangle from topology opens the surface");
    assert!(!r.is_ok());

    let mut s = good.clone();
    s.triangles.push([4, 4, 6]);
    assert_eq!(validate_surface(&s).count("G103"), 1);

    let mut s = good.clone();
    s.points.push(P3::new(0.0, 0.0, 0.0));
    s.points.push(P3::new(1.0, 0.0, 0.0));
    s.points.push(P3::new(2.0, 0.0, 0.0));
    let n = s.points.len() as u32;
    s.triangles.push([n - 3, n - 2, n - 1]);
    let r = validate_surface(&s);
    assert_eq!(r.count("G104"), 1);
    assert_eq!(r.count("G108"), 2, "collinear triangle is its own component");

    let mut s = good.clone();
    let [a, b, _] = s.triangles[0];
    s.points.push(P3::new(3.0, 3.0, 3.0));
    let n = s.points.len() as u32 - 1;
    s.triangles.push([a, b, n]);
    let r = validate_surface(&s);
    assert_eq!(r.count("G106"), 1);
    assert_eq!(r.stats.non_manifold, 1);
    assert!(r.to_string().contains("G106 error ×1"), "{r}");

    let mut s = good.clone();
    s.triangles[2].swap(0, 1);
    let r = validate_surface(&s);
    assert_eq!(r.count("G109"), 3);
    assert!(r.is_ok(), "orientation is a warning");

    let mut s = good.clone();
    for t in &mut s.triangles {
        t.swap(1, 2);
    }
    let r = validate_surface(&s);
    assert_eq!(r.count("G110"), 1);
    assert!(r.stats.signed_volume < 0.0);

    let mut s = good.clone();
    s.points.push(P3::new(9.0, 9.0, 9.0));
    assert_eq!(validate_surface(&s).count("G112"), 1);

    let r = validate_surface(&TriSurface::default());
    assert_eq!(r.codes(), vec!["G113"]);

    // Display lists at most five entities per code, then a count.
    let mut s = good.clone();
    s.triangles.truncate(10);
    let text = validate_surface(&s).to_string();
    assert!(text.contains("G107 info ×"), "{text}");
    assert!(text.contains("… and "), "{text}");
}

#[test]
fn validation_finds_each_tet_defect() {
    let good = kuhn_cube();
    let r = validate_tet_mesh(&good);
    assert!(r.is_ok() && r.findings.is_empty(), "{r}");
    assert_eq!(r.stats.boundary, 12);
    assert!((r.stats.signed_volume - 1.0).abs() < 1e-12);

    let mut m = good.clone();
    m.tets[1].swap(0, 1);
    let r = validate_tet_mesh(&m);
    assert_eq!(r.count("G111"), 1);
    assert_eq!(r.with_code("G111").next().unwrap().entity, Entity::Tet(1));
    assert_eq!(r.with_code("G111").next().unwrap().severity, Severity::Error);

    let mut m = good.clone();
    m.tets[0][3] = 42;
    assert_eq!(validate_tet_mesh(&m).count("G102"), 1);

    let mut m = good.clone();
    m.tets.push([0, 1, 1, 2]);
    assert_eq!(validate_tet_mesh(&m).count("G103"), 1);

    let mut m = good.clone();
    m.points.push(P3::new(2.0, 0.0, 0.0));
    m.points.push(P3::new(3.0, 0.0, 0.0));
    m.tets.push([0, 1, 8, 9]);
    let r = validate_tet_mesh(&m);
    assert_eq!(r.count("G105"), 1);

    // A face shared by three tets, and a second component.
    let mut m = good.clone();
    // Interior faces of the Kuhn cube contain the diagonal 0–7; each is shared by two tets.
    let x = *m.tets[0].iter().find(|&&v| v != 0 && v != 7).unwrap();
    m.points.push(P3::new(-1.0, -1.0, -1.0));
    m.tets.push([0, x, 7, 8]);
    let r = validate_tet_mesh(&m);
    assert!(r.count("G106") >= 1, "{r}");

    let mut m: TetMesh = good.clone();
    let off = m.points.len() as u32;
    m.points.extend(good.points.iter().map(|p| p + msml_geom::V3::new(5.0, 0.0, 0.0)));
    m.tets.extend(good.tets.iter().map(|t| t.map(|v| v + off)));
    let r = validate_tet_mesh(&m);
    assert_eq!(r.count("G108"), 2);
    assert_eq!(r.stats.components, 2);

    let mut m = good.clone();
    m.points[2].y = f64::NAN;
    assert!(validate_tet_mesh(&m).count("G101") == 1);
    assert_eq!(validate_tet_mesh(&TetMesh::default()).codes(), vec!["G113"]);
}
