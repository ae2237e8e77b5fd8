//! Error classification, after embedded-hal's pattern: each backend has its own error type
//! (with whatever detail it can give) and maps it to a small, backend-independent
//! [`ErrorKind`] so generic code (the safety layer, the firmware loop) can react without
//! knowing the backend.

/// Backend-independent class of a HAL failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// No (new) sample arrived, or the transport could not accept a command, within the
    /// backend's blocking bound. Transient: try again next tick.
    Timeout,
    /// A packet arrived but its checksum did not match; it was dropped.
    Crc,
    /// A packet arrived with the wrong length, header or contents; it was dropped.
    Format,
    /// The link is down (socket closed, interface missing, peer gone).
    Disconnected,
    /// A value is outside what the backend or the wire can represent (e.g. a NaN command).
    OutOfRange,
    /// A sample arrived but is not newer than the last one delivered.
    Stale,
    /// A motor or the robot reported a fault.
    Fault,
    /// The configuration given at construction is invalid.
    InvalidConfig,
    /// Anything else.
    Other,
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            ErrorKind::Timeout => "timeout: no new sample / transport busy",
            ErrorKind::Crc => "checksum mismatch",
            ErrorKind::Format => "malformed packet",
            ErrorKind::Disconnected => "link disconnected",
            ErrorKind::OutOfRange => "value out of range",
            ErrorKind::Stale => "stale sample",
            ErrorKind::Fault => "device fault",
            ErrorKind::InvalidConfig => "invalid configuration",
            ErrorKind::Other => "other error",
        };
        f.write_str(s)
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ErrorKind {}

/// A HAL error: any debuggable type that can say which [`ErrorKind`] it is.
pub trait Error: core::fmt::Debug {
    /// The backend-independent class of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

/// Names the error type of a HAL implementation.
pub trait ErrorType {
    /// Error returned by the fallible methods.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}
