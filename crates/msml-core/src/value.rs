//! Runtime values that flow along DAG edges.

use std::path::PathBuf;

/// A value bound to an operator port or parameter, already converted to the slot's physical type.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "type", content = "value")]
pub enum Value {
    /// `bool`.
    Bool(bool),
    /// `int`.
    Int(i64),
    /// `uint`.
    UInt(u64),
    /// `float`.
    Float(f64),
    /// `str` / `string`.
    Str(String),
    /// `ListF` / `vector.float`.
    ListF(Vec<f64>),
    /// `ListI` / `vector.int`.
    ListI(Vec<i64>),
    /// Any file type (`vtk`, `vtp`, `vtu`, `vti`, `inp`, `stl`, `txt`, …): an absolute path.
    File(PathBuf),
    /// A time series of result files (a scene output such as `<displacement id=…/>`), in step order.
    Series(Vec<PathBuf>),
}
