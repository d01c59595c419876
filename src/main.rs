//! `shapestudio`: the command line.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use export::Format;
use shapestudio::app::{self, LiveOptions, Source, StreamOptions, TriggerOptions};
use shapestudio::offline::{
    export_simulated, export_take, stop_flag, AutoExport, JointFiles, SimExport, TakeExport,
};
use shapestudio::studio::screenshots::ScreenshotScript;
use shapestudio::studio::StudioOptions;
use shapewrap::reader::{list_ports, PortConfig};
use shapewrap::sim::{Motion, SimConfig, SimSuit, SimTriggerLine};
use shapewrap::{BodyPart, Joint, Subject};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use stream::ServerConfig;
use takes::remote::AllowedSources;
use takes::trigger::{StopRules, TriggerSettings};

#[derive(Parser)]
#[command(
    name = "shapestudio",
    version,
    about = "Motion capture with Measurand's ShapeWrap II suit"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Capture live: the suit's pose, one status line per second.
    Live(LiveArgs),
    /// Run the simulated suit on pseudo-terminals and print their paths.
    Simulate(SimulateArgs),
    /// Record joint data offline: a raw take (or a simulated motion) into joint-data files.
    Export(ExportArgs),
    /// Check a take's raw files: frames per tape, damaged records.
    Check(CheckArgs),
    /// Play a take through the pipeline, with the VCR transport typed on standard input.
    Play(PlayArgs),
    /// Capture live (or play a take) and serve each sample over UDP (the output server).
    Serve(ServeArgs),
    /// Ask an output server for data and print or save the lines that arrive.
    Listen(ListenArgs),
    /// Show or change the Output Settings (the file the studio keeps them in).
    Settings(SettingsArgs),
    /// Capture live with serial-port triggered raw recording (and joint data after each take).
    Trigger(TriggerArgs),
    /// List this machine's serial ports.
    Ports,
}

/// The joint-data files to write (the Output Settings' formats).
#[derive(Args, Clone, Default)]
struct FileArgs {
    /// Write BVH here.
    #[arg(long, value_name = "FILE")]
    bvh: Option<PathBuf>,
    /// BVH with toe joints (some packages take toes, some do not).
    #[arg(long)]
    toes: bool,
    /// Write C3D here (3 points per joint).
    #[arg(long, value_name = "FILE")]
    c3d: Option<PathBuf>,
    /// Write Global Position and Orientation text here.
    #[arg(long, value_name = "FILE")]
    gpo: Option<PathBuf>,
    /// Write MotionBuilder / Quest3D / Virtools quaternion text here.
    #[arg(long, value_name = "FILE")]
    mobu: Option<PathBuf>,
    /// Write Position/Bend/Twist text here (per tape, per region).
    #[arg(long, value_name = "FILE")]
    pbt: Option<PathBuf>,
    /// Commas between the numbers of the Global Position and Orientation and
    /// Position/Bend/Twist text (files, and the server's GPO lines) instead of spaces;
    /// MotionBuilder text stays space-delimited, as its plug-ins read it.
    #[arg(long)]
    comma: bool,
}

impl FileArgs {
    fn files(&self) -> JointFiles {
        JointFiles::new(
            [
                (Format::Bvh, self.bvh.clone()),
                (Format::C3d, self.c3d.clone()),
                (Format::Gpo, self.gpo.clone()),
                (Format::Mobu, self.mobu.clone()),
                (Format::Pbt, self.pbt.clone()),
            ],
            self.toes,
            if self.comma {
                export::Delimiter::Comma
            } else {
                export::Delimiter::Space
            },
        )
    }
}

