//! C3D: float, Intel byte order, points only. Each joint is three points from which its
//! position and orientation can be recovered: the joint itself (`Hips`), and points
//! [`AXIS_MM`] along its bone's local X (`Hips_X`) and Y (`Hips_Y`). Axes and units are the
//! internal frame's (X forward at homing, Y up, Z right; POINT:UNITS `mm`).
//!
//! The header stores the last frame as 16 bits, so a C3D file holds at most 65,535
//! frames (10 min 55 s at 100 Hz): past that the writer refuses the frame with
//! [`C3dError::TooManyFrames`], and what it has written stays a valid file.

use glam::Vec3;
use shapewrap::skeleton::Joint;
use shapewrap::BodyPose;
use std::io::{self, Seek, SeekFrom, Write};

/// How far along the bone axes the two orientation points sit.
pub const AXIS_MM: f32 = 100.0;
/// The most frames a C3D file can say it has.
pub const MAX_FRAMES: u64 = 65_535;

const BLOCK: usize = 512;
const LABEL_LEN: u8 = 24;
const DESCRIPTION_LEN: u8 = 40;
const INTEL: u8 = 84;
const POINT_GROUP: i8 = 1;
const ANALOG_GROUP: i8 = 2;

#[derive(Debug, thiserror::Error)]
pub enum C3dError {
    #[error(
        "C3D holds at most 65,535 frames ({} at this rate); this take is longer: export \
         it in parts, or to BVH or text",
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
    rate_hz: f32,
    frames: u64,
    frames_at_header: u64,
    frames_at_parameter: u64,
    buffer: Vec<u8>,
}

