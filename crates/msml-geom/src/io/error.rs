//! The error type of every reader and writer.

use std::path::{Path, PathBuf};

/// What went wrong while reading or writing a geometry file.
///
/// Every variant names the file and says what is wrong; ascii formats add the 1-based line number.
/// [`GeomError::code`] gives a stable machine-readable code per variant (for logs and tests).
#[derive(Debug, thiserror::Error)]
pub enum GeomError {
    /// The operating system refused to open, read or write the file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file extension (or the content) names no format this crate knows.
    #[error("{}: unknown file format ({what})", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Why it is not recognised.
        what: String,
    },
    /// The text does not follow the format's grammar (bad XML, non-numeric value, missing keyword …).
    #[error("{}{}: {msg}", path.display(), line_suffix(*line))]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number, when known.
        line: Option<usize>,
        /// What is wrong.
        msg: String,
    },
    /// The file ends before all declared data was read.
    #[error("{}: file is truncated: {msg}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What was being read.
        msg: String,
    },
    /// A data array holds a different number of values than the piece declares.
    #[error("{}: DataArray '{array}' expects {expected} values, found {found}", path.display())]
    ArraySize {
        /// The file.
        path: PathBuf,
        /// Array name (`Points`, `connectivity`, `VertexIDs` …).
        array: String,
        /// Values implied by the declared counts.
        expected: usize,
        /// Values actually present.
        found: usize,
    },
    /// A count in a header disagrees with the data that follows (e.g. a UCD header says 16 cells, 17 follow).
    #[error("{}{}: header declares {declared} {what}, but {found} follow", path.display(), line_suffix(*line))]
    CountMismatch {
        /// The file.
        path: PathBuf,
        /// 1-based line of the first surplus / missing entry, when known.
        line: Option<usize>,
        /// What was counted (`cells`, `nodes`).
        what: String,
        /// The count in the header.
        declared: usize,
        /// The count found.
        found: usize,
    },
    /// Invalid base64 text in a binary data array.
    #[error("{}: DataArray '{array}': invalid base64: {msg}", path.display())]
    Base64 {
        /// The file.
        path: PathBuf,
        /// Array name.
        array: String,
        /// Decoder message.
        msg: String,
    },
    /// A zlib block that does not inflate (or inflates to the wrong size).
    #[error("{}: DataArray '{array}': bad zlib stream: {msg}", path.display())]
    Zlib {
        /// The file.
        path: PathBuf,
        /// Array name.
        array: String,
        /// What is wrong.
        msg: String,
    },
    /// A cell refers to a point that does not exist.
    #[error("{}{}: {entity} refers to point {index}, but there are only {count} points", path.display(), line_suffix(*line))]
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// 1-based line, for ascii formats.
        line: Option<usize>,
        /// The referring entity, e.g. `cell 17` or `triangle 3`.
        entity: String,
        /// The bad index.
        index: i64,
        /// Number of points.
        count: usize,
    },
    /// A valid file whose content this crate does not support (cell type, data type, polyhedra …).
    #[error("{}: unsupported: {msg}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        msg: String,
    },
    /// The data set is of another kind than the caller asked for (e.g. an image where a tet mesh was expected,
    /// or a triangle in a file read as a pure tet mesh).
    #[error("{}: expected {expected}, found {found}", path.display())]
    WrongKind {
        /// The file.
        path: PathBuf,
        /// What the caller asked for.
        expected: String,
        /// What the file holds.
        found: String,
    },
    /// In-memory data that cannot be written as it is (inconsistent array length, index out of range …).
    #[error("{}: cannot write: {msg}", path.display())]
    InvalidData {
        /// The target file.
        path: PathBuf,
        /// What is inconsistent.
        msg: String,
    },
}

fn line_suffix(line: Option<usize>) -> String {
    match line {
        Some(l) => format!(":{l}"),
        None => String::new(),
    }
}

impl GeomError {
    /// A stable code per variant, `geom.io.*`.
    pub fn code(&self) -> &'static str {
        match self {
            GeomError::Io { .. } => "geom.io.os",
            GeomError::UnknownFormat { .. } => "geom.io.unknown_format",
            GeomError::Parse { .. } => "geom.io.parse",
            GeomError::Truncated { .. } => "geom.io.truncated",
            GeomError::ArraySize { .. } => "geom.io.array_size",
            GeomError::CountMismatch { .. } => "geom.io.count_mismatch",
            GeomError::Base64 { .. } => "geom.io.base64",
            GeomError::Zlib { .. } => "geom.io.zlib",
            GeomError::IndexOutOfRange { .. } => "geom.io.index_out_of_range",
            GeomError::Unsupported { .. } => "geom.io.unsupported",
            GeomError::WrongKind { .. } => "geom.io.wrong_kind",
            GeomError::InvalidData { .. } => "geom.io.invalid_data",
        }
    }
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            GeomError::Io { path, .. }
            | GeomError::UnknownFormat { path, .. }
            | GeomError::Parse { path, .. }
            | GeomError::Truncated { path, .. }
            | GeomError::ArraySize { path, .. }
            | GeomError::CountMismatch { path, .. }
            | GeomError::Base64 { path, .. }
            | GeomError::Zlib { path, .. }
            | GeomError::IndexOutOfRange { path, .. }
            | GeomError::Unsupported { path, .. }
            | GeomError::WrongKind { path, .. }
            | GeomError::InvalidData { path, .. } => path,
        }
    }
}

/// 1-based line number of byte offset `pos` in `bytes` (only computed when an error is reported).
pub(crate) fn line_of(bytes: &[u8], pos: usize) -> usize {
    let pos = pos.min(bytes.len());
    1 + bytes[..pos].iter().filter(|&&b| b == b'\n').count()
}
