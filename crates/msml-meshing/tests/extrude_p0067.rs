//! ExtrudeLeafletShell on the real P0067 segmentation.

use std::path::Path;

use msml_meshing::extrude::{extrude_leaflet_shell, ShellParams};
use msml_meshing::surface_metrics::SurfaceMetrics;

const SEG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mitral/P0067/segmentation.vtp");

#[test]
fn p0067_shell() {
    let seg = msml_geom::io::read_surface(Path::new(SEG)).unwrap();
    let sm = SurfaceMetrics::of(&seg);
    assert!((sm.area - 2084.5).abs() < 1.0, "segmentation area {}", sm.area);
    // (thickness, layers, max share of thinned points, volume tolerance vs area·t)
    for (t, layers, thin_share, vol_tol) in [(0.5, 2, 0.05, 0.03), (1.0, 3, 0.2, 0.06)] {
        let shell = extrude_leaflet_shell(&seg, &ShellParams { thickness: t, layers, ..Default::default() }).unwrap();
        // 198 seam points are duplicated between the two leaflet sheets; welded, the valve is one sheet.
        assert_eq!(shell.welded_points, 198);
        assert_eq!(shell.dropped_triangles, 0);
        assert_eq!(shell.components, 1);
        // Only crease regions (a few percent of the points) need a locally thinner shell.
        assert!((shell.thinned_points as f64) < thin_share * 4752.0, "{} points thinned", shell.thinned_points);
        eprintln!(
            "t {t} layers {layers}: thinned {} points, min factor {:.3}",
            shell.thinned_points, shell.min_thickness_scale
        );
        // Atrium is +z on P0067 (landmarks run clockwise seen from above).
        assert!(shell.atrial_axis.z > 0.9, "atrial axis {:?}", shell.atrial_axis);
        let m = &shell.mesh;
        assert_eq!(m.points.len(), (4950 - 198) * (layers + 1));
        assert_eq!(m.tets.len(), 3 * layers * 9408);
        let vol: f64 = m
            .tets
            .iter()
            .map(|tt| {
                let [a, b, c, d] = tt.map(|i| m.points[i as usize]);
                let v = (b - a).cross(&(c - a)).dot(&(d - a)) / 6.0;
                assert!(v > 0.0);
                v
            })
            .sum();
        eprintln!("volume {vol:.1} mm³ = {:.4} × area·t", vol / (sm.area * t));
        assert!((vol - sm.area * t).abs() / (sm.area * t) < vol_tol, "volume {vol} vs area·t {}", sm.area * t);
        let bm = SurfaceMetrics::of(&shell.boundary);
        assert_eq!(bm.boundary_edges, 0);
        assert_eq!(bm.nonmanifold_edges, 0);
        assert_eq!(bm.misoriented_edges, 0);
        assert!((bm.volume - vol).abs() < 1e-6 * vol);
        // Upper facet areas per leaflet ≈ the segmentation's label areas (899 / 1,173 mm²) at mid-surface.
        let lab = shell.boundary.cell_data.get("SideLabel").unwrap().values.to_i64_vec();
        let mut area = [0.0f64; 3];
        for (f, &l) in shell.boundary.triangles.iter().zip(&lab) {
            let [a, b, c] = f.map(|i| m.points[i as usize]);
            let ar = 0.5 * (b - a).cross(&(c - a)).norm();
            area[match l {
                17 => 0,
                18 => 1,
                20 => 2,
                other => panic!("unexpected label {other}"),
            }] += ar;
        }
        assert!((area[0] - 899.0).abs() / 899.0 < 0.08, "anterior upper area {}", area[0]);
        assert!((area[1] - 1173.0).abs() / 1173.0 < 0.08, "posterior upper area {}", area[1]);
        // Each upper facet points to the atrium on average.
        let up: f64 = shell
            .boundary
            .triangles
            .iter()
            .zip(&lab)
            .filter(|(_, &l)| l != 20)
            .map(|(f, _)| {
                let [a, b, c] = f.map(|i| m.points[i as usize]);
                (b - a).cross(&(c - a)).normalize().dot(&shell.atrial_axis)
            })
            .sum::<f64>();
        assert!(up > 0.0);
    }
}
