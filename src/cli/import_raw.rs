//! `shapestudio import-raw`: old recordings, the vendor's raw-data text files
//! (`docs/VENDOR.md` §3, one file a tape), made into a take that plays and exports like
//! one recorded here.
//!
//! * **Which tape**: each file's sensor count (told by its first line: a tape's counts,
//!   or the frame number, time and counts) picks the one tape of the suit folder with
//!   that many sensors and a body part; where none or several have it, the file is given
//!   with `--part PART=FILE` instead.
//! * **The times**: the vendor leaves the time column's unit undefined. Its median step is
//!   taken as seconds where it is about one poll at `--rate` (half to twice `1/rate`), as
//!   milliseconds where it is about `1000/rate`, and otherwise the frame numbers (or, for
//!   counts alone, the line's frame) at `--rate` give the times; what was assumed is
//!   printed. Each file's times start at its first frame: the files are taken to start
//!   together. A time that goes back is refused.
//! * **Homing**: the take's homing counts are each tape's first frame (the vendor's file
//!   does not say when the performer stood in the homing pose); this is printed too.
//! * **The take**: made with the recorder's own writers: the suit's `.mst`/`.cal` for
//!   those tapes, `take.toml`, one `<part>.rsd` per tape. `--out` must not exist; a take
//!   left half made by an error is removed.

use crate::cli::subject::load_subject;
use crate::cli::suit::file_name;
use crate::cli::values::RATE;
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use shapewrap::protocol::TapeFrame;
use shapewrap::reader::ReaderConfig;
use shapewrap::vendor::raw_data::{
    fields, layout_of, line_text, parse_line, LineError, LineProblem, RawLine,
};
use shapewrap::vendor::suit::{Suit, SuitTape};
use shapewrap::{BodyPart, TapeCalibration};
use std::path::{Path, PathBuf};
use std::time::SystemTime;
use takes::rsd::{RsdHeader, RsdWriter};
use takes::take::{create_take, rsd_path, HomingCounts, TakeError, TakeMeta};

#[derive(Args)]
pub struct ImportRawArgs {
    /// The suit folder: the tapes' .mst and calibration files.
    #[arg(long, value_name = "DIR")]
    suit: PathBuf,
    /// Raw-data text files, one a tape, each matched to a tape by its sensor count.
    #[arg(value_name = "FILE", required_unless_present = "part")]
    files: Vec<PathBuf>,
    /// A raw-data file of the tape on this body part (where sensor counts do not tell).
    #[arg(long = "part", value_name = "PART=FILE", value_parser = part_file)]
    part: Vec<(BodyPart, PathBuf)>,
    /// The take folder to make (must not exist).
    #[arg(long, value_name = "TAKE")]
    out: PathBuf,
    /// Polls per second per tape the recording was made at.
    #[arg(long, default_value_t = ReaderConfig::default().poll_hz, value_parser = RATE, allow_negative_numbers = true)]
    rate: f64,
    /// The performer's subject file: ours (TOML) or ShapeRecorder's; default: a 1.75 m
    /// adult.
    #[arg(long, value_name = "FILE")]
    subject: Option<PathBuf>,
}

/// `--part PART=FILE`.
fn part_file(text: &str) -> Result<(BodyPart, PathBuf), String> {
    let (part, path) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not PART=FILE"))?;
    let part = BodyPart::from_name(part).ok_or_else(|| {
        let names: Vec<&str> = BodyPart::ALL.iter().map(|p| p.name()).collect();
        format!("`{part}` is not a body part ({})", names.join(", "))
    })?;
    if path.is_empty() {
        return Err(format!("no file for {part}"));
    }
    Ok((part, PathBuf::from(path)))
}

/// One file's frames: its sensor count, each frame's time stamp column (if any) and
/// frame number, and counts.
struct RawFile {
    path: PathBuf,
    sensors: usize,
    frames: Vec<RawFrame>,
}

struct RawFrame {
    /// The line, from 1.
    line: usize,
    /// Frame number and time, in the vendor's layout.
    stamp: Option<(u64, f64)>,
    counts: Vec<u16>,
}

/// How the times were read.
#[derive(Clone, Copy, Debug, PartialEq)]
enum TimeUnit {
    Seconds,
    Milliseconds,
    /// The frame numbers (or the frames in order) at the rate.
    Frames,
}

