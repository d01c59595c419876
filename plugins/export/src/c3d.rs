//! C3D: float, Intel byte order, points only. Each joint is three points from which its
//! position and orientation can be recovered: the joint itself (`Hips`), and points
//! [`AXIS_MM`] along its bone's local X (`Hips_X`) and Y (`Hips_Y`). Axes and units are the
//! internal frame's (X forward at homing, Y up, Z right; POINT:UNITS `mm`).
//!
//! A joint whose bone is measured by a tape that did not feed the sample (not in the
//! suit, or disconnected) is not measured: its three points get a residual of -1, which
//! C3D readers take as "invalid" (their coordinates are the homing pose's, which the
//! body model holds there). The hips, which no tape measures, are always valid.
//!
//! The header stores the last frame in 16 bits (65,535 frames: 10 min 55 s at 100 Hz).
//! Longer takes are written whole: the 16-bit counts then say 65,535, and
//! POINT:LONG_FRAMES (float) and TRIAL:ACTUAL_END_FIELD (32 bits in two words) carry the
//! true count, as readers of long trials expect. Past 2²⁴ frames (46 hours at 100 Hz) the
//! writer refuses a frame with [`C3dError::TooManyFrames`]; what it wrote stays valid.

use crate::tapes::tape_of;
use glam::Vec3;
use shapewrap::skeleton::Joint;
use shapewrap::{BodyPart, BodyPose};
use std::io::{self, Seek, SeekFrom, Write};

/// How far along the bone axes the two orientation points sit.
pub const AXIS_MM: f32 = 100.0;
/// The most frames a C3D file's 16-bit header counts hold; longer takes also carry
/// POINT:LONG_FRAMES.
pub const SHORT_FRAMES: u64 = 65_535;
/// The most frames this writer writes: POINT:LONG_FRAMES is a float, exact to 2²⁴
/// (46 hours at 100 Hz).
pub const MAX_FRAMES: u64 = 1 << 24;
/// The fourth word of a point that was measured: residual 0, no camera bits.
pub const VALID: f32 = 0.0;
/// The fourth word of a point that was not: negative, the C3D mark of an invalid point.
pub const INVALID: f32 = -1.0;

const BLOCK: usize = 512;
const LABEL_LEN: u8 = 24;
const DESCRIPTION_LEN: u8 = 40;
const INTEL: u8 = 84;
const POINT_GROUP: i8 = 1;
const ANALOG_GROUP: i8 = 2;
const TRIAL_GROUP: i8 = 3;

#[derive(Debug, thiserror::Error)]
pub enum C3dError {
    #[error(
        "a C3D file counts at most 16,777,216 frames ({} at this rate); this take is \
         longer: export it in parts",
        .0
    )]
    TooManyFrames(String),
    #[error(transparent)]
    Io(#[from] io::Error),
}

/// Streams a C3D file; the frame counts are filled in by [`C3dWriter::finish`].
pub struct C3dWriter<W: Write + Seek> {
    out: W,
    joints: Vec<Joint>,
    /// The tape that measures each joint's bone ([`tape_of`]).
    tapes: Vec<Option<BodyPart>>,
    rate_hz: f32,
    frames: u64,
    frames_at_header: u64,
    /// Where the parameter section starts, and its frame-count slots within it.
    parameters_at: u64,
    slots: FrameSlots,
    buffer: Vec<u8>,
}

impl<W: Write + Seek> C3dWriter<W> {
    /// A file of these joints' point triples at this frame rate.
    pub fn new(mut out: W, joints: Vec<Joint>, rate_hz: f32) -> io::Result<Self> {
        let points = 3 * joints.len();
        let (parameters, slots) = parameter_section(&joints, rate_hz);
        let parameter_blocks = parameters.len() / BLOCK;
        let data_start = 2 + parameter_blocks;
        let mut header = vec![0u8; BLOCK];
        let mut word = |index: usize, value: u16| {
            header[2 * (index - 1)..2 * index].copy_from_slice(&value.to_le_bytes());
        };
        word(1, u16::from_le_bytes([2, 0x50]));
        word(2, points as u16);
        word(3, 0); // analog measurements per frame
        word(4, 1); // first frame
        word(5, 0); // last frame: filled in at the end
        word(6, 0); // interpolation gap
        word(9, data_start as u16);
        word(10, 0); // analog samples per frame
        header[12..16].copy_from_slice(&(-1.0f32).to_le_bytes()); // float data
        header[20..24].copy_from_slice(&rate_hz.to_le_bytes());
        let start = out.stream_position()?;
        out.write_all(&header)?;
        out.write_all(&parameters)?;
        Ok(C3dWriter {
            out,
            tapes: joints.iter().map(|j| tape_of(*j)).collect(),
            joints,
            rate_hz,
            frames: 0,
            frames_at_header: start + 8,
            parameters_at: start + BLOCK as u64,
            slots,
            buffer: Vec::with_capacity(16 * points),
        })
    }