#[derive(Args)]
struct ExportArgs {
    /// The take folder to export (recorded with `live --take`).
    #[arg(
        value_name = "TAKE",
        required_unless_present = "sim",
        conflicts_with = "sim"
    )]
    take: Option<PathBuf>,
    /// Instead of a take: a simulated motion (homing, idle, arm-wave, walk, squat, reach).
    #[arg(long, value_parser = parse_motion)]
    sim: Option<Motion>,
    /// From a take: stop at this many seconds into it.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds, allow_negative_numbers = true)]
    until: Option<f64>,
    /// With --sim: how long a take to make.
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds, allow_negative_numbers = true)]
    seconds: f64,
    /// Samples per second.
    #[arg(long, default_value_t = 100.0, value_parser = parse_rate, allow_negative_numbers = true)]
    rate: f64,
    /// Which tapes the suit has (default: all eight).
    #[arg(long = "part", value_parser = parse_part)]
    parts: Vec<BodyPart>,
    #[command(flatten)]
    files: FileArgs,
    /// The performer's subject file (TOML).
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
    /// Chooses the simulated suit's fit and calibration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(Args)]
struct TriggerArgs {
    /// The serial port whose breaks (receive line low ≥ 10 bit times) are triggers.
    #[arg(long, value_name = "PATH")]
    trigger_port: Option<PathBuf>,
    /// The tapes' external-trigger input going high is a trigger too.
    #[arg(long)]
    tape_trigger: bool,
    /// Close each take after this many samples (or sooner, by another rule given).
    #[arg(long, value_name = "N")]
    stop_after_samples: Option<u64>,
    /// Close each take after this time limit (or sooner, by another rule given).
    #[arg(long, value_name = "SECONDS", value_parser = parse_time_limit, allow_negative_numbers = true)]
    stop_after_seconds: Option<f64>,
    /// Close each take at the next trigger: the default when no rule is given; with
    /// the others, whichever comes first.
    #[arg(long)]
    stop_on_second_trigger: bool,
    /// Append every trigger's data to the take BASE instead of making BASE1, BASE2, …
    #[arg(long)]
    append: bool,
    /// The takes' base name (a path): BASE1, BASE2, … or, appending, BASE.
    #[arg(long, value_name = "BASE", default_value = "takes/take")]
    base: PathBuf,
    /// After each take closes, write its joint data in this format into its folder
    /// (gpo, bvh, c3d, mobu, pbt); repeat for more. --toes and --comma apply.
    #[arg(long = "export", value_name = "FORMAT", value_enum)]
    export: Vec<Format>,
    #[command(flatten)]
    live: LiveArgs,
}

#[derive(Args)]
struct ServeArgs {
    /// The address and port the server binds (loopback unless told otherwise).
    #[arg(long, default_value = "127.0.0.1:7000")]
    bind: std::net::SocketAddr,
    /// The lines sent: gpo (Global Position and Orientation) or mobu (MotionBuilder).
    #[arg(long, default_value = "gpo", value_parser = parse_stream_format)]
    format: Format,
    /// Each request is answered with the latest sample (otherwise one request starts a
    /// stream: see --client-timeout).
    #[arg(long)]
    per_sample: bool,
    /// Let a request name another host than the one it came from (legacy setups).
    #[arg(long)]
    allow_forwarding: bool,
    /// Continuous clients at most.
    #[arg(long, default_value_t = 256)]
    max_clients: usize,
    /// Continuous clients one target IP address may have, at most (default: 4 bound off
    /// loopback, no cap on loopback).
    #[arg(long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    max_clients_per_host: Option<usize>,
    /// Bytes a second sent to one target IP address, at most; what goes past it is not
    /// sent (default: 2000000 bound off loopback, no cap on loopback).
    #[arg(long, value_name = "BYTES", value_parser = clap::value_parser!(u64).range(1_000..))]
    max_bytes_per_host: Option<u64>,
    /// Bound off loopback, a continuous client is dropped unless it renews its request
    /// within this (on loopback, or with --trusted-network, clients stay until the
    /// server stops).
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, value_parser = parse_client_timeout, allow_negative_numbers = true)]
    client_timeout: f64,
    /// Requests per second from one address, at most (on average; bursts of a fifth).
    #[arg(long, default_value_t = 1000.0, value_parser = parse_request_rate, allow_negative_numbers = true)]
    max_request_rate: f64,
    /// The network is trusted (nobody on it forges requests): continuous clients stay
    /// until the server stops, as the manual has it, off loopback too.
    #[arg(long)]
    trusted_network: bool,
    /// Also send VMC (OSC over UDP) to this receiver (default 127.0.0.1:39539).
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = "127.0.0.1:39539")]
    vmc: Option<std::net::SocketAddr>,
    /// VMC bundles per second.
    #[arg(long, value_name = "HZ", default_value_t = 60.0, value_parser = parse_rate, allow_negative_numbers = true)]
    vmc_rate: f64,
    /// Serve this take (played once, in real time) instead of live capture.
    #[arg(long, value_name = "TAKE")]
    play: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
}

