//! `shapestudio settings`: the Output Settings file shown, or changed by `KEY=VALUE`
//! assignments (each checked; the file saved only if all are good) and then shown.

use anyhow::Result;
use clap::Args;
use shapestudio::settings::OutputSettings;
use std::path::PathBuf;

#[derive(Args)]
pub struct SettingsArgs {
    /// The settings file (default: $XDG_CONFIG_HOME/shapestudio/output-settings.toml).
    #[arg(long, value_name = "FILE")]
    file: Option<PathBuf>,
    /// Options to change, as KEY=VALUE (e.g. comma_delimited=true,
    /// server_address=127.0.0.1:7000, trigger.append=true); none: show them.
    #[arg(value_name = "KEY=VALUE")]
    set: Vec<String>,
}

pub fn run(args: SettingsArgs) -> Result<()> {
    let path = args.file.unwrap_or_else(OutputSettings::default_path);
    let mut settings = OutputSettings::load(&path)?;
    for assignment in &args.set {
        settings = settings.with(assignment)?;
    }
    if !args.set.is_empty() {
        settings.save(&path)?;
    }
    println!("# {}", path.display());
    print!(
        "{}",
        toml::to_string(&settings).expect("settings always serialise")
    );
    Ok(())
}
