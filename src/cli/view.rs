//! cli/view: `tensile view` and `tensile sim --view`: the 3D replay page.

use std::path::{Path, PathBuf};

/// Arguments of `tensile view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// A `tensile sim` output folder.
    pub dir: PathBuf,
}

/// `tensile view`.
pub fn view(args: &ViewArgs) -> anyhow::Result<()> {
    write_view(&args.dir).map(|_| ())
}

/// Writes `DIR/view.html` from the folder's files; returns its path.
pub fn write_view(_dir: &Path) -> anyhow::Result<PathBuf> {
    anyhow::bail!("--view is not built yet")
}
