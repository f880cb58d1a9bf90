//! The league crate's error: datagrams that do not decode, addresses and settings that are
//! wrong, sockets that cannot be opened.

/// Why a league message or socket could not be used.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A datagram that is not the message it should be (dropped and counted by the loops).
    #[error("malformed {message}: {source}")]
    Malformed {
        /// The message expected (`FIRASim Environment`, `SSL_WrapperPacket`, …).
        message: &'static str,
        /// The decoder's reason.
        source: prost::DecodeError,
    },
    /// A message that decodes but carries nothing usable.
    #[error("{0}")]
    Empty(&'static str),
    /// An address, colour or setting that is wrong; the message names it (a usage error).
    #[error("{0}")]
    Invalid(String),
    /// A socket could not be opened.
    #[error("{what}: {source}")]
    Socket {
        /// Which socket.
        what: String,
        /// The system's reason.
        source: std::io::Error,
    },
}

impl Error {
    /// A decoding failure of `message`.
    pub fn malformed(message: &'static str) -> impl FnOnce(prost::DecodeError) -> Self {
        move |source| Error::Malformed { message, source }
    }

    /// A socket failure of `what`.
    pub fn socket(what: impl Into<String>, source: std::io::Error) -> Self {
        Error::Socket {
            what: what.into(),
            source,
        }
    }

    /// True for errors in what the user asked for (an address or a setting).
    pub fn is_usage(&self) -> bool {
        matches!(self, Error::Invalid(_))
    }
}

/// The result of a league operation.
pub type Result<T, E = Error> = std::result::Result<T, E>;
