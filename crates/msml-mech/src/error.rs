//! The model's one error type: a stable code, the MSML location and a message.

use msml_core::{Code, Coded, OperatorError};

use crate::model::Loc;

/// A scene that does not make a valid mechanical model (codes E701–E713, in msml-mech's block of the registry).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{loc}: {message}")]
pub struct MechError {
    /// Stable code.
    pub code: Code,
    /// Where the offending element or attribute was written.
    pub loc: Loc,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl Coded for MechError {
    fn code(&self) -> Code {
        self.code
    }
}

impl From<MechError> for OperatorError {
    fn from(e: MechError) -> OperatorError {
        OperatorError::domain(e.code, e.to_string())
    }
}
