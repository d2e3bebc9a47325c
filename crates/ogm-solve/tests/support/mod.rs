//! Test support shared by the integration tests.

pub mod grid;
pub mod meshlike;
pub mod nist;
