//! `shapestudio tape`: one tape on the bench, through the vendor's own files and maths.
//! It reads the tape's `.mst` and the calibration file it names (or `--calibration`),
//! then solves frames of raw counts, one a line, from a file, standard input or the
//! tape itself, and prints one line a frame: each region's bend and twist, or with
//! `--shape` where each region ends.
//!
//! * **Input lines**: a frame's counts in channel order, separated by spaces, commas or
//!   tabs; or the vendor's raw-data layout (`docs/VENDOR.md` §3), the frame number and the
//!   time stamp first. Which one is told by the count of numbers: the tape's sensor count,
//!   or two more. Blank lines are skipped; CRLF line ends are fine. A line that is neither
//!   (a wrong count of numbers, something not a whole number, a negative count or one
//!   over 16 bits) stops the command with an error naming the line; the frames before it
//!   are already printed.
//! * **Output lines**: `b0 t0 b1 t1 …` in radians over each region, or with `--shape`
//!   `x0 y0 z0 x1 y1 z1 …` in mm, the end of each region (the base itself is not printed),
//!   in the frame of the `.mst`'s base pose (`shapewrap::vendor::shape`). Every number is
//!   in scientific notation with 17 significant digits (`{:.16e}`): at least the 9 asked
//!   for, and enough to give back the `f64` the maths made, bit for bit (−0 is printed
//!   as 0).
//! * **Live**, without `--counts`: the tape is polled on `--port`, or on the `.mst`'s
//!   `com port` when that is a path of this machine (a Windows name such as `COM3` needs
//!   `--port`), at 100 Hz, until interrupted, with the protocol of its `baud rate`
//!   (`shapewrap::reader`: 115200, or the old tapes' 57600). A tape whose
//!   frames carry another serial number or sensor count than the `.mst` stops the
//!   command with an error saying so. A `.mst` with baud rate 0 (play back a raw-data
//!   file) reads its `[config] data file` instead.

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use shapewrap::protocol::Protocol;
use shapewrap::reader::{PortConfig, ReaderConfig, ReaderEvent, SuitReader};
use shapewrap::vendor::calibration_file::CalibrationFile;
use shapewrap::vendor::container::VendorFileError;
use shapewrap::vendor::maths::{BendTwist, VendorTape};
use shapewrap::vendor::raw_data::{line_text, parse_line, LineError, RawLine};
use shapewrap::vendor::shape::{TapeShape, TapeShaper};
use shapewrap::vendor::tape_settings::{BaudRate, SettingsFile, TapeSettings};
use shapewrap::BodyPart;
use std::fmt::Write as _;
use std::io::{self, BufRead, Write};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct TapeArgs {
    /// The tape's settings file (.mst).
    #[arg(long, value_name = "FILE")]
    mst: PathBuf,
    /// The calibration file to use instead of the one the .mst names (a [calibration]
    /// file, or a file holding the tape's [SERIAL] block).
    #[arg(long, value_name = "FILE")]
    calibration: Option<PathBuf>,
    /// Frames of raw counts, one a line, in channel order ("-": standard input), each
    /// optionally led by its frame number and time (the vendor's raw-data layout);
    /// without it, the tape is polled live.
    #[arg(long, value_name = "FILE|-")]
    counts: Option<PathBuf>,
    /// Print where each region ends (x y z, mm, in the frame of the .mst's base pose)
    /// instead of each region's bend and twist (radians).
    #[arg(long)]
    shape: bool,
    /// The tape's serial port (live), instead of the .mst's com port.
    #[arg(long, value_name = "PATH", conflicts_with = "counts")]
    port: Option<PathBuf>,
}

pub fn run(args: TapeArgs) -> Result<()> {
    let settings = load_settings(&args.mst)?;
    let calibration = match &args.calibration {
        Some(path) => read_calibration(path, &settings)?,
        None => CalibrationFile::load_for(&settings)?,
    };
    for warning in &calibration.warnings {
        eprintln!("warning: {warning}");
    }
    let tape =
        VendorTape::new(&calibration.calibration, &settings.geometry()).with_context(|| {
            format!(
                "{} does not fit the tape {} describes",
                calibration.path.display(),
                args.mst.display()
            )
        })?;
    let shaper = if args.shape {
        let shaper = TapeShaper::for_settings(&settings)
            .with_context(|| format!("{} gives no shape to draw", args.mst.display()))?;
        Some(shaper)
    } else {
        None
    };
    let mut printer = Printer::new(tape, shaper);
    let outcome = match &args.counts {
        Some(path) if path.as_os_str() == "-" => {
            read_counts(io::stdin().lock(), "standard input", &mut printer)
        }
        Some(path) => read_counts_file(path, &mut printer),
        None => match (settings.baud, &args.port) {
            (BaudRate::Playback, None) => play_back(&settings, &mut printer),
            (BaudRate::Playback, Some(_)) => Err(anyhow!(
                "{} has baud rate 0 (play back a raw-data file), which names no protocol to \
                 poll a port with; set its baud rate to 115200 or 57600",
                args.mst.display()
            )),
            _ => live(&settings, args.port.as_deref(), &mut printer),
        },
    };
    match outcome {
        // the reader went away (`| head`): nothing more to say
        Err(error) if is_broken_pipe(&error) => Ok(()),
        other => other,
    }
}

