//! `shapestudio listen`: a client of the output server ([`stream::Listener`]): it asks
//! for data and prints the lines that arrive, or saves them to a file.

use crate::cli::values::{Ranged, RATE, SECONDS};
use anyhow::{Context, Result};
use clap::Args;
use std::net::{SocketAddr, SocketAddrV4};
use std::path::PathBuf;
use std::time::Duration;
use stream::{Asking, ListenOptions, Listener};

#[derive(Args)]
pub struct ListenArgs {
    /// The output server.
    #[arg(long, default_value_t = stream::ServerConfig::default().bind)]
    server: SocketAddr,
    /// Where to listen (the request names this address); port 0 picks one.
    #[arg(long, default_value = "127.0.0.1:0")]
    listen: SocketAddrV4,
    /// Ask for each sample (the server runs with --per-sample), this many a second.
    #[arg(long, value_name = "HZ", value_parser = RATE, allow_negative_numbers = true)]
    per_sample: Option<f64>,
    /// Stop after this many lines.
    #[arg(long)]
    count: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long, value_parser = SECONDS, allow_negative_numbers = true)]
    seconds: Option<f64>,
    /// Save the lines to this file instead of printing them.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Continuous mode: send the request again this often, to stay a client.
    #[arg(long, value_name = "SECONDS", default_value_t = 2.0, value_parser = Ranged::new(0.05, 3600.0, "s"), allow_negative_numbers = true)]
    renew: f64,
}

pub fn run(args: ListenArgs) -> Result<()> {
    let listener = Listener::bind(ListenOptions {
        server: args.server,
        listen: args.listen,
        // in range: their value parsers refuse the rest
        asking: match args.per_sample {
            Some(hz) => Asking::PerSample {
                every: Duration::from_secs_f64(1.0 / hz),
            },
            None => Asking::Continuous {
                renew: Duration::from_secs_f64(args.renew),
            },
        },
        count: args.count,
        duration: args.seconds.map(Duration::from_secs_f64),
    })?;
    let out: Box<dyn std::io::Write> = match &args.out {
        Some(path) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("cannot create {}", path.display()))?,
        )),
        None => Box::new(std::io::stdout().lock()),
    };
    eprintln!("asking {} for data at {}", args.server, listener.address());
    let lines = listener.run(out, &capture::signals::interrupted_flag())?;
    eprintln!("{lines} lines");
    Ok(())
}
