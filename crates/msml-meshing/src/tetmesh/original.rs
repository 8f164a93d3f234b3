//! The volume meshers of MSML's example workflows, mapped to this crate's mesher ([`mesh_volume`]):
//! `TetgenCreateVolumeMesh` (closed surface → tets) and `CGALMeshVolumeFromVoxels` (labelled image → tets with
//! the labels as `Materials`). Names, ports and parameters are MSML's (`alphabet-full`); each is defined in one
//! place (alphabet file in `crates/msml-meshing/alphabet/`, typed parameters checked by `tests/operators.rs`).

use msml_core::{operator_params, register_operator, Operator, OperatorError, OperatorParams, TaskContext};
use msml_geom::io::{read_image, read_surface};
use msml_geom::topology::edge_length_stats;
use msml_geom::{ArrayValues, DataArray, ImageData, TetMesh};

use super::operator::{domain, mesh_surface, write_mesh};
use std::path::Path;

use super::{MeshQualityReport, MeshingError, MeshingParams};
use crate::marching_cubes::extract_isosurface;

operator_params! {
    /// Parameters of [`TetgenCreateVolumeMesh`] (`targetMeshFilename` is the output's target).
    pub struct TetgenParams {
        /// Accepted: the boundary is resampled, reproduced within a quarter facet size.
        preserve_boundary: bool = "preserveBoundary",
        /// Radius-edge bound of the cells (TetGen `-q`).
        max_edge_radius_ratio: f64 = "maxEdgeRadiusRatio" or 2.0,
        /// Sliver threshold in degrees; 0 keeps the mesher's default.
        min_dihedral_angle_degrees: i64 = "minDihedralAngleDegrees" or 0,
        /// Largest tet volume (TetGen `-a`), mm³; 0 = from the surface's edge length.
        max_tet_volume_or_zero: f64 = "maxTetVolumeOrZero" or 0.0,
        /// Accepted for compatibility.
        optimization_level: i64 = "optimizationLevel" or 2,
        /// Accepted for compatibility (flips are always used).
        optimization_use_edge_and_face_flips: bool = "optimizationUseEdgeAndFaceFlips" or true,
        /// Accepted for compatibility.
        optimization_use_vertex_smoothing: bool = "optimizationUseVertexSmoothing" or true,
        /// Accepted for compatibility.
        optimization_use_vertex_ins_and_del: bool = "optimizationUseVertexInsAndDel" or true,
    }
}

/// The edge length of the regular tetrahedron of volume `v`: `V = a³/(6√2)`.
pub fn regular_tet_edge(v: f64) -> f64 {
    (6.0 * std::f64::consts::SQRT_2 * v).cbrt()
}

/// The mesher criteria for TetGen-style parameters on a surface of mean edge length `mean_edge`.
pub fn tetgen_criteria(p: &TetgenParams, mean_edge: f64) -> MeshingParams {
    let h = if p.max_tet_volume_or_zero > 0.0 {
        mean_edge.min(regular_tet_edge(p.max_tet_volume_or_zero))
    } else {
        mean_edge
    };
    let mut m = MeshingParams::from_edge_length(h);
    m.facet_distance = 0.25 * h;
    m.cell_radius_edge_ratio = p.max_edge_radius_ratio;
    if p.min_dihedral_angle_degrees > 0 {
        m.sliver_angle = p.min_dihedral_angle_degrees as f64;
    }
    m.preserve_features = p.preserve_boundary;
    m
}

/// `TetgenCreateVolumeMesh`: `surfaceMesh` → `mesh`.
#[derive(Default)]
pub struct TetgenCreateVolumeMesh;

