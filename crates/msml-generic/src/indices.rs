//! Index sets: `ComputeIndicesFromBoxROI`, `ComputeIndicesFromMaterialId`, and `ExtractPointPositions` which reads
//! coordinates back through such a set.

use msml_core::{
    codes, operator_params, register_operator, Operator, OperatorError, OperatorParams, TaskContext, Value,
};
use msml_geom::io::read_grid;
use msml_geom::topology::tet_boundary;
use msml_geom::{Attributes, UnstructuredGrid};

use crate::geom_err;

/// The cell material ids of a mesh: the integer cell array `Materials` (CGAL), `MaterialIds` (UCD) or
/// `Material Id` (HiFlow3), first found in that order.
pub fn material_ids(cell_data: &Attributes) -> Option<Vec<i64>> {
    ["Materials", "MaterialIds", "Material Id"]
        .iter()
        .find_map(|n| cell_data.get(n))
        .filter(|a| a.components == 1)
        .map(|a| a.values.to_i64_vec())
}

/// What a selection returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Select {
    Points,
    Elements,
    Faces,
}

fn parse_select(name: &str, value: &str) -> Result<Select, OperatorError> {
    match value.trim() {
        "points" | "points_experimental" => Ok(Select::Points),
        "elements" => Ok(Select::Elements),
        "faces" => Ok(Select::Faces),
        other => Err(OperatorError::domain(
            codes::E951,
            format!("`{name}` = `{other}`: expected one of points, elements, faces"),
        )),
    }
}

/// Boundary faces of the tets of `grid` (other cells ignored), in [`tet_boundary`] order, with owning cell index.
fn boundary_faces(grid: &UnstructuredGrid) -> Result<(Vec<[u32; 3]>, Vec<usize>), OperatorError> {
    let cells: Vec<usize> = (0..grid.num_cells()).filter(|&c| grid.cell(c).len() == 4 && is_tet(grid, c)).collect();
    if cells.is_empty() {
        return Err(OperatorError::domain(codes::E951, "faces: the mesh has no tetrahedra"));
    }
    let mesh = msml_geom::TetMesh {
        points: grid.points.clone(),
        tets: cells.iter().map(|&c| <[u32; 4]>::try_from(grid.cell(c)).unwrap_or([0; 4])).collect(),
        ..Default::default()
    };
    let b = tet_boundary(&mesh);
    let tris = b.surface.triangles.iter().map(|t| t.map(|v| b.tet_vertex[v as usize])).collect();
    Ok((tris, b.face_tet.iter().map(|&t| cells[t as usize]).collect()))
}

fn is_tet(grid: &UnstructuredGrid, c: usize) -> bool {
    grid.kinds[c] == msml_geom::CellKind::Tetra
}

/// The indices of `select` (`points`, `elements`, `faces`) inside the closed box `[xmin ymin zmin xmax ymax zmax]`:
/// points inside, cells (faces) all of whose nodes are inside. Sorted ascending.
pub fn box_roi(grid: &UnstructuredGrid, bounds: &[f64], select: &str) -> Result<Vec<i64>, OperatorError> {
    if bounds.len() != 6 || (0..3).any(|k| bounds[k] > bounds[k + 3]) {
        return Err(OperatorError::domain(
            codes::E951,
            format!("`box` = {bounds:?}: expected six numbers xmin ymin zmin xmax ymax zmax with min ≤ max"),
        ));
    }
    let sel = parse_select("select", select)?;
    let inside: Vec<bool> =
        grid.points.iter().map(|p| (0..3).all(|k| p[k] >= bounds[k] && p[k] <= bounds[k + 3])).collect();
    let all_in = |nodes: &[u32]| nodes.iter().all(|&v| inside[v as usize]);
    Ok(match sel {
        Select::Points => (0..inside.len()).filter(|&i| inside[i]).map(|i| i as i64).collect(),
        Select::Elements => (0..grid.num_cells()).filter(|&c| all_in(grid.cell(c))).map(|c| c as i64).collect(),
        Select::Faces => {
            let (tris, _) = boundary_faces(grid)?;
            (0..tris.len()).filter(|&f| all_in(&tris[f])).map(|f| f as i64).collect()
        }
    })
}

