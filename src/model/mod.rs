//! model: AST to the flat Network (in progress).
pub mod network;