impl Operator for TetgenCreateVolumeMesh {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = TetgenParams::read(ctx)?;
        let input = ctx.input_path("surfaceMesh")?.to_path_buf();
        let surface = read_surface(&input).map_err(|e| OperatorError::file(&input, e))?;
        let mean = edge_length_stats(&surface).map(|s| s.mean).ok_or_else(|| domain(MeshingError::EmptyInput))?;
        let params = tetgen_criteria(&p, mean);
        params.validate().map_err(|e| match e {
            MeshingError::InvalidParameter { name: "cellRadiusEdgeRatio", value, reason } => {
                OperatorError::param("maxEdgeRadiusRatio", format!("{value} {reason}"))
            }
            MeshingError::InvalidParameter { name: "sliverAngle", value, reason } => {
                OperatorError::param("minDihedralAngleDegrees", format!("{value} {reason}"))
            }
            other => domain(other),
        })?;
        ctx.info(&format!("surface mean edge {mean:.4} mm -> facet and cell size {:.4} mm", params.facet_size));
        ctx.check_cancelled()?;
        let (mut mesh, report) = mesh_surface(&surface, &input, &params)?;
        mesh.cell_data.set(DataArray::int32("Materials", vec![1; mesh.tets.len()]));
        write_mesh(ctx, &mesh, &report, &params)
    }
}
register_operator!(
    "TetgenCreateVolumeMesh",
    "1.0.0",
    TetgenCreateVolumeMesh,
    alphabet = include_str!("../../alphabet/TetgenCreateVolumeMesh.xml"),
    params = TetgenParams
);

/// The image's labels (first point array, rounded to integers).
fn labels(image: &ImageData) -> Result<Vec<i64>, OperatorError> {
    let a = image
        .scalars()
        .filter(|a| a.components == 1 && a.values.len() == image.num_voxels())
        .ok_or_else(|| OperatorError::domain(msml_core::codes::E441, "the image has no scalar labels of its size"))?;
    Ok(a.values.to_f64_vec().iter().map(|v| v.round() as i64).collect())
}

/// Label every tet of `mesh` by the image point nearest its centroid; a background point (label 0) defers to the
/// nearest non-zero point of its 3×3×3 neighbourhood (ties: lower linear index), else to `fallback`.
pub fn label_tets(mesh: &TetMesh, image: &ImageData, lab: &[i64], fallback: i64) -> Vec<i32> {
    let [nx, ny, nz] = image.dims;
    mesh.tets
        .iter()
        .map(|t| {
            let mut c = [0.0; 3];
            for &v in t {
                for (k, ck) in c.iter_mut().enumerate() {
                    *ck += mesh.points[v as usize][k] / 4.0;
                }
            }
            let g: Vec<f64> = (0..3).map(|k| (c[k] - image.origin[k]) / image.spacing[k]).collect();
            let near = |k: usize, n: usize| (g[k].round().max(0.0) as usize).min(n - 1);
            let (i, j, l) = (near(0, nx), near(1, ny), near(2, nz));
            let here = lab[image.index(i, j, l)];
            if here != 0 {
                return here as i32;
            }
            let mut best: Option<(f64, usize)> = None;
            for dl in -1i64..=1 {
                for dj in -1i64..=1 {
                    for di in -1i64..=1 {
                        let (a, b, e) = (i as i64 + di, j as i64 + dj, l as i64 + dl);
                        if a < 0 || b < 0 || e < 0 || a >= nx as i64 || b >= ny as i64 || e >= nz as i64 {
                            continue;
                        }
                        let idx = image.index(a as usize, b as usize, e as usize);
                        if lab[idx] == 0 {
                            continue;
                        }
                        let d = (g[0] - a as f64).powi(2) + (g[1] - b as f64).powi(2) + (g[2] - e as f64).powi(2);
                        if best.is_none_or(|(bd, bi)| d < bd || (d == bd && idx < bi)) {
                            best = Some((d, idx));
                        }
                    }
                }
            }
            best.map(|(_, idx)| lab[idx]).unwrap_or(fallback) as i32
        })
        .collect()
}

