//! The crate's one error type. Every variant names what was wrong (a file and line, a field,
//! a joint) and, where it helps, how to fix it, so a user never has to read our source to
//! understand a refusal.

use std::path::PathBuf;

/// Everything that can go wrong in `inhand`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read at all.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file we tried to read.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },

    /// An output file (a trajectory, a plot, a dump) could not be created or written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file we tried to write.
        path: PathBuf,
        /// What the operating system (or the encoder) said.
        #[source]
        source: std::io::Error,
    },

    /// A mesh file (OBJ, STL) is malformed: truncated, bad indices, NaN coordinates, ...
    #[error("{}{}: {reason}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    MeshFormat {
        /// The mesh file.
        path: PathBuf,
        /// 1-based line of a text format, when known.
        line: Option<usize>,
        /// What is wrong and, where possible, how to fix it.
        reason: String,
    },

    /// A mesh is well formed but unusable for what it was asked to do (e.g. signed distances
    /// need a closed, consistently wound, outward mesh).
    #[error("mesh {name}: {reason}")]
    MeshTopology {
        /// The mesh's name (usually its file).
        name: String,
        /// What is wrong: open / non-manifold / inconsistent edge counts, inward orientation.
        reason: String,
    },

    /// A URDF file is malformed or describes an impossible tree.
    #[error("{}{}: {reason}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// 1-based line of the offending element, when known.
        line: Option<usize>,
        /// What is wrong and how to fix it.
        reason: String,
    },

    /// A file referenced from another one does not exist.
    #[error("{}: referenced from {referenced_by} does not exist{hint}", path.display())]
    MissingFile {
        /// The path that was looked for (after resolving `package://` and relative paths).
        path: PathBuf,
        /// Who named it, e.g. "hand.urdf:42 (link 'index_tip' visual mesh)".
        referenced_by: String,
        /// Extra advice, e.g. which package search paths were tried.
        hint: String,
    },

    /// An argument or measurement field is out of range: a joint vector of the wrong length,
    /// a NaN or out-of-limit joint, zero particles, an unknown sensor name, time going back.
    #[error("{field}: {reason}")]
    InvalidInput {
        /// The field, flag or argument, e.g. "joint 'index_0'" or "--particles".
        field: String,
        /// What is wrong and what would be accepted.
        reason: String,
    },

    /// The GPU path failed: no adapter, a lost device, a failed map, a traversal overflow.
    #[error("gpu: {0}")]
    Gpu(String),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidInput {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::Write`].
    pub fn write(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Write {
            path: path.into(),
            source,
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