impl<W: Write + Seek> C3dWriter<W> {
    /// A file of these joints' point triples at this frame rate.
    pub fn new(mut out: W, joints: Vec<Joint>, rate_hz: f32) -> io::Result<Self> {
        let points = 3 * joints.len();
        let (parameters, frames_offset) = parameter_section(&joints, rate_hz);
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
            joints,
            rate_hz,
            frames: 0,
            frames_at_header: start + 8,
            frames_at_parameter: start + BLOCK as u64 + frames_offset as u64,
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
                "{} min {:.0} s",
                (limit / 60.0).floor(),
                limit % 60.0
            )));
        }
        self.buffer.clear();
        for joint in &self.joints {
            let at = pose.position(*joint);
            let rotation = pose.rotation(*joint);
            for point in [
                at,
                at + rotation * (Vec3::X * AXIS_MM),
                at + rotation * (Vec3::Y * AXIS_MM),
            ] {
                for v in point.to_array() {
                    self.buffer.extend_from_slice(&v.to_le_bytes());
                }
                // residual 0 and no camera bits: a valid, measured point
                self.buffer.extend_from_slice(&0f32.to_le_bytes());
            }
        }
        self.out.write_all(&self.buffer)?;
        self.frames += 1;
        Ok(())
    }

    /// Fills in the frame counts, pads the last block and flushes.
    pub fn finish(&mut self) -> io::Result<()> {
        let end = self.out.stream_position()?;
        let frames = self.frames as u16; // at most MAX_FRAMES
        self.out.seek(SeekFrom::Start(self.frames_at_header))?;
        self.out.write_all(&frames.to_le_bytes())?;
        self.out.seek(SeekFrom::Start(self.frames_at_parameter))?;
        self.out.write_all(&frames.to_le_bytes())?;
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

/// The parameter section, padded to whole blocks, and the offset of POINT:FRAMES' value.
fn parameter_section(joints: &[Joint], rate_hz: f32) -> (Vec<u8>, usize) {
    let points = 3 * joints.len();
    let mut entries: Vec<Vec<u8>> = vec![
        group("POINT", POINT_GROUP, "3-D point data"),
        group("ANALOG", ANALOG_GROUP, "analog data"),
        parameter(
            POINT_GROUP,
            "USED",
            "points per frame",
            Data::Int(vec![points as i16], vec![]),
        ),
        parameter(
            POINT_GROUP,
            "SCALE",
            "negative: float data",
            Data::Float(vec![-1.0], vec![]),
        ),
        parameter(
            POINT_GROUP,
            "RATE",
            "frames per second",
            Data::Float(vec![rate_hz], vec![]),
        ),
    ];
    let frames_entry = entries.len();
    const FRAMES_DESCRIPTION: &str = "frames in the file";
    const DATA_START_DESCRIPTION: &str = "first block of point data";
    entries.push(parameter(
        POINT_GROUP,
        "FRAMES",
        FRAMES_DESCRIPTION,
        Data::Int(vec![0], vec![]),
    ));
    entries.push(parameter(
        POINT_GROUP,
        "DATA_START",
        DATA_START_DESCRIPTION,
        Data::Int(vec![0], vec![]),
    ));
    // a scalar's two bytes sit just before its description's length and text
    let value_at = |entry: &Vec<u8>, description: &str| entry.len() - description.len() - 1 - 2;
    entries.push(parameter(
        POINT_GROUP,
        "UNITS",
        "point units",
        Data::Chars(vec!["mm".into()], 2),
    ));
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
    entries.push(parameter(
        POINT_GROUP,
        "LABELS",
        "point labels",
        Data::Chars(labels, LABEL_LEN),
    ));
    entries.push(parameter(
        POINT_GROUP,
        "DESCRIPTIONS",
        "point descriptions",
        Data::Chars(descriptions, DESCRIPTION_LEN),
    ));
    entries.push(parameter(
        ANALOG_GROUP,
        "USED",
        "analog channels",
        Data::Int(vec![0], vec![]),
    ));
    entries.push(parameter(
        ANALOG_GROUP,
        "RATE",
        "analog samples per second",
        Data::Float(vec![0.0], vec![]),
    ));

    // the blocks the section needs, then DATA_START can be set
    let length: usize = 4 + entries.iter().map(Vec::len).sum::<usize>();
    let blocks = length.div_ceil(BLOCK);
    let data_start = (2 + blocks) as i16;
    let data_start_entry = frames_entry + 1;
    let at = value_at(&entries[data_start_entry], DATA_START_DESCRIPTION);
    entries[data_start_entry][at..at + 2].copy_from_slice(&data_start.to_le_bytes());

    let mut section = vec![0x01, 0x50, blocks as u8, INTEL];
    let mut frames_offset = 0;
    let last = entries.len() - 1;
    for (i, mut entry) in entries.into_iter().enumerate() {
        if i == last {
            // an offset of 0 ends the section
            let name_len = entry[0] as usize;
            entry[2 + name_len..4 + name_len].copy_from_slice(&0i16.to_le_bytes());
        }
        if i == frames_entry {
            frames_offset = section.len() + value_at(&entry, FRAMES_DESCRIPTION);
        }
        section.extend_from_slice(&entry);
    }
    section.resize(blocks * BLOCK, 0);
    (section, frames_offset)
}

enum Data {
    Int(Vec<i16>, Vec<u8>),
    Float(Vec<f32>, Vec<u8>),
    /// Strings padded with spaces to a fixed length.
    Chars(Vec<String>, u8),
}

fn group(name: &str, id: i8, description: &str) -> Vec<u8> {
    let mut entry = vec![name.len() as u8, (-id) as u8];
    entry.extend_from_slice(name.as_bytes());
    let next = 2 + 1 + description.len();
    entry.extend_from_slice(&(next as i16).to_le_bytes());
    entry.push(description.len() as u8);
    entry.extend_from_slice(description.as_bytes());
    entry
}

fn parameter(group: i8, name: &str, description: &str, data: Data) -> Vec<u8> {
    let mut body: Vec<u8> = Vec::new();
    match data {
        Data::Int(values, dims) => {
            body.push(2);
            body.push(dims.len() as u8);
            body.extend_from_slice(&dims);
            for v in values {
                body.extend_from_slice(&v.to_le_bytes());
            }
        }
        Data::Float(values, dims) => {
            body.push(4);
            body.push(dims.len() as u8);
            body.extend_from_slice(&dims);
            for v in values {
                body.extend_from_slice(&v.to_le_bytes());
            }
        }
        Data::Chars(strings, width) => {
            body.push((-1i8) as u8);
            if strings.len() == 1 && width as usize == strings[0].len() {
                body.push(1);
                body.push(width);
            } else {
                body.push(2);
                body.push(width);
                body.push(strings.len() as u8);
            }
            for s in strings {
                let mut bytes: Vec<u8> = s.bytes().take(width as usize).collect();
                bytes.resize(width as usize, b' ');
                body.extend_from_slice(&bytes);
            }
        }
    }
    body.push(description.len() as u8);
    body.extend_from_slice(description.as_bytes());
    let mut entry = vec![name.len() as u8, group as u8];
    entry.extend_from_slice(name.as_bytes());
    entry.extend_from_slice(&((2 + body.len()) as i16).to_le_bytes());
    entry.extend_from_slice(&body);
    entry
}
