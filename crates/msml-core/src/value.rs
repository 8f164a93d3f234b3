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
    /// `float` (in serde form, e.g. cache records, non-finite values are the strings `NaN`, `Infinity`,
    /// `-Infinity`, so that they round-trip).
    Float(#[serde(with = "non_finite_as_text")] f64),
    /// `str` / `string`.
    Str(String),
    /// `ListF` / `vector.float` (non-finite entries as for `Float`).
    ListF(#[serde(with = "non_finite_as_text::list")] Vec<f64>),
    /// `ListI` / `vector.int`.
    ListI(Vec<i64>),
    /// Any file type (`vtk`, `vtp`, `vtu`, `vti`, `inp`, `stl`, `txt`, …): an absolute path.
    File(PathBuf),
    /// A time series of result files (a scene output such as `<displacement id=…/>`), in step order.
    Series(Vec<PathBuf>),
}

/// JSON has no NaN or infinity (serde_json writes `null`, which does not read back as a float): write them as
/// text and accept both forms when reading.
mod non_finite_as_text {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    fn to_repr(x: f64) -> Repr {
        if x.is_finite() {
            Repr::Number(x)
        } else if x.is_nan() {
            Repr::Text("NaN".into())
        } else if x > 0.0 {
            Repr::Text("Infinity".into())
        } else {
            Repr::Text("-Infinity".into())
        }
    }

    fn from_repr<E: serde::de::Error>(r: Repr) -> Result<f64, E> {
        match r {
            Repr::Number(x) => Ok(x),
            Repr::Text(t) => match t.as_str() {
                "NaN" => Ok(f64::NAN),
                "Infinity" => Ok(f64::INFINITY),
                "-Infinity" => Ok(f64::NEG_INFINITY),
                other => Err(E::custom(format!("`{other}` is not a number"))),
            },
        }
    }

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        to_repr(*x).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        from_repr(Repr::deserialize(d)?)
    }

    pub mod list {
        use super::*;

        pub fn serialize<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(xs.iter().map(|&x| to_repr(x)))
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            Vec::<Repr>::deserialize(d)?.into_iter().map(from_repr).collect()
        }
    }
}
