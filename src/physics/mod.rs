//! physics (in progress).
