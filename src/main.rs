//! The `tensile` binary: a thin shell over `tensile::cli`.
//!
//! The command runs on a thread with a large stack: expression trees are processed
//! recursively, and a generated network can hold expressions thousands of levels deep
//! (the parser stops text nested beyond its limits with a diagnostic).

/// Stack of the worker thread.
const STACK_BYTES: usize = 512 * 1024 * 1024;

fn main() {
    let worker = std::thread::Builder::new().stack_size(STACK_BYTES).spawn(tensile::cli::main);
    let code = match worker {
        Ok(handle) => handle.join().unwrap_or(101),
        Err(_) => tensile::cli::main(),
    };
    std::process::exit(code);
}
