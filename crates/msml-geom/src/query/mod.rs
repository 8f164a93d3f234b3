//! Spatial queries: closest point, k nearest neighbours, inside test, normals.
