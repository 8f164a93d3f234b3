//! The geometric data model shared by all operators.
//!
//! Indices are `u32` (meshes in this domain stay far below 4e9 entities) and coordinates are `f64`
//! (files may store `Float32`; the array type is remembered in [`Dataset::point_type`] style fields only where a
//! writer needs it, see [`Points`]).

use nalgebra::{Point3, Vector3};

/// A point in model space, millimetres.
pub type P3 = Point3<f64>;
/// A vector in model space, millimetres (or a unit normal).
pub type V3 = Vector3<f64>;

/// Scalar type of a data array, with the VTK spelling in [`ScalarType::vtk_name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScalarType {
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64,
}

impl ScalarType {
    /// The VTK XML `type=` spelling.
    pub fn vtk_name(self) -> &'static str {
        match self {
            ScalarType::Int8 => "Int8",
            ScalarType::UInt8 => "UInt8",
            ScalarType::Int16 => "Int16",
            ScalarType::UInt16 => "UInt16",
            ScalarType::Int32 => "Int32",
            ScalarType::UInt32 => "UInt32",
            ScalarType::Int64 => "Int64",
            ScalarType::UInt64 => "UInt64",
            ScalarType::Float32 => "Float32",
            ScalarType::Float64 => "Float64",
        }
    }
    /// Size of one value in bytes.
    pub fn size(self) -> usize {
        match self {
            ScalarType::Int8 | ScalarType::UInt8 => 1,
            ScalarType::Int16 | ScalarType::UInt16 => 2,
            ScalarType::Int32 | ScalarType::UInt32 | ScalarType::Float32 => 4,
            ScalarType::Int64 | ScalarType::UInt64 | ScalarType::Float64 => 8,
        }
    }
}

/// The values of a data array, stored in their file type so a round trip keeps `Int32` as `Int32`.
#[derive(Debug, Clone, PartialEq)]
pub enum ArrayValues {
    Int8(Vec<i8>),
    UInt8(Vec<u8>),
    Int16(Vec<i16>),
    UInt16(Vec<u16>),
    Int32(Vec<i32>),
    UInt32(Vec<u32>),
    Int64(Vec<i64>),
    UInt64(Vec<u64>),
    Float32(Vec<f32>),
    Float64(Vec<f64>),
}

macro_rules! for_each_values {
    ($v:expr, $x:ident => $body:expr) => {
        match $v {
            ArrayValues::Int8($x) => $body,
            ArrayValues::UInt8($x) => $body,
            ArrayValues::Int16($x) => $body,
            ArrayValues::UInt16($x) => $body,
            ArrayValues::Int32($x) => $body,
            ArrayValues::UInt32($x) => $body,
            ArrayValues::Int64($x) => $body,
            ArrayValues::UInt64($x) => $body,
            ArrayValues::Float32($x) => $body,
            ArrayValues::Float64($x) => $body,
        }
    };
}

impl ArrayValues {
    /// Number of scalar values (tuples × components).
    pub fn len(&self) -> usize {
        for_each_values!(self, x => x.len())
    }
    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The scalar type of the stored values.
    pub fn scalar_type(&self) -> ScalarType {
        match self {
            ArrayValues::Int8(_) => ScalarType::Int8,
            ArrayValues::UInt8(_) => ScalarType::UInt8,
            ArrayValues::Int16(_) => ScalarType::Int16,
            ArrayValues::UInt16(_) => ScalarType::UInt16,
            ArrayValues::Int32(_) => ScalarType::Int32,
            ArrayValues::UInt32(_) => ScalarType::UInt32,
            ArrayValues::Int64(_) => ScalarType::Int64,
            ArrayValues::UInt64(_) => ScalarType::UInt64,
            ArrayValues::Float32(_) => ScalarType::Float32,
            ArrayValues::Float64(_) => ScalarType::Float64,
        }
    }
    /// Value `i` widened to `f64` (exact for every type except 64-bit integers above 2^53).
    pub fn get_f64(&self, i: usize) -> f64 {
        for_each_values!(self, x => x[i] as f64)
    }
    /// Value `i` as `i64` (floats are truncated towards zero; callers that care check the type first).
    pub fn get_i64(&self, i: usize) -> i64 {
        for_each_values!(self, x => x[i] as i64)
    }
    /// All values widened to `f64`.
    pub fn to_f64_vec(&self) -> Vec<f64> {
        for_each_values!(self, x => x.iter().map(|&v| v as f64).collect())
    }
    /// All values as `i64`.
    pub fn to_i64_vec(&self) -> Vec<i64> {
        for_each_values!(self, x => x.iter().map(|&v| v as i64).collect())
    }
}

