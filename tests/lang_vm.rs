//! Tests of compile, vm and integrate.
