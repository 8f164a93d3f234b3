//! Small geometry sources and voxelisation: `GenerateSpheres`, `VoxelizeSurfaceMesh`.

use std::f64::consts::PI;
use std::path::PathBuf;

use msml_core::{codes, operator_params, register_operator, Operator, OperatorError, OperatorParams, TaskContext};
use msml_geom::io::{read_image, read_surface, write_image, write_surface, WriteOptions};
use msml_geom::query::winding::WindingNumber;
use msml_geom::{ArrayValues, DataArray, ImageData, TriSurface, P3};

use crate::geom_err;

/// A UV sphere as vtkSphereSource lays it out: north pole, south pole, then `phi_res − 2` latitude rings of
/// `theta_res` points (ring `k` at polar angle `k·π/(phi_res−1)`), triangles oriented outward.
/// `theta_res ≥ 3`, `phi_res ≥ 3`.
pub fn uv_sphere(center: [f64; 3], r: f64, theta_res: usize, phi_res: usize) -> TriSurface {
    let [cx, cy, cz] = center;
    let mut points = vec![P3::new(cx, cy, cz + r), P3::new(cx, cy, cz - r)];
    let rings = phi_res - 2;
    for k in 1..=rings {
        let phi = k as f64 * PI / (phi_res - 1) as f64;
        for j in 0..theta_res {
            let th = j as f64 * 2.0 * PI / theta_res as f64;
            points.push(P3::new(cx + r * phi.sin() * th.cos(), cy + r * phi.sin() * th.sin(), cz + r * phi.cos()));
        }
    }
    let at = |k: usize, j: usize| (2 + (k - 1) * theta_res + j % theta_res) as u32;
    let mut triangles = Vec::with_capacity(2 * theta_res * (rings.max(1)));
    for j in 0..theta_res {
        triangles.push([0, at(1, j), at(1, j + 1)]);
    }
    for k in 1..rings {
        for j in 0..theta_res {
            let (a, b, c, d) = (at(k, j), at(k, j + 1), at(k + 1, j + 1), at(k + 1, j));
            triangles.push([a, d, c]);
            triangles.push([a, c, b]);
        }
    }
    for j in 0..theta_res {
        triangles.push([1, at(rings, j + 1), at(rings, j)]);
    }
    TriSurface { points, triangles, ..Default::default() }
}

operator_params! {
    /// Parameters of [`GenerateSpheres`] (`outFilename` is the output's target).
    pub struct SpheresParams {
        /// `x y z` of each centre (mm).
        centers: Vec<f64> = "centers",
        /// Radius (mm).
        radius: f64 = "radius" or 10.0,
        /// Points per latitude ring.
        theta_resolution: i64 = "thetaResolution" or 8,
        /// Points per meridian, poles included.
        phi_resolution: i64 = "phiResolution" or 8,
    }
}

/// `GenerateSpheres`: → `targetsurface`, one [`uv_sphere`] per centre, in one surface.
#[derive(Default)]
pub struct GenerateSpheres;

impl Operator for GenerateSpheres {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = SpheresParams::read(ctx)?;
        let bad = |name: &str, m: String| OperatorError::domain(codes::E954, format!("`{name}`: {m}"));
        if p.centers.is_empty() || p.centers.len() % 3 != 0 {
            return Err(bad("centers", format!("{} numbers, expected x y z per centre", p.centers.len())));
        }
        if !(p.radius > 0.0) {
            return Err(bad("radius", format!("{} must be > 0 mm", p.radius)));
        }
        for (n, v) in [("thetaResolution", p.theta_resolution), ("phiResolution", p.phi_resolution)] {
            if !(3..=4096).contains(&v) {
                return Err(bad(n, format!("{v} must be in 3..=4096")));
            }
        }
        let mut all = TriSurface::default();
        for c in p.centers.chunks(3) {
            let s = uv_sphere([c[0], c[1], c[2]], p.radius, p.theta_resolution as usize, p.phi_resolution as usize);
            let off = all.points.len() as u32;
            all.points.extend(s.points);
            all.triangles.extend(s.triangles.iter().map(|t| t.map(|v| v + off)));
        }
        ctx.info(&format!("{} spheres, {} triangles", p.centers.len() / 3, all.triangles.len()));
        let out = ctx.output_path("targetsurface")?;
        write_surface(&out, &all, &WriteOptions::default()).map_err(|e| geom_err(&out, e))
    }
}
register_operator!(
    "GenerateSpheres",
    "1.0.0",
    GenerateSpheres,
    alphabet = include_str!("../alphabet/GenerateSpheres.xml"),
    params = SpheresParams
);

/// The sampling grid of a voxelisation.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelGrid {
    /// First grid point (mm).
    pub origin: [f64; 3],
    /// Spacing (mm).
    pub spacing: [f64; 3],
    /// Points per axis.
    pub dims: [usize; 3],
}