#[derive(Args)]
struct SettingsArgs {
    /// The settings file (default: $XDG_CONFIG_HOME/shapestudio/output-settings.toml).
    #[arg(long, value_name = "FILE")]
    file: Option<PathBuf>,
    /// Options to change, as KEY=VALUE (e.g. comma_delimited=true,
    /// server_address=127.0.0.1:7000, trigger.append=true); none: show them.
    #[arg(value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Args)]
struct ListenArgs {
    /// The output server.
    #[arg(long, default_value = "127.0.0.1:7000")]
    server: std::net::SocketAddr,
    /// Where to listen (the request names this address); port 0 picks one.
    #[arg(long, default_value = "127.0.0.1:0")]
    listen: std::net::SocketAddrV4,
    /// Ask for each sample (the server runs with --per-sample), this many a second.
    #[arg(long, value_name = "HZ", value_parser = parse_rate, allow_negative_numbers = true)]
    per_sample: Option<f64>,
    /// Stop after this many lines.
    #[arg(long)]
    count: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long, value_parser = parse_seconds, allow_negative_numbers = true)]
    seconds: Option<f64>,
    /// Save the lines to this file instead of printing them.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Continuous mode: send the request again this often, to stay a client.
    #[arg(long, value_name = "SECONDS", default_value_t = 2.0, value_parser = parse_renew, allow_negative_numbers = true)]
    renew: f64,
}

#[derive(Args)]
struct PlayArgs {
    /// The take folder.
    take: PathBuf,
    /// Start stopped on frame 0 instead of playing.
    #[arg(long)]
    paused: bool,
}

#[derive(Args)]
struct CheckArgs {
    /// The take folder.
    take: PathBuf,
}

#[derive(Args)]
struct LiveArgs {
    /// Run without a window: the capture alone, with a status line each second.
    #[arg(long)]
    headless: bool,
    /// A tape's port, as PART=PATH (left-arm, right-arm, left-leg, right-leg, back, head,
    /// left-hand, right-hand); repeat for each tape. None: the simulated suit.
    #[arg(long = "port", value_name = "PART=PATH", value_parser = parse_port)]
    ports: Vec<PortConfig>,
    /// Where the tapes' calibration files (tape-<serial>.toml) are.
    #[arg(long, value_name = "DIR")]
    calibration_dir: Option<PathBuf>,
    /// The performer's subject file (TOML); default: a 1.75 m adult.
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
    /// Polls per second per tape.
    #[arg(long, default_value_t = 100.0, value_parser = parse_rate, allow_negative_numbers = true)]
    rate: f64,
    /// Interpolation sub-steps per region.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=64))]
    interval: u32,
    /// With hardware: capture homing this many seconds after start (stand in the pose).
    #[arg(long, value_name = "SECONDS", default_value_t = 5.0, value_parser = parse_home_after, allow_negative_numbers = true)]
    home_after: f64,
    /// On the simulated suit: the motion to play after calibration.
    #[arg(long, default_value = "walk", value_parser = parse_motion)]
    motion: Motion,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_parser = parse_seconds, allow_negative_numbers = true)]
    seconds: Option<f64>,
    /// Record raw data from homing on into this new take folder (one .rsd per tape).
    #[arg(long, value_name = "DIR")]
    take: Option<PathBuf>,
    /// Start and stop takes with an optical system's UDP CaptureStart/CaptureStop
    /// packets received on this address (e.g. 0.0.0.0:30000).
    #[arg(long, value_name = "ADDR:PORT")]
    remote_trigger: Option<std::net::SocketAddr>,
    /// Take the remote trigger's packets only from this host or subnet (e.g.
    /// 192.168.1.0/24); others are refused and counted. Default: this host's addresses
    /// and its interfaces' subnets (each with its real netmask): bound to every address
    /// (0.0.0.0, ::), every interface's; bound to one, its interface's and loopback.
    #[arg(long, value_name = "ADDR[/PREFIX]", requires = "remote_trigger")]
    remote_trigger_from: Option<AllowedSources>,
    /// Where remotely triggered takes go (each in a folder named by the packet).
    #[arg(long, value_name = "DIR", default_value = "takes")]
    takes_dir: PathBuf,
    /// Record joint data to these files from homing on.
    #[command(flatten)]
    files: FileArgs,
    /// The studio window (unless --headless).
    #[command(flatten)]
    window: WindowArgs,
}