fn load_settings(mst: &Path) -> Result<TapeSettings> {
    let file = SettingsFile::read(mst)?;
    for warning in &file.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(file.settings)
}

/// `--calibration`: a `[calibration]` file, or else the tape's `[SERIAL]` block.
fn read_calibration(path: &Path, settings: &TapeSettings) -> Result<CalibrationFile> {
    match CalibrationFile::read(path, settings) {
        Err(VendorFileError::MissingCategory { .. }) => {
            CalibrationFile::read_serial_block(path, settings).map_err(|error| match error {
                VendorFileError::MissingCategory { category, .. } => anyhow!(
                    "{} has neither a [calibration] category nor the tape's {category} block",
                    path.display()
                ),
                other => other.into(),
            })
        }
        other => Ok(other?),
    }
}

fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error
        .downcast_ref::<io::Error>()
        .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
}

/// Solves frames and prints them, one line each, reusing its buffers.
struct Printer {
    tape: VendorTape,
    shaper: Option<TapeShaper>,
    angles: Vec<BendTwist>,
    shape: TapeShape,
    line: String,
    out: io::StdoutLock<'static>,
}

impl Printer {
    fn new(tape: VendorTape, shaper: Option<TapeShaper>) -> Printer {
        Printer {
            tape,
            shaper,
            angles: Vec::new(),
            shape: TapeShape::default(),
            line: String::new(),
            // line-buffered: each frame is out as soon as it is solved
            out: io::stdout().lock(),
        }
    }

    fn sensors(&self) -> usize {
        self.tape.sensors()
    }