impl VoxelGrid {
    /// The bounding box of `s` grown by `margin`, sampled with spacing `h` (at least two points per axis).
    pub fn around(s: &TriSurface, h: f64, margin: f64) -> VoxelGrid {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &s.points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let mut dims = [0; 3];
        for k in 0..3 {
            lo[k] -= margin;
            hi[k] += margin;
            dims[k] = (((hi[k] - lo[k]) / h).ceil() as usize + 1).max(2);
        }
        VoxelGrid { origin: lo, spacing: [h; 3], dims }
    }
}

/// A binary image of `s` on `grid`: point scalars `ImageScalars` (UInt8) 1 where the generalised winding number is
/// ≥ ½ (inside), 0 elsewhere.
pub fn voxelize_surface(s: &TriSurface, grid: &VoxelGrid) -> Result<ImageData, OperatorError> {
    let w = WindingNumber::new(s).map_err(|e| OperatorError::domain(codes::E956, e.to_string()))?;
    let [nx, ny, nz] = grid.dims;
    let mut pts = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                pts.push(P3::new(
                    grid.origin[0] + i as f64 * grid.spacing[0],
                    grid.origin[1] + j as f64 * grid.spacing[1],
                    grid.origin[2] + k as f64 * grid.spacing[2],
                ));
            }
        }
    }
    let inside = w.inside_many(&pts);
    let mut im =
        ImageData { origin: grid.origin, spacing: grid.spacing, dims: grid.dims, point_data: Default::default() };
    im.point_data.set(DataArray::new("ImageScalars", 1, ArrayValues::UInt8(inside.iter().map(|&b| b as u8).collect())));
    Ok(im)
}

operator_params! {
    /// Parameters of [`VoxelizeSurfaceMesh`] (`targetImageFilename` is the output's target).
    pub struct VoxelizeParams {
        /// Grid points along the longest side of the (grown) bounding box; 0 = unset.
        resolution: i64 = "resolution" or 0,
        /// Grid spacing (mm); 0 = unset.
        isotropic_voxel_size: f64 = "isotropicVoxelSize" or 0.0,
        /// An image whose grid is reused.
        reference_coordinate_grid: Option<PathBuf> = "referenceCoordinateGrid",
        /// Accepted for compatibility: the winding number needs no hole filling.
        disable_fill_holes: bool = "disableFillHoles" or false,
        /// Margin added around the bounding box (mm).
        additional_isotropic_margin: f64 = "additionalIsotropicMargin" or 0.0,
    }
}

/// `VoxelizeSurfaceMesh`: `surfaceMesh` → `image` (see [`voxelize_surface`]).
#[derive(Default)]
pub struct VoxelizeSurfaceMesh;

