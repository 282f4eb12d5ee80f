//! cli/signal: SIGINT, SIGTERM and SIGHUP during a long run.
//!
//! Owns: the one process-wide handler (installed on first use). The first signal sets the
//! flag a `Session` polls after each step (`Session::stop_when`), so the run stops at the end
//! of the current step and writes what it has, marked partial and interrupted; a second
//! signal exits at once with code 130.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// The exit code of an interrupted command (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: i32 = 130;

/// The flag the first signal sets (the handler is installed on the first call). When no
/// handler can be installed the flag simply never becomes true.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        let _ = ctrlc::set_handler(move || {
            if set.swap(true, Ordering::SeqCst) {
                std::process::exit(EXIT_INTERRUPTED);
            }
            eprintln!(
                "\ntensile: interrupted; finishing the step (or the study's runs) in progress and writing what is done (again to quit at once)"
            );
        });
        flag
    })
    .clone()
}

/// The error that ends an interrupted command (exit code [`EXIT_INTERRUPTED`]): what was
/// kept and where.
#[derive(Debug, thiserror::Error)]
#[error("interrupted {0}")]
pub struct Interrupted(pub String);

impl Interrupted {
    /// A run stopped at `t` seconds whose output so far is at `path`.
    pub fn at(t: f64, path: &std::path::Path) -> Interrupted {
        Interrupted(format!("at t = {t:.3} s; the run so far is in {}", path.display()))
    }
}