operator_params! {
    /// Parameters of [`CgalMeshVolumeFromVoxels`] (`meshFilename` is the output's target).
    pub struct VoxelMeshParams {
        /// Lower bound on boundary facet angles (degrees).
        facet_angle: f64 = "facetAngle",
        /// Facet size (mm).
        facet_size: f64 = "facetSize",
        /// Surface approximation error (mm).
        facet_distance: f64 = "facetDistance",
        /// Radius-edge bound of the cells.
        cell_radius_edge_ratio: f64 = "cellRadiusEdgeRatio",
        /// Cell size (mm).
        cell_size: f64 = "cellSize",
        /// Accepted for compatibility.
        odt: bool = "odt" or false,
        /// Accepted for compatibility.
        lloyd: bool = "lloyd" or false,
        /// Accepted for compatibility.
        pertube: bool = "pertube" or false,
        /// Accepted for compatibility.
        exude: bool = "exude" or false,
    }
}

/// Mesh the non-zero region of a labelled image (read from `input`, named in errors) and label the tets (see
/// [`label_tets`]); also returns the labels present.
pub fn mesh_labelled_image(
    image: &ImageData,
    input: &Path,
    params: &MeshingParams,
) -> Result<(TetMesh, MeshQualityReport, Vec<i64>), OperatorError> {
    let lab = labels(image)?;
    let mut counts = std::collections::BTreeMap::new();
    for &l in lab.iter().filter(|&&l| l != 0) {
        *counts.entry(l).or_insert(0usize) += 1;
    }
    // Most frequent label (ties: the smaller) for tets whose neighbourhood is all background.
    let Some(fallback) = counts.iter().max_by_key(|(l, n)| (**n, -**l)).map(|(l, _)| *l) else {
        return Err(OperatorError::domain(
            msml_core::codes::E443,
            format!("{}: every image point is background (label 0)", input.display()),
        ));
    };
    let mut indicator = image.clone();
    indicator.point_data.arrays =
        vec![DataArray::new("indicator", 1, ArrayValues::UInt8(lab.iter().map(|&l| u8::from(l != 0)).collect()))];
    let surface = extract_isosurface(&indicator, 0.5)
        .map_err(|e| OperatorError::domain(e.code(), format!("{}: {e}", input.display())))?;
    let (mut mesh, report) = mesh_surface(&surface, input, params)?;
    let mats = label_tets(&mesh, image, &lab, fallback);
    mesh.cell_data.set(DataArray::int32("Materials", mats));
    Ok((mesh, report, counts.into_keys().collect()))
}

/// `CGALMeshVolumeFromVoxels`: `image` → `mesh` (see [`mesh_labelled_image`]).
#[derive(Default)]
pub struct CgalMeshVolumeFromVoxels;

impl Operator for CgalMeshVolumeFromVoxels {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = VoxelMeshParams::read(ctx)?;
        let mut params =
            MeshingParams::cgal(p.facet_angle, p.facet_size, p.facet_distance, p.cell_radius_edge_ratio, p.cell_size);
        (params.odt, params.lloyd, params.perturb, params.exude) = (p.odt, p.lloyd, p.pertube, p.exude);
        params.validate().map_err(domain)?;
        let input = ctx.input_path("image")?.to_path_buf();
        let image = read_image(&input).map_err(|e| OperatorError::file(&input, e))?;
        ctx.check_cancelled()?;
        let (mesh, report, present) = mesh_labelled_image(&image, &input, &params)?;
        ctx.info(&format!("labels {present:?} -> {} tets", mesh.tets.len()));
        write_mesh(ctx, &mesh, &report, &params)
    }
}
register_operator!(
    "CGALMeshVolumeFromVoxels",
    "1.0.0",
    CgalMeshVolumeFromVoxels,
    alphabet = include_str!("../../alphabet/CGALMeshVolumeFromVoxels.xml"),
    params = VoxelMeshParams
);

#[cfg(test)]
mod tests {
    use super::*;
    use msml_geom::topology::tet_signed_volume;

