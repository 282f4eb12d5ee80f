//! The one integration-test binary: declares the test modules.
mod cli;
mod controllers;
mod examples;
mod house;
mod lang_builtins;
mod lang_full;
mod lang_model;
mod lang_objects;
mod lang_runtime;
mod lang_vm;
mod repro;
mod robot;
mod ui;
