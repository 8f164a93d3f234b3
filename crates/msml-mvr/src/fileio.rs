//! File access for the operators, through `msml_geom::io`. Errors become located [`OperatorError::File`]s that
//! name the input port.

use std::path::Path;

use msml_core::OperatorError;
use msml_geom::io::{self, WriteOptions};
use msml_geom::{TetMesh, TriSurface};

/// Read a polydata file (segmentation or ring) for input `port`.
pub fn read_surface(port: &str, path: &Path) -> Result<TriSurface, OperatorError> {
    io::read_surface(path).map_err(|e| OperatorError::file(path, format!("input `{port}`: {e}")))
}

/// Read a tetrahedral mesh (`.vtk`, `.vtu`, `.inp`) for input `port`; non-tet cells (e.g. the facets of a `.inp`)
/// are dropped.
pub fn read_tet_mesh(port: &str, path: &Path) -> Result<TetMesh, OperatorError> {
    io::read_tet_mesh_lenient(path).map_err(|e| OperatorError::file(path, format!("input `{port}`: {e}")))
}

/// Write a polydata file (format by extension) with the default write options.
pub fn write_surface(path: &Path, s: &TriSurface) -> Result<(), OperatorError> {
    io::write_surface(path, s, &WriteOptions::default()).map_err(|e| OperatorError::file(path, e))
}
