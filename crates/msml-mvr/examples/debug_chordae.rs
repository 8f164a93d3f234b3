use msml_mvr::classify::{self, NormalOrientation, Segmentation, SideAlgorithm};
use msml_mvr::{mesh, synthetic};
fn main() {
    let s = synthetic::synthetic_valve(&Default::default()).unwrap();
    let vol = synthetic::shell_tet_mesh(&s, 0.5);
    let n = s.points.len() as u32;
    let b = mesh::boundary_surface(&vol);
    let seg = Segmentation::new("valve", &s, NormalOrientation::Atrial).unwrap();
    let mats = classify::facet_materials(&seg, &vol.points, &b.facets, SideAlgorithm::HalfSpaces);
    for m in [17, 18, 20] {
        let sel: Vec<bool> = mats.iter().map(|&x| x == m).collect();
        println!("{m}: {} comps", classify::edge_components(&b.facets, &sel));
        // islands: facets of label m that are rim walls or on the other leaflet
        let mut kinds = [0usize; 6];
        for (f, &x) in b.facets.iter().zip(&mats) {
            if x != m { continue; }
            let tops = f.iter().filter(|&&v| v >= n).count();
            let side = match tops { 0 => 0, 3 => 1, _ => 2 };
            let ant = (f[0] % n) < n / 2;
            kinds[side * 2 + ant as usize] += 1;
        }
        println!("   bottom post/ant {:?}, top post/ant {:?}, rim post/ant {:?}", &kinds[0..2], &kinds[2..4], &kinds[4..6]);
    }
}
