//! integrate (in progress).
