//! One error type for everything a user can get wrong: it names the file, line and
//! column where there is one, so the CLI and the app can print it as it stands.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// The file (or "<input>" for text handed over without a name).
    pub source: Option<String>,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub message: String,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn new(message: impl Into<String>) -> Self {
        Self { source: None, line: None, column: None, message: message.into() }
    }

    pub fn at(mut self, line: usize, column: Option<usize>) -> Self {
        self.line = Some(line);
        self.column = column;
        self
    }

    /// Attaches a file name unless one is already set.
    pub fn in_file(mut self, source: impl Into<String>) -> Self {
        if self.source.is_none() {
            self.source = Some(source.into());
        }
        self
    }

    pub fn from_json(err: &serde_json::Error) -> Self {
        // serde_json appends " at line L column C"; we report the position ourselves.
        let text = err.to_string();
        let message = match text.rfind(" at line ") {
            Some(i) => text[..i].to_string(),
            None => text,
        };
        let mut e = Error::new(message);
        if err.line() > 0 {
            e = e.at(err.line(), Some(err.column()));
        }
        e
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(s) = &self.source {
            write!(f, "{s}:")?;
        }
        if let Some(l) = self.line {
            write!(f, "{l}:")?;
            if let Some(c) = self.column {
                write!(f, "{c}:")?;
            }
        }
        if self.source.is_some() || self.line.is_some() {
            write!(f, " ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for Error {}

/// Reads a file for the loaders, turning I/O failures into messages that name it.
pub fn read_file(path: &std::path::Path, max_bytes: u64) -> Result<Vec<u8>> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| Error::new(io_message(&e)).in_file(&name))?;
    if meta.is_dir() {
        return Err(Error::new("is a directory, not a file").in_file(&name));
    }
    if meta.len() > max_bytes {
        return Err(
            Error::new(format!("file is {} bytes; the limit is {} bytes", meta.len(), max_bytes)).in_file(&name)
        );
    }
    std::fs::read(path).map_err(|e| Error::new(io_message(&e)).in_file(&name))
}

fn io_message(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => e.to_string(),
    }
}