pub fn run(args: ImportRawArgs) -> Result<()> {
    if args.out.exists() {
        return Err(TakeError::Exists { path: args.out }.into());
    }
    let subject = load_subject(args.subject.as_deref())?;
    let suit = Suit::read(&args.suit)?;
    for (path, error) in &suit.unreadable {
        eprintln!("warning: {}: {error}", path.display());
    }
    // which file goes with which tape: --part first, then by sensor count
    let mut placed: Vec<(BodyPart, &SuitTape, RawFile, &str)> = Vec::new();
    for (part, path) in &args.part {
        let file = read_raw_file(path)?;
        let tape = suit
            .tapes
            .values()
            .find(|t| t.settings.settings.body_part == Some(*part))
            .ok_or_else(|| {
                anyhow!(
                    "no tape of the suit in {} is the {part} tape (its .mst's tapetype)",
                    args.suit.display()
                )
            })?;
        if placed.iter().any(|(p, ..)| p == part) {
            bail!("--part {part} is given twice");
        }
        placed.push((*part, tape, file, "--part"));
    }
    for path in &args.files {
        if args.part.iter().any(|(_, p)| p == path) {
            continue;
        }
        let file = read_raw_file(path)?;
        let candidates: Vec<(BodyPart, &SuitTape)> = suit
            .tapes
            .values()
            .filter(|t| t.settings.settings.sensors == file.sensors)
            .filter_map(|t| t.settings.settings.body_part.map(|part| (part, t)))
            .filter(|(part, _)| !placed.iter().any(|(p, ..)| p == part))
            .collect();
        match candidates.as_slice() {
            [(part, tape)] => placed.push((*part, tape, file, "sensor count")),
            [] => bail!(
                "{}: {} sensors a frame, and no tape of the suit in {} left to match has as \
                 many; give it with --part PART={}",
                path.display(),
                file.sensors,
                args.suit.display(),
                path.display()
            ),
            several => bail!(
                "{}: {} sensors a frame, as the {} tapes have; say which with --part PART={}",
                path.display(),
                file.sensors,
                several
                    .iter()
                    .map(|(part, _)| part.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                path.display()
            ),
        }
    }
    let mut calibrations = Vec::new();
    for (part, tape, file, _) in &placed {
        if tape.settings.settings.sensors != file.sensors {
            bail!(
                "{}: {} sensors a frame, but the {part} tape ({}) has {}",
                file.path.display(),
                file.sensors,
                file_name(&tape.settings.settings.path),
                tape.settings.settings.sensors
            );
        }
        calibrations.push(TapeCalibration::from_suit_tape(tape)?);
    }
    // in body-part order, as a take lists its tapes
    placed.sort_by_key(|(part, ..)| part.index());
    let started_unix_ns = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default()
        .as_nanos() as u64;
    let meta = TakeMeta {
        name: file_name(&args.out),
        started_unix_ns,
        rate_hz: args.rate,
        interval: None,
        subject,
        homing: placed
            .iter()
            .map(|(part, _, file, _)| HomingCounts {
                part: part.name().into(),
                counts: file.frames[0].counts.clone(),
            })
            .collect(),
    };
    let present: Vec<&TapeCalibration> = calibrations.iter().collect();
    create_take(&args.out, &meta, &present)?;
    let written = write_tapes(&args.out, &meta, &placed);
    if written.is_err() {
        // the take folder is this command's own, just made: no half take is left
        let _ = std::fs::remove_dir_all(&args.out);
    }
    for line in written? {
        println!("{line}");
    }
    println!(
        "homing: each tape's first frame (the vendor's file does not say when the pose was held)"
    );
    println!("take {} made", args.out.display());
    Ok(())
}

/// Each tape's `.rsd`, with a line a tape saying what was read.
fn write_tapes(
    dir: &Path,
    meta: &TakeMeta,
    placed: &[(BodyPart, &SuitTape, RawFile, &str)],
) -> Result<Vec<String>> {
    let mut lines = Vec::new();
    for (part, tape, file, matched) in placed {
        let serial = tape.serial();
        let unit = time_unit(file, meta.rate_hz);
        let header = RsdHeader {
            part: *part,
            serial,
            sensors: file.sensors as u16,
            rate_hz: meta.rate_hz,
            started_unix_ns: meta.started_unix_ns,
        };
        let mut writer = RsdWriter::create(&rsd_path(dir, *part), header)?;
        let first = &file.frames[0];
        let mut last_ns = 0u64;
        for (i, frame) in file.frames.iter().enumerate() {
            let seconds = match (unit, frame.stamp, first.stamp) {
                (TimeUnit::Seconds, Some((_, t)), Some((_, t0))) => t - t0,
                (TimeUnit::Milliseconds, Some((_, t)), Some((_, t0))) => (t - t0) / 1000.0,
                (_, Some((n, _)), Some((n0, _))) => n.saturating_sub(n0) as f64 / meta.rate_hz,
                _ => i as f64 / meta.rate_hz,
            };
            if seconds < 0.0 || (seconds * 1e9) < last_ns as f64 {
                bail!(
                    "{} line {}: its time goes back (frames must be in order)",
                    file.path.display(),
                    frame.line
                );
            }
            let host_ns = (seconds * 1e9).round() as u64;
            last_ns = host_ns;
            let tick = u32::try_from((seconds * meta.rate_hz).round() as u64)
                .context("the recording is too long for a take")?;
            writer.append(tick, host_ns, &TapeFrame::new(serial, &frame.counts))?;
        }
        writer.sync()?;
        let times = match unit {
            TimeUnit::Seconds => "time column read as seconds".to_string(),
            TimeUnit::Milliseconds => "time column read as milliseconds".to_string(),
            TimeUnit::Frames if first.stamp.is_some() => format!(
                "time column not about a poll at {} Hz in seconds or ms: frame numbers at {} Hz",
                meta.rate_hz, meta.rate_hz
            ),
            TimeUnit::Frames => format!("no time column: frames at {} Hz", meta.rate_hz),
        };
        lines.push(format!(
            "{part:>10}  {} -> tape {serial} ({}, {} sensors, by {matched}): {} frames over {:.3} s, {times}",
            file_name(&file.path),
            file_name(&tape.settings.settings.path),
            file.sensors,
            file.frames.len(),
            last_ns as f64 / 1e9,
        ));
    }
    Ok(lines)
}

/// The unit of a file's time column, from its median step against one poll at `rate_hz`.
fn time_unit(file: &RawFile, rate_hz: f64) -> TimeUnit {
    let mut steps: Vec<f64> = file
        .frames
        .windows(2)
        .filter_map(|w| Some(w[1].stamp?.1 - w[0].stamp?.1))
        .collect();
    if steps.is_empty() {
        return TimeUnit::Frames;
    }
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let about = |poll: f64| median >= poll / 2.0 && median <= poll * 2.0;
    if about(1.0 / rate_hz) {
        TimeUnit::Seconds
    } else if about(1000.0 / rate_hz) {
        TimeUnit::Milliseconds
    } else {
        TimeUnit::Frames
    }
}

/// A raw-data file's frames, its sensor count told by its first line.
fn read_raw_file(path: &Path) -> Result<RawFile> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read the raw-data file {}", path.display()))?;
    let source = path.display().to_string();
    let line_error = |line: usize, problem: LineProblem| LineError {
        source: source.clone(),
        line,
        problem,
    };
    let mut sensors = None;
    let mut frames = Vec::new();
    let mut counts = Vec::new();
    for (i, bytes) in bytes.split(|b| *b == b'\n').enumerate() {
        let line = i + 1;
        let text = line_text(bytes).map_err(|p| line_error(line, p))?;
        let sensors = match sensors {
            Some(sensors) => sensors,
            None => {
                let found = fields(text).len();
                if found == 0 {
                    continue;
                }
                let (_, n) = layout_of(found).ok_or_else(|| {
                    anyhow!(
                        "{source} line {line}: {found} numbers, which are neither a tape's \
                         counts (8 to 48, in eights) nor its frame number, time and counts"
                    )
                })?;
                *sensors.insert(n)
            }
        };
        let stamp = match parse_line(text, sensors, &mut counts).map_err(|p| line_error(line, p))? {
            RawLine::Blank => continue,
            RawLine::Counts => None,
            RawLine::Stamped { frame, time } => Some((frame, time)),
        };
        if frames
            .first()
            .is_some_and(|f: &RawFrame| f.stamp.is_some() != stamp.is_some())
        {
            bail!("{source} line {line}: the file's first frame is in the other layout (with or without frame number and time)");
        }
        frames.push(RawFrame {
            line,
            stamp,
            counts: counts.clone(),
        });
    }
    let Some(sensors) = sensors.filter(|_| !frames.is_empty()) else {
        bail!("{source}: no frames");
    };
    Ok(RawFile {
        path: path.to_path_buf(),
        sensors,
        frames,
    })
}
