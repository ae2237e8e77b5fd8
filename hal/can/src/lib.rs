//! MIT-mode CAN motor protocol over embedded-can frames, and a SocketCAN backend.
#![warn(missing_docs)]
