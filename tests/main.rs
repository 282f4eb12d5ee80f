//! The one integration-test binary: declares the test modules.
mod lang_model;
mod lang_vm;
mod robot;
