//! The one integration-test binary: declares the test modules.
mod lang_vm;
mod robot;
