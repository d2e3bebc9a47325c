//! End-to-end tests of the `ogm` command.
