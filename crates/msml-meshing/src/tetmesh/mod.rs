//! Tetrahedral volume meshing of closed surfaces (in progress).
