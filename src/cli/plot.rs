//! cli/plot: `tensile plot` and the standard plots of `tensile sim --plot`.

use std::path::{Path, PathBuf};

/// Arguments of `tensile plot`.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// The trace (CSV with a header row).
    pub trace: PathBuf,
}

/// `tensile plot`.
pub fn plot(_args: &PlotArgs) -> anyhow::Result<()> {
    anyhow::bail!("tensile plot is not built yet")
}

/// The standard plots of a `tensile sim` output folder; returns the files written.
pub fn sim_plots(_dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    anyhow::bail!("--plot is not built yet")
}
