//! `msml-core`: everything MSML that is not a concrete operator.
//!
//! Model (alphabet, scene, workflow, environment) with source spans, XML reading, logical and physical types and
//! converters, `${id}` references, the operator DAG, checks and diagnostics, exporter feature declarations, the
//! scheduler, the content-addressed cache and the manifest, and the operator SDK ([`operator`]).
//! It knows no concrete operator and no file format beyond XML.

pub mod exporter;
pub mod operator;
pub mod plan;
pub mod scene;
pub mod value;

pub use exporter::{ExportContext, Exporter, ExporterRegistration, FeatureSet};
pub use operator::{Operator, OperatorError, OperatorRegistration, TaskContext};
pub use plan::{Binding, Plan, PlannedTask, Span};
pub use value::Value;

#[doc(hidden)]
pub use inventory;
