//! `confmap completions bash|zsh|fish`: the shell completion script, from the same clap
//! definitions as the parser (clap_complete), so it cannot fall behind the commands.

use crate::error::Result;

/// Print a completion script.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shell.
    pub shell: Shell,
}

/// The shells a script is written for.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Shell {
    Bash,
    Zsh,
    Fish,
}

pub fn run(a: Args) -> Result<u8> {
    use clap::CommandFactory;
    let mut cmd = crate::cli::Cli::command();
    let mut buf = Vec::new();
    match a.shell {
        Shell::Bash => {
            clap_complete::generate(clap_complete::Shell::Bash, &mut cmd, "confmap", &mut buf)
        }
        Shell::Zsh => {
            clap_complete::generate(clap_complete::Shell::Zsh, &mut cmd, "confmap", &mut buf)
        }
        Shell::Fish => {
            clap_complete::generate(clap_complete::Shell::Fish, &mut cmd, "confmap", &mut buf)
        }
    }
    // Through the stdout door, so `| head` ends quietly here too.
    crate::cli::outln!("{}", String::from_utf8_lossy(&buf).trim_end());
    Ok(0)
}
