//! fuzz/minimize: shrinking a failing case a little before it is kept.
//!
//! Removes chunks of lines of the mutated file (halves, quarters, ... down to single lines),
//! then shortens very long lines, keeping every removal after which the case still fails with
//! the same signature. Bounded by a number of runs and a wall-clock budget (a timeout costs a
//! full timeout per try, so those get only a few tries).

use super::cases::Case;
use super::exec::{Outcome, Runner};
use super::signature;
use std::path::Path;
use std::time::{Duration, Instant};

fn lines(b: &[u8]) -> Vec<Vec<u8>> {
    b.split_inclusive(|&c| c == b'\n').map(<[u8]>::to_vec).collect()
}

/// The smallest case found that still fails as `first` did, and its outcome.
pub fn minimize(runner: &Runner, dir: &Path, case: &Case, first: &Outcome, budget: Duration) -> (Case, Outcome) {
    let want = signature(case, first);
    let Some(main) = case.main else { return (case.clone(), first.clone()) };
    let start = Instant::now();
    let max_runs = if first.failure == Some("timeout") { 3 } else { 200 };
    let runs = std::cell::Cell::new(0);
    let mut best = case.clone();
    let mut best_out = first.clone();
    let try_case = |cand: &Case, best: &mut Case, best_out: &mut Outcome| -> bool {
        if runs.get() >= max_runs || start.elapsed() > budget {
            return false;
        }
        runs.set(runs.get() + 1);
        let o = runner.run(dir, cand);
        if o.failure.is_some() && signature(cand, &o) == want {
            *best = cand.clone();
            *best_out = o;
            true
        } else {
            false
        }
    };
    let mut chunk = lines(&best.files[main].1).len().div_ceil(2).max(1);
    loop {
        let ls = lines(&best.files[main].1);
        let mut i = 0;
        let mut changed = false;
        while i < ls.len() && ls.len() > 1 {
            let cur = lines(&best.files[main].1);
            if i >= cur.len() {
                break;
            }
            let mut cand = best.clone();
            cand.files[main].1 = cur[..i].iter().chain(&cur[(i + chunk).min(cur.len())..]).flatten().copied().collect();
            if try_case(&cand, &mut best, &mut best_out) {
                changed = true;
            } else {
                i += chunk;
            }
            if runs.get() >= max_runs || start.elapsed() > budget {
                return (best, best_out);
            }
        }
        if chunk == 1 && !changed {
            break;
        }
        chunk = (chunk / 2).max(1);
    }
    // Shorten lines longer than 1000 bytes to their first and last 500.
    let cur = lines(&best.files[main].1);
    if cur.iter().any(|l| l.len() > 1000) {
        let mut cand = best.clone();
        cand.files[main].1 = cur
            .iter()
            .flat_map(|l| if l.len() > 1000 { [&l[..500], &l[l.len() - 500..]].concat() } else { l.clone() })
            .collect();
        try_case(&cand, &mut best, &mut best_out);
    }
    (best, best_out)
}
