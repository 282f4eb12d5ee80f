//! The one integration-test binary: declares the test modules.