#[derive(Args)]
struct WindowArgs {
    /// A glTF character (.glb or .gltf) to retarget the performer onto, shown beside the
    /// mannequin.
    #[arg(long, value_name = "FILE")]
    avatar: Option<PathBuf>,
    /// The character's bone map (TOML: bone name = ShapeWrap joint); default: guessed
    /// from its bone names (our mannequin's, Mixamo's or VRM's).
    #[arg(long, value_name = "FILE")]
    bone_map: Option<PathBuf>,
    /// Mirror mode: left and right swapped, as the performer sees themselves.
    #[arg(long)]
    mirror: bool,
    /// The Output Settings file (default: $XDG_CONFIG_HOME/shapestudio/output-settings.toml).
    #[arg(long, value_name = "FILE")]
    settings: Option<PathBuf>,
    /// Save screenshots (shot-1.png, shot-2.png, …) into DIR at the --screenshot-at
    /// times, then close.
    #[arg(long, value_name = "DIR")]
    screenshot: Option<PathBuf>,
    /// Seconds after homing at which the screenshots are taken.
    #[arg(
        long,
        value_name = "SECONDS",
        value_delimiter = ',',
        default_value = "2,4",
        value_parser = parse_screenshot_time,
        allow_negative_numbers = true
    )]
    screenshot_at: Vec<f64>,
    /// First click this joint (e.g. LeftWrist) to inspect it in the screenshots.
    #[arg(long, value_name = "JOINT", value_parser = parse_joint)]
    screenshot_click: Option<Joint>,
    /// The window's size, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1280x800", value_parser = parse_size)]
    window_size: (u32, u32),
}

impl Default for WindowArgs {
    /// What the arguments' defaults give (for `shapestudio` with none).
    fn default() -> Self {
        WindowArgs {
            avatar: None,
            bone_map: None,
            mirror: false,
            settings: None,
            screenshot: None,
            screenshot_at: vec![2.0, 4.0],
            screenshot_click: None,
            window_size: (1280, 800),
        }
    }
}

fn parse_joint(name: &str) -> Result<Joint, String> {
    Joint::ALL
        .iter()
        .find(|j| j.name().eq_ignore_ascii_case(name))
        .copied()
        .ok_or_else(|| format!("`{name}` is not a joint (e.g. LeftWrist, Head, RightKnee)"))
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once('x')
        .ok_or_else(|| format!("`{text}` is not WIDTHxHEIGHT"))?;
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if (64..=16384).contains(&w) && (64..=16384).contains(&h) => Ok((w, h)),
        _ => Err(format!("`{text}` is not WIDTHxHEIGHT (64 to 16384 each)")),
    }
}