/// The indices of `kind` (`elements`, `points`, `faces`) of material `num`: its cells, their nodes, or the
/// boundary faces owned by its cells. Sorted ascending. An id no cell has is an error listing the ids present.
pub fn material_selection(grid: &UnstructuredGrid, num: i64, kind: &str) -> Result<Vec<i64>, OperatorError> {
    let sel = parse_select("type", kind)?;
    let ids = material_ids(&grid.cell_data).ok_or_else(|| {
        OperatorError::domain(codes::E952, "the mesh has no cell array Materials, MaterialIds or Material Id")
    })?;
    if !ids.contains(&num) {
        let mut present = ids.clone();
        present.sort_unstable();
        present.dedup();
        return Err(OperatorError::domain(
            codes::E952,
            format!("no cell has material {num}; the mesh has {present:?}"),
        ));
    }
    Ok(match sel {
        Select::Elements => (0..ids.len()).filter(|&c| ids[c] == num).map(|c| c as i64).collect(),
        Select::Points => {
            let mut used = vec![false; grid.points.len()];
            for c in (0..ids.len()).filter(|&c| ids[c] == num) {
                for &v in grid.cell(c) {
                    used[v as usize] = true;
                }
            }
            (0..used.len()).filter(|&i| used[i]).map(|i| i as i64).collect()
        }
        Select::Faces => {
            let (_, owner) = boundary_faces(grid)?;
            (0..owner.len()).filter(|&f| ids[owner[f]] == num).map(|f| f as i64).collect()
        }
    })
}

operator_params! {
    /// Parameters of [`ComputeIndicesFromBoxRoi`].
    pub struct BoxRoiParams {
        /// `xmin ymin zmin xmax ymax zmax` (mm).
        bounds: Vec<f64> = "box",
        /// `points`, `elements` or `faces`.
        select: String = "select",
    }
}

/// `ComputeIndicesFromBoxROI`: `mesh` → `indices` (see [`box_roi`]).
#[derive(Default)]
pub struct ComputeIndicesFromBoxRoi;

impl Operator for ComputeIndicesFromBoxRoi {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = BoxRoiParams::read(ctx)?;
        let path = ctx.input_path("mesh")?.to_path_buf();
        let grid = read_grid(&path).map_err(|e| geom_err(&path, e))?;
        let idx = box_roi(&grid, &p.bounds, &p.select)?;
        ctx.info(&format!("{} {} inside the box", idx.len(), p.select.trim()));
        ctx.set_output("indices", Value::ListI(idx));
        Ok(())
    }
}
register_operator!(
    "ComputeIndicesFromBoxROI",
    "1.0.0",
    ComputeIndicesFromBoxRoi,
    alphabet = include_str!("../alphabet/ComputeIndicesFromBoxROI.xml"),
    params = BoxRoiParams
);

operator_params! {
    /// Parameters of [`ComputeIndicesFromMaterialId`].
    pub struct MaterialIdParams {
        /// The material id.
        num: i64 = "num",
        /// `elements`, `points` or `faces`.
        kind: String = "type",
    }
}

/// `ComputeIndicesFromMaterialId`: `mesh` → `indices` (see [`material_selection`]).
#[derive(Default)]
pub struct ComputeIndicesFromMaterialId;

impl Operator for ComputeIndicesFromMaterialId {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let p = MaterialIdParams::read(ctx)?;
        let path = ctx.input_path("mesh")?.to_path_buf();
        let grid = read_grid(&path).map_err(|e| geom_err(&path, e))?;
        let idx = material_selection(&grid, p.num, &p.kind)?;
        ctx.info(&format!("{} {} of material {}", idx.len(), p.kind.trim(), p.num));
        ctx.set_output("indices", Value::ListI(idx));
        Ok(())
    }
}
register_operator!(
    "ComputeIndicesFromMaterialId",
    "1.0.0",
    ComputeIndicesFromMaterialId,
    alphabet = include_str!("../alphabet/ComputeIndicesFromMaterialId.xml"),
    params = MaterialIdParams
);

/// `ExtractPointPositions`: `indices`, `mesh` → `points` (`x y z` per index, in index order).
#[derive(Default)]
pub struct ExtractPointPositions;

