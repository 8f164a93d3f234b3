//! Mesh validation as a printable report.
