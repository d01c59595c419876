//! `shapestudio`: the command line. Its subcommands, their arguments and what each
//! runs are in [`cli`].

mod cli;

use clap::Parser;

fn main() -> anyhow::Result<()> {
    cli::Cli::parse().run()
}