/// A named data array (point data or cell data).
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    /// The array name, e.g. `VertexIDs`, `u0`, `Material Id`.
    pub name: String,
    /// Components per tuple (1 for scalars, 3 for vectors).
    pub components: usize,
    /// The values, `tuples × components`, tuple-major.
    pub values: ArrayValues,
}

impl DataArray {
    /// A new array; `values.len()` must be a multiple of `components`.
    pub fn new(name: impl Into<String>, components: usize, values: ArrayValues) -> Self {
        DataArray { name: name.into(), components: components.max(1), values }
    }
    /// A scalar `Int32` array.
    pub fn int32(name: impl Into<String>, v: Vec<i32>) -> Self {
        Self::new(name, 1, ArrayValues::Int32(v))
    }
    /// A scalar `Float64` array.
    pub fn float64(name: impl Into<String>, v: Vec<f64>) -> Self {
        Self::new(name, 1, ArrayValues::Float64(v))
    }
    /// A 3-component `Float64` array from vectors.
    pub fn vectors(name: impl Into<String>, v: &[V3]) -> Self {
        Self::new(name, 3, ArrayValues::Float64(v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()))
    }
    /// Number of tuples.
    pub fn tuples(&self) -> usize {
        self.values.len() / self.components.max(1)
    }
}

/// An ordered set of named arrays attached to points or cells.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Attributes {
    /// Arrays in file order.
    pub arrays: Vec<DataArray>,
}

impl Attributes {
    /// The array called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&DataArray> {
        self.arrays.iter().find(|a| a.name == name)
    }
    /// Mutable access to the array called `name`.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut DataArray> {
        self.arrays.iter_mut().find(|a| a.name == name)
    }
    /// Insert or replace the array with the same name (keeps the position of a replaced array).
    pub fn set(&mut self, a: DataArray) {
        if let Some(x) = self.get_mut(&a.name) {
            *x = a;
        } else {
            self.arrays.push(a);
        }
    }
    /// True when no arrays are attached.
    pub fn is_empty(&self) -> bool {
        self.arrays.is_empty()
    }
}

/// How point coordinates were (or should be) stored in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoordType {
    /// 32-bit floats (VTK's default for segmentations and rings).
    Float32,
    /// 64-bit floats.
    #[default]
    Float64,
}

/// A triangle surface with optional polylines and vertices: the in-memory form of a `.vtp`/`.stl`
/// polydata. Cell data, when present, is ordered as VTK orders polydata cells: verts, lines, triangles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriSurface {
    /// Point coordinates \[mm\].
    pub points: Vec<P3>,
    /// Triangles, counter-clockwise = outward for closed surfaces.
    pub triangles: Vec<[u32; 3]>,
    /// Polylines (e.g. an annuloplasty ring), each a list of point indices.
    pub lines: Vec<Vec<u32>>,
    /// Vertex cells (point clouds), each a list of point indices.
    pub verts: Vec<Vec<u32>>,
    /// Point data.
    pub point_data: Attributes,
    /// Cell data, `verts.len() + lines.len() + triangles.len()` tuples.
    pub cell_data: Attributes,
    /// Coordinate type to use when writing.
    pub coord_type: CoordType,
}

/// A tetrahedral volume mesh. Tets are positively oriented: `(b-a)×(c-a)·(d-a) > 0`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TetMesh {
    /// Node coordinates \[mm\].
    pub points: Vec<P3>,
    /// Tetrahedra (4 node indices each, VTK order).
    pub tets: Vec<[u32; 4]>,
    /// Point data.
    pub point_data: Attributes,
    /// Cell data, one tuple per tet.
    pub cell_data: Attributes,
    /// Coordinate type to use when writing.
    pub coord_type: CoordType,
}

/// Cell kinds of an unstructured grid, with VTK cell type numbers in [`CellKind::vtk_type`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellKind {
    Vertex,
    Line,
    PolyLine,
    Triangle,
    Quad,
    Tetra,
    Hexahedron,
    Wedge,
    Pyramid,
    QuadraticTetra,
    QuadraticTriangle,
}

