//! The command line's one error: a message for the user and the exit code it deserves — 2 for
//! a usage error (a wrong argument, an unreadable or invalid configuration), 1 for a failure
//! while running (a socket, a file, a process). The same failure gives the same code in every
//! command because every library error converts here the same way.

/// An error for the user: one line, and the exit code it deserves.
#[derive(Debug)]
pub enum Failure {
    /// What the user asked for is wrong (exit code 2).
    Usage(String),
    /// Something failed while running (exit code 1).
    Runtime(String),
}

impl Failure {
    /// A usage error (exit code 2).
    pub fn usage(message: impl std::fmt::Display) -> Self {
        Failure::Usage(message.to_string())
    }

    /// A failure while running (exit code 1).
    pub fn runtime(message: impl std::fmt::Display) -> Self {
        Failure::Runtime(message.to_string())
    }

    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            Failure::Usage(_) => 2,
            Failure::Runtime(_) => 1,
        }
    }

    /// The message.
    pub fn message(&self) -> &str {
        match self {
            Failure::Usage(m) | Failure::Runtime(m) => m,
        }
    }
}

impl From<robosoc_runtime::Error> for Failure {
    fn from(e: robosoc_runtime::Error) -> Self {
        if e.is_usage() {
            Failure::Usage(e.to_string())
        } else {
            Failure::Runtime(e.to_string())
        }
    }
}

impl From<robosoc_lab::Error> for Failure {
    fn from(e: robosoc_lab::Error) -> Self {
        if e.is_usage() {
            Failure::Usage(e.to_string())
        } else {
            Failure::Runtime(e.to_string())
        }
    }
}

impl From<robosoc_capture::Error> for Failure {
    fn from(e: robosoc_capture::Error) -> Self {
        Failure::Runtime(e.to_string())
    }
}

impl From<robosoc_analysis::Error> for Failure {
    fn from(e: robosoc_analysis::Error) -> Self {
        if e.is_usage() {
            Failure::Usage(e.to_string())
        } else {
            Failure::Runtime(e.to_string())
        }
    }
}

impl From<robosoc_vision::Error> for Failure {
    fn from(e: robosoc_vision::Error) -> Self {
        Failure::from(robosoc_runtime::Error::from(e))
    }
}

/// A usage error (exit code 2) from anything printable.
pub(crate) fn usage(message: impl std::fmt::Display) -> Failure {
    Failure::usage(message)
}

/// A failure while running (exit code 1) from anything printable.
pub(crate) fn runtime(message: impl std::fmt::Display) -> Failure {
    Failure::runtime(message)
}