impl Operator for VoxelizeSurfaceMesh {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = VoxelizeParams::read(ctx)?;
        let path = ctx.input_path("surfaceMesh")?.to_path_buf();
        let s = read_surface(&path).map_err(|e| geom_err(&path, e))?;
        if s.triangles.is_empty() {
            return Err(OperatorError::domain(codes::E956, format!("`{}` has no triangles", path.display())));
        }
        let bad = |m: String| OperatorError::domain(codes::E954, m);
        let m = p.additional_isotropic_margin;
        if !(m >= 0.0) {
            return Err(bad(format!("`additionalIsotropicMargin` = {m} must be ≥ 0 mm")));
        }
        let set = [p.resolution > 0, p.isotropic_voxel_size > 0.0, p.reference_coordinate_grid.is_some()];
        if set.iter().filter(|&&b| b).count() != 1 {
            return Err(bad(
                "set exactly one of resolution > 0, isotropicVoxelSize > 0 or referenceCoordinateGrid".to_string()
            ));
        }
        let grid = if let Some(r) = &p.reference_coordinate_grid {
            let im = read_image(r).map_err(|e| geom_err(r, e))?;
            VoxelGrid { origin: im.origin, spacing: im.spacing, dims: im.dims }
        } else {
            let h = if p.isotropic_voxel_size > 0.0 {
                p.isotropic_voxel_size
            } else {
                // `resolution` grid points along the longest side of the grown bounding box.
                let ext = (0..3)
                    .map(|k| {
                        let (lo, hi) = s
                            .points
                            .iter()
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q[k]), b.max(q[k])));
                        hi - lo + 2.0 * m
                    })
                    .fold(0.0, f64::max);
                ext / (p.resolution as f64 - 1.0).max(1.0)
            };
            VoxelGrid::around(&s, h, m)
        };
        let n = grid.dims.iter().product::<usize>();
        if n > 64_000_000 {
            return Err(bad(format!("the grid {:?} has {n} points (more than 64 million); coarsen it", grid.dims)));
        }
        ctx.check_cancelled()?;
        let im = voxelize_surface(&s, &grid)?;
        let inside = im.point_data.arrays[0].values.to_i64_vec().iter().filter(|&&v| v == 1).count();
        ctx.info(&format!("grid {:?}, spacing {} mm, {inside} points inside", grid.dims, grid.spacing[0]));
        let out = ctx.output_path("image")?;
        write_image(&out, &im, &WriteOptions::default()).map_err(|e| geom_err(&out, e))
    }
}
register_operator!(
    "VoxelizeSurfaceMesh",
    "1.0.0",
    VoxelizeSurfaceMesh,
    alphabet = include_str!("../alphabet/VoxelizeSurfaceMesh.xml"),
    params = VoxelizeParams
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::run_op;
    use msml_core::Value;
    use msml_geom::topology::{surface_signed_volume, EdgeMap};

    #[test]
    fn sphere_volume_converges_to_four_thirds_pi_r_cubed() {
        let r = 10.0;
        let exact = 4.0 / 3.0 * PI * r * r * r;
        // The vtkSphereSource default layout: 2 + 8·6 points, 2·8·6 triangles, closed and outward.
        let s = uv_sphere([1.0, 2.0, 3.0], r, 8, 8);
        assert_eq!((s.points.len(), s.triangles.len()), (50, 96));
        assert!(EdgeMap::new(&s.triangles).boundary_edges().is_empty());
        assert!(EdgeMap::new(&s.triangles).non_manifold_edges().is_empty());
        let coarse = surface_signed_volume(&s);
        assert!(coarse > 0.80 * exact && coarse < exact, "{coarse} vs {exact}");
        // An inscribed polyhedron: below the sphere, error O(h²) — 128×128 is within 0.1 %.
        let fine = surface_signed_volume(&uv_sphere([0.0; 3], r, 128, 128));
        assert!(fine < exact && (exact - fine) / exact < 1e-3, "{fine} vs {exact}");
        let mid = surface_signed_volume(&uv_sphere([0.0; 3], r, 64, 64));
        let (e_mid, e_fine) = (exact - mid, exact - fine);
        assert!((e_mid / e_fine - 4.0).abs() < 0.3, "second order: ratio {}", e_mid / e_fine);
    }

    #[test]
    fn spheres_operator_and_parameter_errors() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("s.vtk");
        run_op(
            &GenerateSpheres,
            d.path(),
            &[],
            &[("centers", Value::ListF(vec![0., 0., 0., 30., 0., 0.])), ("radius", Value::Float(5.0))],
            &[("targetsurface", out.clone())],
        )
        .unwrap();
        let s = read_surface(&out).unwrap();
        assert_eq!(s.points.len(), 100);
        let e = run_op(
            &GenerateSpheres,
            d.path(),
            &[],
            &[("centers", Value::ListF(vec![0., 0.]))],
            &[("targetsurface", out.clone())],
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("E954") && e.to_string().contains("centers"), "{e}");
    }

    #[test]
    fn voxelised_sphere_counts_the_ball() {
        // Unit spacing over a sphere of radius 10: the grid points inside number ≈ 4/3 π 10³ = 4189.
        let s = uv_sphere([0.0; 3], 10.0, 96, 96);
        let g = VoxelGrid::around(&s, 1.0, 2.0);
        assert_eq!(g.dims, [25, 25, 25]);
        let im = voxelize_surface(&s, &g).unwrap();
        let n = im.point_data.arrays[0].values.to_i64_vec().iter().filter(|&&v| v == 1).count();
        // The lattice points strictly inside the ball (4139; the 4/3 π r³ = 4189 estimate counts part of the 30
        // points on the sphere); the polyhedron is slightly inside the sphere, so allow a few lattice points.
        let lattice = (-10i64..=10)
            .flat_map(|x| (-10i64..=10).flat_map(move |y| (-10i64..=10).map(move |z| (x, y, z))))
            .filter(|(x, y, z)| x * x + y * y + z * z < 100)
            .count();
        assert_eq!(lattice, 4139);
        assert!((n as i64 - lattice as i64).abs() <= 40, "{n} inside vs {lattice}");
        let d = tempfile::tempdir().unwrap();
        let surf = d.path().join("s.vtk");
        write_surface(&surf, &s, &Default::default()).unwrap();
        let img = d.path().join("i.vtk");
        let e = run_op(
            &VoxelizeSurfaceMesh,
            d.path(),
            &[("surfaceMesh", Value::File(surf.clone()))],
            &[],
            &[("image", img.clone())],
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("E954"), "{e}");
        run_op(
            &VoxelizeSurfaceMesh,
            d.path(),
            &[("surfaceMesh", Value::File(surf))],
            &[("resolution", Value::Int(21))],
            &[("image", img.clone())],
        )
        .unwrap();
        let im = read_image(&img).unwrap();
        assert_eq!(im.dims, [21, 21, 21]);
        assert!((im.spacing[0] - 1.0).abs() < 1e-12);
    }
}
