//! ogm-io (work in progress).
