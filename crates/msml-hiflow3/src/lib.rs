//! `msml-hiflow3`: the HiFlow3 side of msml.
//!
//! * [`scene`] — the HiFlow3 scene XML (reader and writer).
//! * [`bcdata`] — the BC data XML (reader and writer).
//! * [`solve`] — the in-process solver driver (scene → `msml-fem` → result series).

pub mod bcdata;
pub mod scene;
mod xmltree;
pub mod exporter;
pub mod solve;