    /// Prints the line of one frame of `sensors()` counts.
    fn frame(&mut self, counts: &[u16]) -> io::Result<()> {
        self.tape
            .bend_twist_into(counts, &mut self.angles)
            .map_err(io::Error::other)?;
        self.line.clear();
        match &self.shaper {
            None => {
                for angle in &self.angles {
                    push_number(&mut self.line, angle.bend);
                    push_number(&mut self.line, angle.twist);
                }
            }
            Some(shaper) => {
                shaper
                    .solve_into(&self.angles, &mut self.shape)
                    .map_err(io::Error::other)?;
                for end in self.shape.region_ends() {
                    for value in end.position_mm.to_array() {
                        push_number(&mut self.line, value);
                    }
                }
            }
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }
}

/// Appends one output number: 17 significant digits (round-trips an `f64`), −0 as 0.
fn push_number(line: &mut String, value: f64) {
    if !line.is_empty() {
        line.push(' ');
    }
    // adding +0 turns −0 into +0 and leaves every other value as it is
    let _ = write!(line, "{:.16e}", value + 0.0);
}

fn read_counts_file(path: &Path, printer: &mut Printer) -> Result<()> {
    let file = std::fs::File::open(path)
        .with_context(|| format!("cannot open the counts file {}", path.display()))?;
    read_counts(
        io::BufReader::new(file),
        &path.display().to_string(),
        printer,
    )
}

/// Prints a line for every frame of `input` (named `source` in errors).
fn read_counts(mut input: impl BufRead, source: &str, printer: &mut Printer) -> Result<()> {
    let sensors = printer.sensors();
    let mut bytes = Vec::new();
    let mut counts = Vec::with_capacity(sensors);
    let mut number = 0;
    loop {
        number += 1;
        bytes.clear();
        let read = input
            .read_until(b'\n', &mut bytes)
            .with_context(|| format!("reading {source}"))?;
        if read == 0 {
            return Ok(());
        }
        let frame = line_text(&bytes)
            .and_then(|text| parse_line(text, sensors, &mut counts))
            .map_err(|problem| LineError {
                source: source.to_owned(),
                line: number,
                problem,
            })?;
        if frame != RawLine::Blank {
            printer.frame(&counts)?;
        }
    }
}

/// A `.mst` with baud rate 0: its counts are played back from its `[config] data file`.
fn play_back(settings: &TapeSettings, printer: &mut Printer) -> Result<()> {
    let Some(data) = &settings.playback_file else {
        bail!(
            "{} has baud rate 0 (play back a raw-data file) but no [config] data file; give \
             the counts with --counts FILE, or set its baud rate to 115200 to poll the tape",
            settings.path.display()
        );
    };
    eprintln!(
        "{} has baud rate 0: playing back its data file {}",
        settings.path.display(),
        data.display()
    );
    read_counts_file(data, printer)
}

/// Whether `port` is a Windows serial port name (`COM3`, `\\.\COM12`), which names no
/// device on other systems.
fn is_windows_port_name(port: &str) -> bool {
    let name = port.strip_prefix(r"\\.\").unwrap_or(port);
    name.len() > 3
        && name[..3].eq_ignore_ascii_case("COM")
        && name[3..].bytes().all(|b| b.is_ascii_digit())
}

/// The port to poll: `--port`, or the `.mst`'s `com port` where this machine has it.
fn port_path(settings: &TapeSettings, port: Option<&Path>) -> Result<PathBuf> {
    if let Some(port) = port {
        return Ok(port.to_path_buf());
    }
    let mst = settings.path.display();
    let written = settings.com_port.trim();
    if written.is_empty() {
        bail!("{mst} names no com port; give the tape's serial port with --port PATH (`shapestudio ports` lists them)");
    }
    if is_windows_port_name(written) && !cfg!(windows) {
        bail!(
            "{mst} names com port {written}, a Windows port name; on this machine give the \
             tape's serial port with --port PATH (`shapestudio ports` lists them)"
        );
    }
    Ok(PathBuf::from(written))
}

/// Polls the tape and prints its frames until interrupted.
fn live(settings: &TapeSettings, port: Option<&Path>, printer: &mut Printer) -> Result<()> {
    let mst = settings.path.display();
    // the 115200-baud protocol, or the 57600-baud one with the serial and sensor count
    // from the .mst (its frames carry neither)
    let protocol = Protocol::for_tape(settings).with_context(|| mst.to_string())?;
    let path = port_path(settings, port)?;
    // the reader names its tapes by body part; a plain tape has none, and the part is
    // used for nothing else here
    let part = settings.body_part.unwrap_or(BodyPart::Back);
    let reader = SuitReader::start(
        vec![PortConfig::new(part, &path).with_protocol(protocol)],
        ReaderConfig {
            raise_priority: false,
            ..ReaderConfig::default()
        },
    );
    let mut connected = false;
    for event in reader.events() {
        match event {
            ReaderEvent::Connected { path, .. } => {
                eprintln!("polling tape {} on {}", settings.serial, path.display());
                connected = true;
            }
            // a port that never opened is a wrong path, not a tape unplugged
            ReaderEvent::Disconnected { reason, .. } if !connected => bail!("{reason}"),
            ReaderEvent::Disconnected { reason, .. } => {
                eprintln!("{reason}; opening it again");
            }
            ReaderEvent::Frame(received) => {
                let frame = received.frame;
                if frame.serial != settings.serial {
                    bail!(
                        "the tape on {} is serial {}, but {mst} is for serial {}: give that \
                         tape's .mst",
                        path.display(),
                        frame.serial,
                        settings.serial
                    );
                }
                if frame.sensor_count() != settings.sensors {
                    bail!(
                        "tape {} on {} sends {} sensors, but {mst} says it has {}",
                        frame.serial,
                        path.display(),
                        frame.sensor_count(),
                        settings.sensors
                    );
                }
                printer.frame(frame.counts())?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_with_17_significant_digits_and_no_negative_zero() {
        let mut line = String::new();
        for value in [0.0266666666666667, -0.294, 0.0, -0.0, 1e-300] {
            push_number(&mut line, value);
        }
        assert_eq!(
            line,
            "2.6666666666666700e-2 -2.9399999999999998e-1 0.0000000000000000e0 \
             0.0000000000000000e0 1.0000000000000000e-300"
        );
        for text in line.split(' ') {
            let digits = text.split('e').next().unwrap().replace(['-', '.'], "");
            assert_eq!(digits.len(), 17, "{text}");
        }
    }

    #[test]
    fn windows_port_names_are_told_from_paths() {
        for name in ["COM3", "com12", r"\\.\COM10"] {
            assert!(is_windows_port_name(name), "{name}");
        }
        for name in ["/dev/ttyUSB0", "COM", "COMx", "ttyS0"] {
            assert!(!is_windows_port_name(name), "{name}");
        }
    }
}