    pub fn frames(&self) -> u64 {
        self.frames
    }

    pub fn write_pose(&mut self, pose: &BodyPose) -> Result<(), C3dError> {
        if self.frames >= MAX_FRAMES {
            let limit = MAX_FRAMES as f32 / self.rate_hz;
            return Err(C3dError::TooManyFrames(format!(
                "{:.1} hours",
                limit / 3600.0
            )));
        }
        self.buffer.clear();
        for (joint, tape) in self.joints.iter().zip(&self.tapes) {
            let at = pose.position(*joint);
            let rotation = pose.rotation(*joint);
            let residual = match tape {
                Some(part) if !pose.is_present(*part) => INVALID,
                _ => VALID,
            };
            for point in [
                at,
                at + rotation * (Vec3::X * AXIS_MM),
                at + rotation * (Vec3::Y * AXIS_MM),
            ] {
                for v in point.to_array() {
                    self.buffer.extend_from_slice(&v.to_le_bytes());
                }
                self.buffer.extend_from_slice(&residual.to_le_bytes());
            }
        }
        self.out.write_all(&self.buffer)?;
        self.frames += 1;
        Ok(())
    }

    /// Fills in the frame counts, pads the last block and flushes. Past 65,535 frames
    /// the 16-bit counts say 65,535 and POINT:LONG_FRAMES and TRIAL:ACTUAL_END_FIELD
    /// carry the true count, as C3D readers of long trials expect.
    pub fn finish(&mut self) -> io::Result<()> {
        let end = self.out.stream_position()?;
        let short = self.frames.min(u16::MAX as u64) as u16;
        let end_field = [self.frames as u16, (self.frames >> 16) as u16];
        let at = |offset: usize| SeekFrom::Start(self.parameters_at + offset as u64);
        self.out.seek(SeekFrom::Start(self.frames_at_header))?;
        self.out.write_all(&short.to_le_bytes())?;
        self.out.seek(at(self.slots.frames))?;
        self.out.write_all(&short.to_le_bytes())?;
        self.out.seek(at(self.slots.long_frames))?;
        self.out.write_all(&(self.frames as f32).to_le_bytes())?;
        self.out.seek(at(self.slots.end_field))?;
        self.out.write_all(&end_field[0].to_le_bytes())?;
        self.out.write_all(&end_field[1].to_le_bytes())?;
        self.out.seek(SeekFrom::Start(end))?;
        let padding = (BLOCK - (end as usize % BLOCK)) % BLOCK;
        self.out.write_all(&vec![0u8; padding])?;
        // the padding is written each time: finish once, at the end
        self.out.flush()
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Point labels: the joint, then its two axis points.
pub fn labels(joint: Joint) -> [String; 3] {
    [
        joint.name().to_string(),
        format!("{}_X", joint.name()),
        format!("{}_Y", joint.name()),
    ]
}

/// Where, in the parameter section, the values that carry the frame count sit.
#[derive(Clone, Copy, Debug, Default)]
struct FrameSlots {
    /// POINT:FRAMES (int16; 65,535 at most).
    frames: usize,
    /// POINT:LONG_FRAMES (float): the count for any length.
    long_frames: usize,
    /// TRIAL:ACTUAL_END_FIELD (two int16 words, low first).
    end_field: usize,
}

/// Which parameter values are filled in later.
#[derive(Clone, Copy, PartialEq)]
enum Slot {
    Frames,
    LongFrames,
    EndField,
    DataStart,
}

/// The parameter section, padded to whole blocks, and where its frame counts go.
fn parameter_section(joints: &[Joint], rate_hz: f32) -> (Vec<u8>, FrameSlots) {
    let points = 3 * joints.len();
    let (labels, descriptions): (Vec<String>, Vec<String>) = joints
        .iter()
        .flat_map(|j| {
            let [at, x, y] = labels(*j);
            [
                (at, format!("{j}")),
                (x, format!("{j}, {AXIS_MM} mm along its bone's X")),
                (y, format!("{j}, {AXIS_MM} mm along its bone's Y")),
            ]
        })
        .unzip();
    let scalar = |v: i16| Data::Int(vec![v], vec![]);
    let float = |v: f32| Data::Float(vec![v], vec![]);
    let p = POINT_GROUP;
    let entries: Vec<(Entry, Option<Slot>)> = vec![
        (group("POINT", p, "3-D point data"), None),
        (group("ANALOG", ANALOG_GROUP, "analog data"), None),
        (group("TRIAL", TRIAL_GROUP, "the trial"), None),
        (
            parameter(p, "USED", "points per frame", scalar(points as i16)),
            None,
        ),
        (
            parameter(p, "SCALE", "negative: float data", float(-1.0)),
            None,
        ),
        (
            parameter(p, "RATE", "frames per second", float(rate_hz)),
            None,
        ),
        (
            parameter(p, "FRAMES", "frames (65535 at most)", scalar(0)),
            Some(Slot::Frames),
        ),
        (
            parameter(p, "LONG_FRAMES", "frames, any number", float(0.0)),
            Some(Slot::LongFrames),
        ),
        (
            parameter(p, "DATA_START", "first block of point data", scalar(0)),
            Some(Slot::DataStart),
        ),
        (
            parameter(p, "UNITS", "point units", Data::Chars(vec!["mm".into()], 2)),
            None,
        ),
        (
            parameter(p, "LABELS", "point labels", Data::Chars(labels, LABEL_LEN)),
            None,
        ),
        (
            parameter(
                p,
                "DESCRIPTIONS",
                "point descriptions",
                Data::Chars(descriptions, DESCRIPTION_LEN),
            ),
            None,
        ),
        (
            parameter(ANALOG_GROUP, "USED", "analog channels", scalar(0)),
            None,
        ),
        (
            parameter(
                ANALOG_GROUP,
                "RATE",
                "analog samples per second",
                float(0.0),
            ),
            None,
        ),
        (
            parameter(
                TRIAL_GROUP,
                "ACTUAL_START_FIELD",
                "first frame",
                Data::Int(vec![1, 0], vec![2]),
            ),
            None,
        ),
        (
            parameter(
                TRIAL_GROUP,
                "ACTUAL_END_FIELD",
                "last frame",
                Data::Int(vec![0, 0], vec![2]),
            ),
            Some(Slot::EndField),
        ),
    ];
    let length: usize = 4 + entries.iter().map(|(e, _)| e.bytes.len()).sum::<usize>();
    let blocks = length.div_ceil(BLOCK);
    let mut section = vec![0x01, 0x50, blocks as u8, INTEL];
    let mut slots = FrameSlots::default();
    let last = entries.len() - 1;
    for (i, (mut entry, slot)) in entries.into_iter().enumerate() {
        if i == last {
            // an offset of 0 ends the section
            let name_len = entry.bytes[0] as usize;
            entry.bytes[2 + name_len..4 + name_len].copy_from_slice(&0i16.to_le_bytes());
        }
        let at = section.len() + entry.value_at;
        match slot {
            Some(Slot::Frames) => slots.frames = at,
            Some(Slot::LongFrames) => slots.long_frames = at,
            Some(Slot::EndField) => slots.end_field = at,
            Some(Slot::DataStart) => {
                let data_start = (2 + blocks) as i16;
                entry.bytes[entry.value_at..entry.value_at + 2]
                    .copy_from_slice(&data_start.to_le_bytes());
            }
            None => {}
        }
        section.extend_from_slice(&entry.bytes);
    }
    section.resize(blocks * BLOCK, 0);
    (section, slots)
}

/// A group or parameter record, and where its value starts.
struct Entry {
    bytes: Vec<u8>,
    value_at: usize,
}

enum Data {
    Int(Vec<i16>, Vec<u8>),
    Float(Vec<f32>, Vec<u8>),
    /// Strings padded with spaces to a fixed length.
    Chars(Vec<String>, u8),
}

fn group(name: &str, id: i8, description: &str) -> Entry {
    let mut entry = vec![name.len() as u8, (-id) as u8];
    entry.extend_from_slice(name.as_bytes());
    let next = 2 + 1 + description.len();
    entry.extend_from_slice(&(next as i16).to_le_bytes());
    entry.push(description.len() as u8);
    entry.extend_from_slice(description.as_bytes());
    Entry {
        bytes: entry,
        value_at: 0,
    }
}

fn parameter(group: i8, name: &str, description: &str, data: Data) -> Entry {
    // the element size (-1 for characters), the dimensions, the values
    let (kind, dims, values): (i8, Vec<u8>, Vec<u8>) = match data {
        Data::Int(values, dims) => (
            2,
            dims,
            values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ),
        Data::Float(values, dims) => (
            4,
            dims,
            values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ),
        Data::Chars(strings, width) => {
            let dims = if strings.len() == 1 && width as usize == strings[0].len() {
                vec![width]
            } else {
                vec![width, strings.len() as u8]
            };
            let bytes = strings
                .iter()
                .flat_map(|s| {
                    let mut bytes: Vec<u8> = s.bytes().take(width as usize).collect();
                    bytes.resize(width as usize, b' ');
                    bytes
                })
                .collect();
            (-1, dims, bytes)
        }
    };
    let mut body = vec![kind as u8, dims.len() as u8];
    body.extend_from_slice(&dims);
    let value_at = body.len();
    body.extend_from_slice(&values);
    body.push(description.len() as u8);
    body.extend_from_slice(description.as_bytes());
    let mut entry = vec![name.len() as u8, group as u8];
    entry.extend_from_slice(name.as_bytes());
    entry.extend_from_slice(&((2 + body.len()) as i16).to_le_bytes());
    let value_at = entry.len() + value_at;
    entry.extend_from_slice(&body);
    Entry {
        bytes: entry,
        value_at,
    }
}
