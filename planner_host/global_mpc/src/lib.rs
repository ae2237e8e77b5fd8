//! Global team MPC: the payload's safe trajectory with obstacle barriers.
#![warn(missing_docs)]
