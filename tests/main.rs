//! The one integration-test binary: declares the test modules.
mod cli;
mod common;
mod controllers;
mod docs;
mod examples;
mod house;
mod lang_builtins;
mod lang_full;
mod lang_model;
mod lang_objects;
mod lang_runtime;
mod lang_vm;
mod plot;
mod repro;
mod robot;
mod ui;
mod view;
