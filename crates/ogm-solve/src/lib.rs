//! ogm-solve (work in progress).
