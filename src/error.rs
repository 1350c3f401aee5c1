//! The front-end's error: a context chain (file names, flags) ending in a cause, displayed
//! `context: cause`, and the [`Result`] alias that carries it.
//!
//! Any `std::error::Error` converts into it with `?`; [`Error::context`] puts a line in front.
//! The command line prints it as `morphmatch: context: cause` and maps it to an exit code
//! (the `cli` module).

/// A result whose error is [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A command's failure: a context chain ending in a cause, displayed `context: cause`.
#[derive(Debug)]
pub struct Error {
    context: Vec<String>,
    cause: Box<dyn std::error::Error + Send + Sync>,
}

impl Error {
    /// An error from its cause.
    pub fn new(cause: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Error {
            context: Vec::new(),
            cause: cause.into(),
        }
    }

    /// Add a context line in front (e.g. a file name).
    pub fn context(mut self, c: impl Into<String>) -> Self {
        self.context.insert(0, c.into());
        self
    }

    /// The cause.
    pub fn cause(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.cause
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for c in &self.context {
            write!(f, "{c}: ")?;
        }
        write!(f, "{}", self.cause)
    }
}

impl<E: std::error::Error + Send + Sync + 'static> From<E> for Error {
    fn from(e: E) -> Self {
        Error::new(e)
    }
}
