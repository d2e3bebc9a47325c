//! ogm-mesh (work in progress).
