//! Errors of loading calibrations and system files. Every error names the file, the line
//! (where the format has one), the key path, the problem and what to do about it.

use std::fmt;
use std::path::PathBuf;

/// Where in a file a problem is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileLocation {
    /// The file (as given by the user or resolved from a system file).
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<u64>,
}

impl fmt::Display for FileLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}", self.file.display(), l),
            None => write!(f, "{}", self.file.display()),
        }
    }
}

/// A calibration or system file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The file could not be read at all.
    #[error("{}: cannot read the file: {source} — check the path", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid YAML/TOML syntax.
    #[error("{at}: {message} — fix the syntax at that line")]
    Syntax { at: FileLocation, message: String },
    /// A key is missing, has the wrong type or an invalid value.
    #[error("{at}: key `{key}`: {problem} — {fix}")]
    Invalid {
        at: FileLocation,
        key: String,
        problem: String,
        fix: String,
    },
}

impl CalibrationError {
    /// Shorthand for [`CalibrationError::Invalid`].
    pub fn invalid(
        file: &std::path::Path,
        line: Option<u64>,
        key: impl Into<String>,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> Self {
        CalibrationError::Invalid {
            at: FileLocation {
                file: file.to_path_buf(),
                line,
            },
            key: key.into(),
            problem: problem.into(),
            fix: fix.into(),
        }
    }
}

/// 1-based line of byte offset `byte` in `text`.
pub fn line_at(text: &str, byte: usize) -> u64 {
    text.as_bytes()[..byte.min(text.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count() as u64
        + 1
}

/// Read a file as text, naming it on failure.
pub fn read_text(path: &std::path::Path) -> Result<String, CalibrationError> {
    crate::bundled::read_to_string(path).map_err(|e| CalibrationError::Io {
        file: path.to_path_buf(),
        source: e,
    })
}

/// Deserialize TOML text; syntax and schema errors carry the file and line.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &std::path::Path,
) -> Result<T, CalibrationError> {
    toml::from_str(text).map_err(|e| CalibrationError::Syntax {
        at: FileLocation {
            file: path.to_path_buf(),
            line: e.span().map(|s| line_at(text, s.start)),
        },
        message: e.message().trim().to_string(),
    })
}