#[derive(Args)]
struct SimulateArgs {
    /// The motion to play (flat, homing, idle, arm-wave, walk, squat, reach).
    #[arg(long, default_value = "walk", value_parser = parse_motion)]
    motion: Motion,
    /// Step through the whole motion library, this many seconds each.
    #[arg(long, value_name = "SECONDS", value_parser = parse_cycle, allow_negative_numbers = true)]
    cycle: Option<f64>,
    /// Which tapes to simulate (default: all eight).
    #[arg(long = "part", value_parser = parse_part)]
    parts: Vec<BodyPart>,
    /// Gaussian noise on every count (standard deviation, counts).
    #[arg(long, default_value_t = 0.0, value_parser = parse_noise, allow_negative_numbers = true)]
    noise: f32,
    /// Probability that a response carries a burst of garbage bytes.
    #[arg(long, default_value_t = 0.0, value_parser = parse_probability, allow_negative_numbers = true)]
    garbage: f64,
    /// Answer as fast as possible instead of at 115200 baud.
    #[arg(long)]
    no_pacing: bool,
    /// Also a trigger line (a pty linked as LINK_DIR/trigger) that sends a break this often.
    #[arg(long, value_name = "SECONDS", value_parser = parse_trigger_every, allow_negative_numbers = true)]
    trigger_every: Option<f64>,
    /// Where to put the port links (default: a fresh folder under the temp dir).
    #[arg(long, value_name = "DIR")]
    link_dir: Option<PathBuf>,
    /// Where to write the simulated tapes' calibration files (default: LINK_DIR/calibration).
    #[arg(long, value_name = "DIR")]
    calibration_dir: Option<PathBuf>,
    /// The performer's subject file (TOML).
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
    /// Chooses the simulated suit's fit and calibration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_parser = parse_seconds, allow_negative_numbers = true)]
    seconds: Option<f64>,
}

/// The longest time any option takes (seconds, about 11.5 days): long enough for any
/// session, short enough that every time on the command line is a valid `Duration` and
/// `Instant` arithmetic cannot overflow.
const MAX_SECONDS: f64 = 1.0e6;

/// A number from the command line, refused unless it is finite and within
/// `min..=max`; the message names the allowed range.
fn number_in(text: &str, min: f64, max: f64, unit: &str) -> Result<f64, String> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number ({min} to {max} {unit})"))?;
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(format!("{text} is out of range ({min} to {max} {unit})"))
    }
}

/// A duration in seconds: `--seconds`, `--until`.
fn parse_seconds(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, MAX_SECONDS, "s")
}

/// A poll or sample rate: `--rate`, `--vmc-rate`, `listen --per-sample`.
fn parse_rate(text: &str) -> Result<f64, String> {
    number_in(text, 1.0, 1000.0, "Hz")
}

fn parse_home_after(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 3600.0, "s")
}

fn parse_screenshot_time(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 3600.0, "s")
}

/// `--stop-after-seconds`: a take of no time at all records nothing.
fn parse_time_limit(text: &str) -> Result<f64, String> {
    number_in(text, 0.01, MAX_SECONDS, "s")
}

fn parse_client_timeout(text: &str) -> Result<f64, String> {
    number_in(text, 0.1, 86_400.0, "s")
}

fn parse_request_rate(text: &str) -> Result<f64, String> {
    number_in(text, 1.0, 1.0e6, "requests per second")
}

fn parse_renew(text: &str) -> Result<f64, String> {
    number_in(text, 0.05, 3600.0, "s")
}

fn parse_cycle(text: &str) -> Result<f64, String> {
    number_in(text, 0.1, 3600.0, "s")
}

fn parse_trigger_every(text: &str) -> Result<f64, String> {
    number_in(text, 0.01, 3600.0, "s")
}

/// `--noise`: a standard deviation in counts (a count is about 1e-4 rad).
fn parse_noise(text: &str) -> Result<f32, String> {
    number_in(text, 0.0, 1000.0, "counts").map(|v| v as f32)
}

/// `--garbage`: a probability.
fn parse_probability(text: &str) -> Result<f64, String> {
    number_in(text, 0.0, 1.0, "as a probability")
}

fn parse_port(text: &str) -> Result<PortConfig, String> {
    let (part, path) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not PART=PATH"))?;
    let part = parse_part(part)?;
    if path.is_empty() {
        return Err(format!("no path for {part}"));
    }
    Ok(PortConfig {
        part,
        path: path.into(),
    })
}

