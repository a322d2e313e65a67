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
            e = e.at(err.line(), Some(err.column().max(1)));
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

/// Bytes handed over without a path (the app, the JS API) held to the same
/// size limit as a file read by `read_file`, with the same message.
pub fn check_size(bytes: &[u8], max_bytes: u64, limit: &str, name: &str) -> Result<()> {
    match bytes.len() as u64 {
        n if n > max_bytes => Err(too_big(n, max_bytes, limit).in_file(name)),
        _ => Ok(()),
    }
}

/// "file is N bytes; the limit is M bytes (LIMIT)".
fn too_big(n: u64, max_bytes: u64, limit: &str) -> Error {
    Error::new(format!("file is {n} bytes; the limit is {max_bytes} bytes ({limit})"))
}

/// Reads a file for the loaders, at most `max_bytes` of it (`limit` names the
/// limit in the message), turning I/O failures into messages that name it.
/// Reads through `take`, so a device or pipe that never ends cannot hang us.
pub fn read_file(path: &std::path::Path, max_bytes: u64, limit: &str) -> Result<Vec<u8>> {
    use std::io::Read;
    let name = path.display().to_string();
    let unreadable = |e: std::io::Error| Error::new(format!("cannot read: {}", os_message(&e))).in_file(&name);
    let meta = std::fs::metadata(path).map_err(unreadable)?;
    if meta.is_dir() {
        return Err(Error::new("is a directory, not a file").in_file(&name));
    }
    let too_big = |n: u64| too_big(n, max_bytes, limit).in_file(&name);
    if meta.len() > max_bytes {
        return Err(too_big(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(unreadable)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes + 1).read_to_end(&mut bytes).map_err(unreadable)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// The OS error as a phrase: "no such file or directory (os error 2)".
fn os_message(e: &std::io::Error) -> String {
    let text = e.to_string();
    let mut chars = text.chars();
    match chars.next() {
        Some(c) => c.to_lowercase().chain(chars).collect(),
        None => "unknown I/O error".into(),
    }
}