    fn volume(m: &TetMesh, mat: Option<i32>) -> f64 {
        let ids = m.cell_data.get("Materials").map(|a| a.values.to_i64_vec());
        m.tets
            .iter()
            .enumerate()
            .filter(|(t, _)| mat.is_none_or(|k| ids.as_ref().unwrap()[*t] == k as i64))
            .map(|(_, t)| tet_signed_volume(&t.map(|v| m.points[v as usize])))
            .sum()
    }

    #[test]
    fn regular_tet_edge_inverts_the_volume() {
        let a = regular_tet_edge(1.0 / (6.0 * std::f64::consts::SQRT_2));
        assert!((a - 1.0).abs() < 1e-12, "{a}");
    }

    #[test]
    fn labelled_box_is_meshed_with_both_labels() {
        // A 20 × 10 × 10 mm block of two labels (x < 10: 3, x ≥ 10: 7) inside a background margin, 1 mm grid.
        let dims = [24, 14, 14];
        let mut lab = vec![0u8; dims[0] * dims[1] * dims[2]];
        for k in 2..12 {
            for j in 2..12 {
                for i in 2..22 {
                    lab[i + dims[0] * (j + dims[1] * k)] = if i < 12 { 3 } else { 7 };
                }
            }
        }
        let mut image = ImageData { origin: [0.0; 3], spacing: [1.0; 3], dims, point_data: Default::default() };
        image.point_data.set(DataArray::new("labels", 1, ArrayValues::UInt8(lab)));
        let params = MeshingParams::cgal(25.0, 1.5, 0.5, 3.0, 1.5);
        let m = mesh_labelled_image(&image, Path::new("box.vti"), &params).unwrap().0;
        // The iso-surface at ½ lies half a spacing outside the labelled points: a (19+1) × (9+1) × (9+1) box, minus
        // what marching cubes cuts at edges and corners and what the mesher's chords cut.
        let (v, v3, v7) = (volume(&m, None), volume(&m, Some(3)), volume(&m, Some(7)));
        assert!(v > 0.9 * 2000.0 && v < 2000.0, "{v}");
        assert!((v3 + v7 - v).abs() < 1e-9 * v, "every tet has label 3 or 7: {v3} + {v7} vs {v}");
        assert!((v3 / v - 0.5).abs() < 0.05, "label 3 holds half the block: {}", v3 / v);
        let e = mesh_labelled_image(
            &ImageData {
                point_data: {
                    let mut a = msml_geom::Attributes::default();
                    a.set(DataArray::new("l", 1, ArrayValues::UInt8(vec![0; 8])));
                    a
                },
                ..ImageData { origin: [0.0; 3], spacing: [1.0; 3], dims: [2, 2, 2], point_data: Default::default() }
            },
            Path::new("empty.vti"),
            &params,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("E443"), "{e}");
    }

    #[test]
    fn tetgen_criteria_follow_the_volume_bound() {
        let p = TetgenParams {
            preserve_boundary: true,
            max_edge_radius_ratio: 2.0,
            min_dihedral_angle_degrees: 0,
            max_tet_volume_or_zero: 1.0,
            optimization_level: 2,
            optimization_use_edge_and_face_flips: true,
            optimization_use_vertex_smoothing: true,
            optimization_use_vertex_ins_and_del: true,
        };
        let m = tetgen_criteria(&p, 10.0);
        assert!((m.facet_size - regular_tet_edge(1.0)).abs() < 1e-12 && (m.facet_size - 2.0396).abs() < 1e-4);
        assert_eq!(m.cell_radius_edge_ratio, 2.0);
        assert_eq!(tetgen_criteria(&TetgenParams { max_tet_volume_or_zero: 0.0, ..p.clone() }, 3.0).facet_size, 3.0);
        assert_eq!(tetgen_criteria(&TetgenParams { min_dihedral_angle_degrees: 12, ..p }, 3.0).sliver_angle, 12.0);
    }
}
