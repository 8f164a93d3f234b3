//! File access for the meshing operators: thin wrappers over `msml_geom::io` with the default write options
//! (binary, zlib), returning printable errors that already name the file.

use std::path::Path;

use msml_geom::io::{self, WriteOptions};
use msml_geom::{ImageData, TetMesh, TriSurface, UnstructuredGrid};

/// Read a triangle surface (`.vtp`, `.vtk`, `.stl`).
pub fn read_surface(path: &Path) -> Result<TriSurface, String> {
    io::read_surface(path).map_err(|e| e.to_string())
}
/// Read a 3-D image (`.vti`, legacy `.vtk`).
pub fn read_image(path: &Path) -> Result<ImageData, String> {
    io::read_image(path).map_err(|e| e.to_string())
}
/// Read an unstructured grid (`.vtu`, legacy `.vtk`, `.inp`).
pub fn read_unstructured(path: &Path) -> Result<UnstructuredGrid, String> {
    io::read_grid(path).map_err(|e| e.to_string())
}
/// Write a surface, format by extension.
pub fn write_surface(s: &TriSurface, path: &Path) -> Result<(), String> {
    io::write_surface(path, s, &WriteOptions::default()).map_err(|e| e.to_string())
}
/// Write a tet mesh, format by extension.
pub fn write_tet_mesh(m: &TetMesh, path: &Path) -> Result<(), String> {
    io::write_tet_mesh(path, m, &WriteOptions::default()).map_err(|e| e.to_string())
}
/// Write an unstructured grid, format by extension.
pub fn write_unstructured(g: &UnstructuredGrid, path: &Path) -> Result<(), String> {
    io::write_grid(path, g, &WriteOptions::default()).map_err(|e| e.to_string())
}
