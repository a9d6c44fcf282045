//! Where a Mitsuba scene's problems are: every element and attribute carries its file,
//! line and column, and each error about it is a [`ParseError`] there.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::ParseError;

/// A place in one of the scene's XML files (1-based line and column).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loc {
    pub file: Arc<PathBuf>,
    pub line: usize,
    pub col: usize,
}

impl Loc {
    /// The directory the file lies in (relative file names in it are resolved there).
    pub fn dir(&self) -> &Path {
        self.file.parent().unwrap_or(Path::new("."))
    }

    /// An error at this place.
    pub fn error(&self, msg: impl Into<String>) -> anyhow::Error {
        anyhow::Error::new(ParseError::new(self.file.as_path(), self.line, self.col, msg))
    }

    /// The element's plugin type is outside what photonlab reads: names it and lists the
    /// supported ones.
    pub fn unsupported(&self, what: &str, ty: &str, supported: &[&str]) -> anyhow::Error {
        self.error(format!("unsupported {what} type `{ty}` (photonlab reads the {what} types: {})", supported.join(", ")))
    }

    /// `file:line:col`, for warnings.
    pub fn short(&self) -> String {
        format!("{}:{}:{}", self.file.display(), self.line, self.col)
    }
}
