//! Test support shared by the integration tests.

pub mod grid;
pub mod nist;