impl CellKind {
    /// The VTK cell type id.
    pub fn vtk_type(self) -> u8 {
        match self {
            CellKind::Vertex => 1,
            CellKind::PolyLine => 4,
            CellKind::Line => 3,
            CellKind::Triangle => 5,
            CellKind::Quad => 9,
            CellKind::Tetra => 10,
            CellKind::Hexahedron => 12,
            CellKind::Wedge => 13,
            CellKind::Pyramid => 14,
            CellKind::QuadraticTriangle => 22,
            CellKind::QuadraticTetra => 24,
        }
    }
    /// Kind from a VTK cell type id.
    pub fn from_vtk_type(t: u8) -> Option<CellKind> {
        Some(match t {
            1 => CellKind::Vertex,
            3 => CellKind::Line,
            4 => CellKind::PolyLine,
            5 => CellKind::Triangle,
            9 => CellKind::Quad,
            10 => CellKind::Tetra,
            12 => CellKind::Hexahedron,
            13 => CellKind::Wedge,
            14 => CellKind::Pyramid,
            22 => CellKind::QuadraticTriangle,
            24 => CellKind::QuadraticTetra,
            _ => return None,
        })
    }
    /// Fixed number of nodes, `None` for poly-lines.
    pub fn node_count(self) -> Option<usize> {
        Some(match self {
            CellKind::Vertex => 1,
            CellKind::Line => 2,
            CellKind::PolyLine => return None,
            CellKind::Triangle => 3,
            CellKind::Quad => 4,
            CellKind::Tetra => 4,
            CellKind::Hexahedron => 8,
            CellKind::Wedge => 6,
            CellKind::Pyramid => 5,
            CellKind::QuadraticTriangle => 6,
            CellKind::QuadraticTetra => 10,
        })
    }
}

/// A mixed-cell unstructured grid: the in-memory form of `.vtu`, legacy `UNSTRUCTURED_GRID` and UCD `.inp`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UnstructuredGrid {
    /// Node coordinates \[mm\].
    pub points: Vec<P3>,
    /// Cell kinds, one per cell.
    pub kinds: Vec<CellKind>,
    /// Connectivity offsets: cell `i` uses `connectivity[offsets[i]..offsets[i+1]]`; `offsets.len() == kinds.len()+1`.
    pub offsets: Vec<usize>,
    /// Flattened connectivity.
    pub connectivity: Vec<u32>,
    /// Point data.
    pub point_data: Attributes,
    /// Cell data.
    pub cell_data: Attributes,
    /// Coordinate type to use when writing.
    pub coord_type: CoordType,
}

impl UnstructuredGrid {
    /// Number of cells.
    pub fn num_cells(&self) -> usize {
        self.kinds.len()
    }
    /// Node indices of cell `i`.
    pub fn cell(&self, i: usize) -> &[u32] {
        &self.connectivity[self.offsets[i]..self.offsets[i + 1]]
    }
    /// Append one cell.
    pub fn push_cell(&mut self, kind: CellKind, nodes: &[u32]) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.kinds.push(kind);
        self.connectivity.extend_from_slice(nodes);
        self.offsets.push(self.connectivity.len());
    }
}

/// A 3-D image on a regular grid (`.vti`, legacy `STRUCTURED_POINTS`). Voxel `(i,j,k)` sits at
/// `origin + (i,j,k)·spacing`; values are x-fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageData {
    /// Position of voxel (0,0,0) \[mm\].
    pub origin: [f64; 3],
    /// Voxel spacing \[mm\].
    pub spacing: [f64; 3],
    /// Number of samples along x, y, z.
    pub dims: [usize; 3],
    /// Point data; the active scalars are the first array.
    pub point_data: Attributes,
}

impl ImageData {
    /// Linear index of voxel `(i,j,k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }
    /// Number of voxels.
    pub fn num_voxels(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
    /// The active scalars (first point-data array).
    pub fn scalars(&self) -> Option<&DataArray> {
        self.point_data.arrays.first()
    }
}

/// Anything a reader can return.
#[derive(Debug, Clone, PartialEq)]
pub enum Dataset {
    /// `.vtp`, `.stl`, legacy `POLYDATA`.
    PolyData(TriSurface),
    /// `.vtu`, `.pvtu` (merged), legacy `UNSTRUCTURED_GRID`, `.inp`.
    Unstructured(UnstructuredGrid),
    /// `.vti`, legacy `STRUCTURED_POINTS`.
    Image(ImageData),
}
