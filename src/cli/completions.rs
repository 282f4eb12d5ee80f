//! `tensile completions SHELL`: the shell completion script (clap_complete) on stdout.

use clap::CommandFactory;
use clap_complete::Shell;

/// Arguments of `tensile completions`.
#[derive(clap::Args, Debug)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, powershell or elvish.
    #[arg(value_enum)]
    pub shell: Shell,
}

/// Prints the completion script of `tensile` for the shell.
pub fn completions(a: &CompletionsArgs) -> anyhow::Result<()> {
    let mut cmd = super::Cli::command();
    let mut out = std::io::stdout().lock();
    clap_complete::generate(a.shell, &mut cmd, "tensile", &mut out);
    Ok(())
}