fn parse_part(text: &str) -> Result<BodyPart, String> {
    BodyPart::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = BodyPart::ALL.iter().map(|p| p.name()).collect();
        format!("`{text}` is not a body part (one of {})", names.join(", "))
    })
}

/// `serve --format`: a [`Format`]'s name (through its `ValueEnum`), refused unless the
/// output server can send it.
fn parse_stream_format(text: &str) -> Result<Format, String> {
    let format = <Format as clap::ValueEnum>::from_str(text, false).map_err(|_| {
        format!(
            "`{text}` is not a stream format ({})",
            Format::streamed_names()
        )
    })?;
    stream::streamed(format).map_err(|e| e.to_string())
}

fn parse_motion(text: &str) -> Result<Motion, String> {
    Motion::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = Motion::ALL.iter().map(|m| m.name()).collect();
        format!("`{text}` is not a motion (one of {})", names.join(", "))
    })
}

fn load_subject(path: &Option<PathBuf>) -> Result<Subject> {
    Ok(match path {
        Some(path) => Subject::load(path)?,
        None => Subject::default(),
    })
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        None => live(LiveArgs {
            headless: false,
            ports: Vec::new(),
            calibration_dir: None,
            subject: None,
            rate: 100.0,
            interval: 5,
            home_after: 5.0,
            motion: Motion::Walk,
            seconds: None,
            take: None,
            remote_trigger: None,
            remote_trigger_from: None,
            takes_dir: PathBuf::from("takes"),
            files: FileArgs::default(),
            window: WindowArgs::default(),
        }),
        Some(Command::Live(args)) => live(args),
        Some(Command::Simulate(args)) => simulate(args),
        Some(Command::Export(args)) => export(args),
        Some(Command::Check(args)) => check(args),
        Some(Command::Serve(args)) => serve(args),
        Some(Command::Listen(args)) => listen(args),
        Some(Command::Settings(args)) => settings(args),
        Some(Command::Play(args)) => shapestudio::playback::run_player(args.take, !args.paused),
        Some(Command::Trigger(args)) => trigger(args),
        Some(Command::Ports) => ports(),
    }
}

fn export(args: ExportArgs) -> Result<()> {
    let files = args.files.files();
    if files.is_empty() {
        bail!("nothing to write: give --bvh, --c3d, --gpo, --mobu and/or --pbt with a file");
    }
    let Some(motion) = args.sim else {
        let take = args.take.expect("clap requires a take without --sim");
        let job = TakeExport {
            take: take.clone(),
            files,
            // in range: parse_seconds
            until: args.until.map(Duration::from_secs_f64),
            quiet: false,
        };
        let samples = export_take(&job, &stop_flag())?;
        for path in job.files.paths() {
            println!(
                "{samples} samples of {} to {}",
                take.display(),
                path.display()
            );
        }
        return Ok(());
    };
    if motion == Motion::Flat {
        bail!("`flat` is the tapes lying on a table, not a performance to export");
    }
    let job = SimExport {
        motion,
        seconds: args.seconds,
        rate_hz: args.rate,
        parts: if args.parts.is_empty() {
            BodyPart::ALL.to_vec()
        } else {
            args.parts
        },
        subject: load_subject(&args.subject)?,
        seed: args.seed,
        files,
    };
    let samples = export_simulated(&job)?;
    for path in job.files.paths() {
        println!("{samples} samples of {} to {}", job.motion, path.display());
    }
    Ok(())
}

fn serve(args: ServeArgs) -> Result<()> {
    // the numbers are in range: their value parsers refuse the rest
    let stream = StreamOptions {
        server: ServerConfig {
            bind: args.bind,
            per_sample: args.per_sample,
            allow_forwarding: args.allow_forwarding,
            max_clients: args.max_clients,
            max_clients_per_host: args.max_clients_per_host,
            max_bytes_per_host: args.max_bytes_per_host,
            client_timeout: Duration::from_secs_f64(args.client_timeout),
            trusted_network: args.trusted_network,
            requests_per_second: args.max_request_rate,
            request_burst: (args.max_request_rate / 5.0).max(10.0),
        },
        format: args.format,
        delimiter: args.live.files.files().delimiter,
        vmc: args.vmc.map(|target| (target, args.vmc_rate)),
    };
    if let Some(take) = args.play {
        return shapestudio::playback::serve_take(take, &stream);
    }
    let mut options = live_options(args.live)?;
    options.stream = Some(stream);
    app::run_headless(options)
}

