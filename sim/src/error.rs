//! Errors of the files the rig reads.

/// A rig or workpiece file that cannot be used. Messages name the file, the place and why.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {cause}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// Not valid TOML, an unknown key or a wrong type (the message carries line and column).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message, with line, column and key.
        message: String,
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

pub(crate) fn parse<T: serde::de::DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<T, FileError> {
    toml::from_str(text).map_err(|e| FileError::Parse {
        file: file.to_string(),
        message: e.to_string().trim_end().replace('\n', "\n    "),
    })
}
