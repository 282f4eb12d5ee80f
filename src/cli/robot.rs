//! cli/robot: the `tensile ports` and `tensile sim` subcommands (owned by the robot work).

/// Arguments of `tensile ports`.
#[derive(clap::Args, Debug)]
pub struct PortsArgs {
    /// The model file.
    #[arg(default_value = "models/icosahedron.toml")]
    pub model: std::path::PathBuf,
}

/// Arguments of `tensile sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// A controller network (not supported yet).
    pub controller: Option<std::path::PathBuf>,
}

/// `tensile ports`.
pub fn ports(_args: &PortsArgs) -> anyhow::Result<()> {
    anyhow::bail!("tensile ports: not implemented yet")
}

/// `tensile sim`.
pub fn sim(_args: &SimArgs) -> anyhow::Result<()> {
    anyhow::bail!("tensile sim: not implemented yet")
}
