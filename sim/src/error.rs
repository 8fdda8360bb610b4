//! Errors of the files a run reads and writes. Each names the file and says why; the cause, if
//! any, is the error's `source`, not repeated in its message (print chains with [`report`]).

use std::path::{Path, PathBuf};

/// A rig, workpiece or parameter file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file could not be read.
    #[error("{file}: cannot read")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown key or a wrong type (the cause carries line, column, key).
    #[error("{file}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's error.
        #[source]
        source: toml::de::Error,
    },
    /// An SVG drawing that cannot be read as a workpiece (not XML, no path).
    #[error("{file}: {what}")]
    Svg {
        /// The file.
        file: String,
        /// What is wrong with it.
        what: String,
    },
    /// A value out of range or a geometry that cannot be simulated.
    #[error("{file}: {field} = {value}: {reason}")]
    Invalid {
        /// The file.
        file: String,
        /// The key or segment concerned.
        field: String,
        /// The refused value.
        value: String,
        /// Why.
        reason: String,
    },
}

/// A recording (CSV or `.rrd`) that cannot be created or written. What was written before the
/// error stays in the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The file exists; recordings never overwrite.
    #[error("{}: already exists; choose another name or remove it", path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// The folder to record into is missing or not a folder.
    #[error("{}: not a folder", path.display())]
    NotAFolder {
        /// The folder.
        path: PathBuf,
    },
    /// The file cannot be created (missing folder, no permission).
    #[error("{}: cannot create", path.display())]
    Create {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A write failed (full disk, file gone).
    #[error("{}: write failed", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The Rerun encoder refused or failed.
    #[error("{}: Rerun recording failed", path.display())]
    Rerun {
        /// The file (or viewer address).
        path: PathBuf,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl RecordError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Exists { path }
            | Self::NotAFolder { path }
            | Self::Create { path, .. }
            | Self::Write { path, .. }
            | Self::Rerun { path, .. } => path,
        }
    }
}

/// The error and its causes on one line, joined by ": " (continuation lines of a cause, such as
/// the TOML parser's snippet, are indented). What the command line and the window show.
pub fn report(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(c.to_string().trim_end().replace('\n', "\n    ").as_str());
        cause = c.source();
    }
    out
}

pub(crate) fn invalid(
    file: &str,
    field: impl Into<String>,
    value: impl ToString,
    reason: impl Into<String>,
) -> FileError {
    FileError::Invalid {
        file: file.to_string(),
        field: field.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Parses TOML text into `T`; `file` names it in errors.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<T, FileError> {
    toml::from_str(text).map_err(|source| FileError::Parse {
        file: file.to_string(),
        source,
    })
}

/// Reads a text file; `file` names it in errors.
pub(crate) fn read(path: &Path) -> Result<(String, String), FileError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((file, text)),
        Err(source) => Err(FileError::Io { file, source }),
    }
}