fn listen(args: ListenArgs) -> Result<()> {
    use stream::{Asking, ListenOptions, Listener};
    let listener = Listener::bind(ListenOptions {
        server: args.server,
        listen: args.listen,
        // in range: parse_rate, parse_renew, parse_seconds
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
    let lines = listener.run(out, &app::interrupted_flag())?;
    eprintln!("{lines} lines");
    Ok(())
}

fn settings(args: SettingsArgs) -> Result<()> {
    use shapestudio::settings::OutputSettings;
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

fn check(args: CheckArgs) -> Result<()> {
    let mut take = takes::Take::open(&args.take)?;
    println!(
        "take {}: {} tapes at {} Hz",
        take.meta.name,
        take.tapes.len(),
        take.meta.rate_hz
    );
    let mut damaged = 0;
    for tape in &mut take.tapes {
        let (part, serial) = (tape.header().part, tape.header().serial);
        let scan = tape.scan();
        println!(
            "{part:>10}  tape {serial}: {} intact records, {} damaged{}",
            scan.intact,
            scan.damaged.count(),
            if scan.trailing_bytes > 0 {
                format!(", the last cut short ({} bytes)", scan.trailing_bytes)
            } else {
                String::new()
            }
        );
        for error in scan.damaged.kept().iter().take(5) {
            println!("            {error}");
        }
        if scan.damaged.count() > 5 {
            println!("            and {} more", scan.damaged.count() - 5);
        }
        damaged += scan.damaged.count();
    }
    // the take's frames and time, as the studio, `play` and the joint data count them
    let player = takes::TakePlayer::new(take);
    println!(
        "{} frames, {:.3} s (frame 0, then one per sample at {} Hz)",
        player.len(),
        player.duration().as_secs_f64(),
        player.take().meta.rate_hz
    );
    if damaged > 0 {
        bail!("{damaged} damaged records");
    }
    Ok(())
}

fn live(mut args: LiveArgs) -> Result<()> {
    if args.headless {
        return app::run_headless(live_options(args)?);
    }
    let window = std::mem::take(&mut args.window);
    let screenshots = match window.screenshot {
        Some(dir) => {
            let mut at = Vec::new();
            for seconds in window.screenshot_at {
                // in range: parse_screenshot_time
                at.push(Duration::from_secs_f64(seconds));
            }
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            Some(ScreenshotScript::new(dir, at, window.screenshot_click))
        }
        None => None,
    };
    shapestudio::studio::run_studio(StudioOptions {
        live: live_options(args)?,
        avatar: window.avatar,
        bone_map: window.bone_map,
        mirror: window.mirror,
        settings_path: window
            .settings
            .unwrap_or_else(shapestudio::settings::OutputSettings::default_path),
        screenshots,
        window_size: window.window_size,
    })
}

fn trigger(args: TriggerArgs) -> Result<()> {
    if args.trigger_port.is_none() && !args.tape_trigger {
        bail!("no trigger source: give --trigger-port PATH and/or --tape-trigger");
    }
    if args.stop_after_samples == Some(0) {
        bail!("--stop-after-samples 0 would record nothing");
    }
    // every rule given applies, the first to come closes the take; none: the next trigger
    let stop = StopRules {
        samples: args.stop_after_samples,
        // in range: parse_time_limit
        time: args.stop_after_seconds.map(Duration::from_secs_f64),
        second_pulse: args.stop_on_second_trigger,
    }
    .effective();
    if args.base.file_name().is_none() {
        bail!("--base {} has no name to number", args.base.display());
    }
    let export = AutoExport {
        formats: args.export,
        toes: args.live.files.toes,
        delimiter: args.live.files.files().delimiter,
    };
    let mut options = live_options(args.live)?;
    options.trigger = Some(TriggerOptions {
        port: args.trigger_port,
        settings: TriggerSettings {
            stop,
            append: args.append,
            base: args.base,
            from_tapes: args.tape_trigger,
        },
        export,
    });
    app::run_headless(options)
}

fn live_options(args: LiveArgs) -> Result<LiveOptions> {
    let mut seen = std::collections::BTreeSet::new();
    for port in &args.ports {
        if !seen.insert(port.part) {
            bail!("{} is given two ports", port.part);
        }
    }
    let subject = load_subject(&args.subject)?;
    let source = if args.ports.is_empty() {
        Source::Simulated {
            motion: args.motion,
        }
    } else {
        Source::Ports {
            ports: args.ports,
            // in range: parse_home_after, parse_seconds
            home_after: Duration::from_secs_f64(args.home_after),
        }
    };
    let options = LiveOptions {
        source,
        subject,
        calibration_dir: args.calibration_dir,
        poll_hz: args.rate,
        interval: args.interval,
        run_for: args.seconds.map(Duration::from_secs_f64),
        record: args.files.files(),
        take: args.take,
        remote_trigger: args.remote_trigger,
        remote_trigger_from: args.remote_trigger_from,
        takes_dir: args.takes_dir,
        trigger: None,
        stream: None,
        output_settings: None,
    };
    Ok(options)
}

fn simulate(args: SimulateArgs) -> Result<()> {
    let mut config = SimConfig {
        subject: load_subject(&args.subject)?,
        seed: args.seed,
        motion: args.motion,
        noise_counts: args.noise,
        garbage: args.garbage,
        pace_baud: (!args.no_pacing).then_some(115_200),
        ..SimConfig::default()
    };
    if !args.parts.is_empty() {
        config.parts = args.parts;
    }
    config.link_dir = args.link_dir;
    let sim = SimSuit::start(config)?;
    let calibration_dir = args
        .calibration_dir
        .unwrap_or_else(|| sim.link_dir().join("calibration"));
    sim.write_calibrations(&calibration_dir)
        .context("writing the simulated tapes' calibration files")?;
    println!(
        "simulated ShapeWrap suit, {} tapes, playing {}",
        sim.parts().len(),
        sim.motion()
    );
    for (part, path) in sim.ports() {
        let target = std::fs::read_link(&path).unwrap_or_default();
        println!("{part:>10}  {}  ({})", path.display(), target.display());
    }
    println!("calibration {}", calibration_dir.display());
    let mut trigger = match args.trigger_every {
        // in range: parse_trigger_every
        Some(every) => {
            let line =
                SimTriggerLine::start(&sim.port_path(BodyPart::Back).with_file_name("trigger"))
                    .context("making the trigger pty")?;
            println!(
                "   trigger  {}  (a break every {every} s)",
                line.path().display()
            );
            Some((line, Duration::from_secs_f64(every), Instant::now()))
        }
        None => None,
    };
    let started = Instant::now();
    let mut next_motion = Instant::now();
    let mut library = Motion::LIBRARY.iter().cycle();
    loop {
        if let Some((line, every, last)) = &mut trigger {
            if last.elapsed() >= *every {
                *last += *every;
                line.pulse().context("pulsing the trigger pty")?;
                println!("trigger");
            }
        }
        if let Some(cycle) = args.cycle {
            if Instant::now() >= next_motion {
                let motion = *library.next().expect("the library cycles");
                sim.set_motion(motion);
                println!("playing {motion}");
                next_motion += Duration::from_secs_f64(cycle); // in range: parse_cycle
            }
        }
        if args
            .seconds
            .is_some_and(|s| started.elapsed().as_secs_f64() >= s)
        {
            println!("{} polls answered", sim.polls_answered());
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn ports() -> Result<()> {
    let ports = list_ports().context("listing serial ports")?;
    if ports.is_empty() {
        println!("no serial ports found");
    }
    for (name, kind) in ports {
        println!("{name}  {kind}");
    }
    Ok(())
}
