//! Embedding tensile: robot runs through the library API, with no command line.
//!
//! 1. One 10 s coupled run of a controller (default `cdn/controllers/reactive.cdn`): made
//!    from a `SimSpec`, stepped, queried every simulated second (`Session::value` of plant
//!    columns and controller variables), finished into an `Outcome`.
//! 2. A loop of 20 runs over ONE loaded and compiled controller, each on another random
//!    terrain (`random:K`): the controller is loaded once and compiled on the first run; the
//!    19 others reuse the program (only their `| in` start values differ).
//! 3. For comparison, the same 20 runs as 20 `tensile sim` processes (when the binary is
//!    found beside this example, as after `cargo build --release --examples`), each loading
//!    and compiling the controller again and writing its output folder.
//!
//! Run from the repository root:
//!
//! ```text
//! cargo run --release --example embed            # 20 runs of 2 s
//! cargo run --release --example embed -- --quick # 20 runs of 0.5 s
//! cargo run --release --example embed -- cdn/controllers/hopf_cpg.cdn   # another controller
//! ```

use std::sync::Arc;
use std::time::Instant;
use tensile::session::{Controller, Session, SimSpec};

const RUNS: usize = 20;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let controller = std::env::args().skip(1).find(|a| a.ends_with(".cdn"));
    let controller = controller.as_deref().unwrap_or("cdn/controllers/reactive.cdn");
    let seconds = if quick { 0.5 } else { 2.0 };
    if let Err(e) = one_run(controller, if quick { 2.0 } else { 10.0 }) {
        eprintln!("embed: {e}");
        std::process::exit(1);
    }
    let in_process = match many_runs(controller, seconds) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("embed: {e}");
            std::process::exit(1);
        }
    };
    match processes(controller, seconds) {
        Some(t) => println!(
            "{RUNS} `tensile sim` processes: {:.1} ms per run; the library loop is {:.2}x cheaper per run",
            t * 1e3,
            t / in_process
        ),
        None => println!("(no tensile binary beside this example: build it with `cargo build --release`)"),
    }
}

/// A 10 s run, queried every simulated second.
fn one_run(controller: &str, duration: f64) -> Result<(), String> {
    let spec = SimSpec { duration, ..SimSpec::controller(controller) };
    let mut session = Session::new(&spec).map_err(|f| f.render(false))?;
    for w in session.warnings() {
        eprintln!("warning: {}", w.message);
    }
    while session.progress().0 < session.progress().1 {
        session.run_for(1.0).map_err(|f| f.error.to_string())?;
        let x = session.value("com.x").unwrap_or(f64::NAN);
        let tension = session.value("string0.tension").unwrap_or(f64::NAN);
        println!("t = {:5.2} s   com.x = {x:7.3} m   string0.tension = {tension:7.2} N", session.time());
    }
    let out = session.finish();
    println!(
        "{duration} s: {:.2} m at {:.3} m/s, {} rows x {} columns recorded",
        out.summary.distance,
        out.summary.mean_speed,
        out.trace.rows(),
        out.trace.columns.len()
    );
    Ok(())
}

/// 20 runs over one controller; returns the wall time per run, s.
fn many_runs(path: &str, seconds: f64) -> Result<f64, String> {
    let t0 = Instant::now();
    let controller = Arc::new(Controller::load(path.as_ref(), &[], &[]).map_err(|f| f.render(false))?);
    let mut distances = Vec::new();
    for k in 1..=RUNS {
        let spec = SimSpec { duration: seconds, terrain: Some(format!("random:{k}")), ..SimSpec::controller(path) };
        let mut session = Session::with_controller(&spec, &controller).map_err(|f| f.render(false))?;
        session.run();
        distances.push(session.finish().summary.distance);
    }
    let per_run = t0.elapsed().as_secs_f64() / RUNS as f64;
    let mean = distances.iter().sum::<f64>() / RUNS as f64;
    println!(
        "{RUNS} runs of {seconds} s over one compiled controller: {:.1} ms per run (mean distance {mean:.2} m)",
        per_run * 1e3
    );
    Ok(per_run)
}

/// The same runs as `tensile sim` processes; the wall time per run, s (None without the binary).
fn processes(controller: &str, seconds: f64) -> Option<f64> {
    let exe = std::env::current_exe().ok()?;
    let bin = exe.parent()?.parent()?.join("tensile");
    if !bin.is_file() {
        return None;
    }
    let out = std::env::temp_dir().join(format!("tensile-embed-{}", std::process::id()));
    let t0 = Instant::now();
    for k in 1..=RUNS {
        let status = std::process::Command::new(&bin)
            .args(["sim", controller, "-q", "--duration", &seconds.to_string(), "--terrain", &format!("random:{k}")])
            .arg("-o")
            .arg(&out)
            .status()
            .ok()?;
        if !status.success() {
            return None;
        }
    }
    let per_run = t0.elapsed().as_secs_f64() / RUNS as f64;
    let _ = std::fs::remove_dir_all(&out);
    Some(per_run)
}