impl Operator for ExtractPointPositions {
    fn run(&self, ctx: &mut TaskContext<'_>) -> Result<(), OperatorError> {
        let idx = ctx.input_list_i64("indices")?.to_vec();
        let path = ctx.input_path("mesh")?.to_path_buf();
        let grid = read_grid(&path).map_err(|e| geom_err(&path, e))?;
        let n = grid.points.len();
        let mut out = Vec::with_capacity(3 * idx.len());
        for &i in &idx {
            if i < 0 || i as usize >= n {
                return Err(OperatorError::domain(
                    codes::E953,
                    format!("index {i} names no point of `{}` ({n} points)", path.display()),
                ));
            }
            let p = grid.points[i as usize];
            out.extend_from_slice(&[p.x, p.y, p.z]);
        }
        ctx.set_output("points", Value::ListF(out));
        Ok(())
    }
}
register_operator!(
    "ExtractPointPositions",
    "1.0.0",
    ExtractPointPositions,
    alphabet = include_str!("../alphabet/ExtractPointPositions.xml")
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{cube_tets, run_op};

    #[test]
    fn box_roi_of_the_unit_cube() {
        let g = cube_tets().to_grid();
        // The face x = 0 (bounds inclusive): nodes 0, 3, 4, 7.
        assert_eq!(box_roi(&g, &[-0.1, -0.1, -0.1, 0.0, 1.1, 1.1], "points").unwrap(), vec![0, 3, 4, 7]);
        // Everything: 8 points, 6 tets, 12 boundary triangles (two per cube face).
        assert_eq!(box_roi(&g, &[-1., -1., -1., 2., 2., 2.], "points").unwrap().len(), 8);
        assert_eq!(box_roi(&g, &[-1., -1., -1., 2., 2., 2.], "elements").unwrap(), vec![0, 1, 2, 3, 4, 5]);
        let all_faces = box_roi(&g, &[-1., -1., -1., 2., 2., 2.], "faces").unwrap();
        assert_eq!(all_faces.len(), 12);
        // The face z = 0 holds exactly two boundary triangles; no tet lies in the half space z ≤ 0.
        assert_eq!(box_roi(&g, &[-1., -1., -1., 2., 2., 0.], "faces").unwrap().len(), 2);
        assert!(box_roi(&g, &[-1., -1., -1., 2., 2., 0.], "elements").unwrap().is_empty());
        let e = box_roi(&g, &[0., 0., 0., 1., 1.], "points").unwrap_err().to_string();
        assert!(e.starts_with("E951") && e.contains("six numbers"), "{e}");
        let e = box_roi(&g, &[0., 0., 0., 1., 1., 1.], "nodes").unwrap_err().to_string();
        assert!(e.starts_with("E951") && e.contains("`nodes`"), "{e}");
    }

    #[test]
    fn material_selection_counts() {
        let g = cube_tets().to_grid();
        assert_eq!(material_selection(&g, 1, "elements").unwrap(), vec![0, 4, 5]);
        assert_eq!(material_selection(&g, 2, "elements").unwrap(), vec![1, 2, 3]);
        // Material 1 (x > y side) touches nodes 0,1,2,4,5,6 — not 3 and 7.
        assert_eq!(material_selection(&g, 1, "points").unwrap(), vec![0, 1, 2, 4, 5, 6]);
        // Each material owns half of the 12 boundary triangles.
        let f1 = material_selection(&g, 1, "faces").unwrap();
        let f2 = material_selection(&g, 2, "faces").unwrap();
        assert_eq!((f1.len(), f2.len()), (6, 6));
        assert!(f1.iter().all(|f| !f2.contains(f)));
        let e = material_selection(&g, 7, "elements").unwrap_err().to_string();
        assert!(e.starts_with("E952") && e.contains("[1, 2]"), "{e}");
    }

    #[test]
    fn operators_read_files_and_positions_follow_the_indices() {
        let d = tempfile::tempdir().unwrap();
        let mesh = d.path().join("cube.vtk");
        msml_geom::io::write_tet_mesh(&mesh, &cube_tets(), &Default::default()).unwrap();
        let out = run_op(
            &ComputeIndicesFromBoxRoi,
            d.path(),
            &[("mesh", Value::File(mesh.clone()))],
            &[("box", Value::ListF(vec![0.5, -1., -1., 2., 2., 2.])), ("select", Value::Str("points".into()))],
            &[],
        )
        .unwrap();
        assert_eq!(out["indices"], Value::ListI(vec![1, 2, 5, 6]));
        let out = run_op(
            &ExtractPointPositions,
            d.path(),
            &[("mesh", Value::File(mesh.clone())), ("indices", Value::ListI(vec![6, 1]))],
            &[],
            &[],
        )
        .unwrap();
        assert_eq!(out["points"], Value::ListF(vec![1., 1., 1., 1., 0., 0.]));
        let e = run_op(
            &ExtractPointPositions,
            d.path(),
            &[("mesh", Value::File(mesh.clone())), ("indices", Value::ListI(vec![8]))],
            &[],
            &[],
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("E953"), "{e}");
        let out = run_op(
            &ComputeIndicesFromMaterialId,
            d.path(),
            &[("mesh", Value::File(mesh))],
            &[("num", Value::Int(2)), ("type", Value::Str("elements".into()))],
            &[],
        )
        .unwrap();
        assert_eq!(out["indices"], Value::ListI(vec![1, 2, 3]));
    }
}
