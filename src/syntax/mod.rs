//! syntax (in progress).
