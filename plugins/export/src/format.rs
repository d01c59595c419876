//! [`Format`]: the one list of joint-data formats, and everything that differs between
//! them outside their writers: the name the command line takes, the file a take's folder
//! gets, the label people read, whether the output server can send it, and opening its
//! writer. A new format is a variant here (with its writer module, and its arm of
//! `capture::outputs::after_trigger_export`, the triggered takes' boxes); the command
//! line (its flags and their help), the Output Settings (their boxes and their file's
//! keys), the capture's files, the studio's list of takes and the output server
//! follow from this table.

use crate::bvh::{BvhSkeleton, BvhWriter};
use crate::c3d::C3dWriter;
use crate::gpo::{GpoLayout, GpoWriter};
use crate::mobu::MobuWriter;
use crate::pbt::{PbtLayout, PbtWriter};
use crate::text::Delimiter;
use crate::writer::{LineWriter, PoseWriter};
use shapewrap::{BodyModel, BodyPart, Joint};
use std::fs::File;
use std::io::{self, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// A joint-data format (the Output Settings' format boxes). In the order files are
/// opened and listed (`Ord`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Format {
    /// Biovision hierarchy ([`crate::bvh`]).
    Bvh,
    /// C3D, three points per joint ([`crate::c3d`]).
    C3d,
    /// ShapeRecorder's Global Position and Orientation text ([`crate::gpo`]).
    Gpo,
    /// MotionBuilder / Quest3D / Virtools quaternion text ([`crate::mobu`]).
    Mobu,
    /// Position/Bend/Twist text, per tape and region ([`crate::pbt`]).
    Pbt,
}

/// A writer's file being made.
pub type BoxedWriter = Box<dyn PoseWriter + Send + Sync>;

/// What a writer is opened for: the suit and its rate, and the user's choices.
#[derive(Clone, Copy, Debug)]
pub struct WriterOptions<'a> {
    /// Solves the poses (BVH offsets, the MotionBuilder base pose, region lengths).
    pub model: &'a BodyModel,
    /// The tapes the suit has (the GPO and Position/Bend/Twist columns).
    pub parts: &'a [BodyPart],
    pub rate_hz: f64,
    /// BVH with toe joints (some packages take toes, some do not).
    pub toes: bool,
    /// Between the numbers of GPO and Position/Bend/Twist text; MotionBuilder text is
    /// always space-delimited, as its plug-ins read it.
    pub delimiter: Delimiter,
}

/// Why a file could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("cannot create {}", .path.display())]
    Create {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// The file was created, but its header could not be written.
    #[error("writing {}", .path.display())]
    Start {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

impl Format {
    /// Every format, in the order files are opened and listed.
    pub const ALL: [Format; 5] = [
        Format::Bvh,
        Format::C3d,
        Format::Gpo,
        Format::Mobu,
        Format::Pbt,
    ];

    /// Every format in the Output Settings' order: the manual's dialog shows the boxes
    /// so, and the settings file has their keys so.
    pub const SETTINGS_ORDER: [Format; 5] = [
        Format::Gpo,
        Format::C3d,
        Format::Bvh,
        Format::Mobu,
        Format::Pbt,
    ];

    /// Its name on the command line (`--export gpo`, `--gpo FILE`, `serve --format`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::C3d => "c3d",
            Format::Gpo => "gpo",
            Format::Mobu => "mobu",
            Format::Pbt => "pbt",
        }
    }

    /// Every format's name, for help texts: `bvh, c3d, gpo, mobu, pbt`.
    pub fn names() -> String {
        let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
        names.join(", ")
    }

    /// Its box's key in the Output Settings file and in `shapestudio settings KEY=VALUE`
    /// (`bvh = true`): the names the settings have always had, which users' files hold.
    pub fn settings_key(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::C3d => "c3d",
            Format::Gpo => "global_position_and_orientation",
            Format::Mobu => "motionbuilder",
            Format::Pbt => "position_bend_twist",
        }
    }

    /// The help of its file flag (`--bvh FILE`, …).
    pub fn flag_help(self) -> &'static str {
        match self {
            Format::Bvh => "Write BVH here",
            Format::C3d => "Write C3D here (3 points per joint)",
            Format::Gpo => "Write Global Position and Orientation text here",
            Format::Mobu => "Write MotionBuilder / Quest3D / Virtools quaternion text here",
            Format::Pbt => "Write Position/Bend/Twist text here (per tape, per region)",
        }
    }

    /// Its name for people (the Output Settings, the server's first line).
    pub fn label(self) -> &'static str {
        match self {
            Format::Bvh => "BVH",
            Format::C3d => "C3D",
            Format::Gpo => "Global Position and Orientation",
            Format::Mobu => "MotionBuilder",
            Format::Pbt => "Position/Bend/Twist",
        }
    }

    /// What follows a take's name in its file in the take's folder: `shot1/shot1.bvh`,
    /// `shot1.c3d`, `shot1.txt` (GPO, ShapeRecorder's own), `shot1.mobu.txt`,
    /// `shot1.pbt.txt`.
    pub fn suffix(self) -> &'static str {
        match self {
            Format::Bvh => ".bvh",
            Format::C3d => ".c3d",
            Format::Gpo => ".txt",
            Format::Mobu => ".mobu.txt",
            Format::Pbt => ".pbt.txt",
        }
    }

    /// The output server can send it: a line of text per sample (the manual offers
    /// these two). The same as [`Format::line_writer`] giving one.
    pub fn streams(self) -> bool {
        matches!(self, Format::Gpo | Format::Mobu)
    }

    /// The streamed formats' names, for messages: `gpo or mobu`.
    pub fn streamed_names() -> String {
        let names: Vec<&str> = Format::ALL
            .iter()
            .filter(|f| f.streams())
            .map(|f| f.name())
            .collect();
        names.join(" or ")
    }

    /// The streamed formats' names with their labels, for help texts: `gpo (Global
    /// Position and Orientation) or mobu (MotionBuilder)`.
    pub fn streamed_names_and_labels() -> String {
        let names: Vec<String> = Format::ALL
            .iter()
            .filter(|f| f.streams())
            .map(|f| format!("{} ({})", f.name(), f.label()))
            .collect();
        names.join(" or ")
    }

    /// Creates `path` (buffered) and starts its file.
    pub fn open(self, path: &Path, options: &WriterOptions) -> Result<BoxedWriter, OpenError> {
        let file = File::create(path).map_err(|source| OpenError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        self.open_in(BufWriter::new(file), options)
            .map_err(|source| OpenError::Start {
                path: path.to_path_buf(),
                source,
            })
    }

    /// Starts its file in `out` (BVH and C3D seek back to fill in their frame counts).
    pub fn open_in<W>(self, out: W, options: &WriterOptions) -> io::Result<BoxedWriter>
    where
        W: Write + Seek + Send + Sync + 'static,
    {
        let WriterOptions {
            model,
            parts,
            rate_hz,
            toes,
            delimiter,
        } = *options;
        Ok(match self {
            Format::Bvh => Box::new(BvhWriter::new(
                out,
                BvhSkeleton::new(model, toes),
                1.0 / rate_hz,
            )?),
            Format::C3d => Box::new(C3dWriter::new(out, Joint::ALL.to_vec(), rate_hz as f32)?),
            Format::Gpo => Box::new(GpoWriter::new(out, GpoLayout::new(parts), delimiter)),
            // always the manual's 256 columns, space-delimited
            Format::Mobu => Box::new(MobuWriter::new(out, model)),
            Format::Pbt => Box::new(PbtWriter::new(out, PbtLayout::new(model, parts), delimiter)),
        })
    }

    /// Its lines, one a sample, for the output server; `None` for a format it cannot
    /// send ([`Format::streams`]). GPO lines follow `delimiter`, as the GPO files do;
    /// MotionBuilder lines are space-delimited, as the files.
    pub fn line_writer(self, options: &WriterOptions) -> Option<Box<dyn LineWriter + Send + Sync>> {
        match self {
            Format::Gpo => Some(Box::new(GpoWriter::new(
                Vec::new(),
                GpoLayout::new(options.parts),
                options.delimiter,
            ))),
            Format::Mobu => Some(Box::new(MobuWriter::new(Vec::new(), options.model))),
            Format::Bvh | Format::C3d | Format::Pbt => None,
        }
    }
}

/// The command line's names ([`Format::name`]), by hand rather than derived so that
/// they are this table's.
#[cfg(feature = "clap")]
impl clap::ValueEnum for Format {
    fn value_variants<'a>() -> &'a [Self] {
        &Format::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(self.label()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::sim::{Motion, SimPerformer};
    use shapewrap::Subject;
    use std::io::Cursor;

    #[test]
    fn names_and_suffixes_are_each_formats_own() {
        let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(names, ["bvh", "c3d", "gpo", "mobu", "pbt"]);
        for (k, a) in Format::ALL.iter().enumerate() {
            for b in &Format::ALL[k + 1..] {
                assert_ne!(a.suffix(), b.suffix());
                assert_ne!(a.label(), b.label());
                assert!(a < b, "ALL is in order");
            }
        }
        assert_eq!(Format::streamed_names(), "gpo or mobu");
        assert_eq!(
            Format::streamed_names_and_labels(),
            "gpo (Global Position and Orientation) or mobu (MotionBuilder)"
        );
        assert_eq!(Format::names(), "bvh, c3d, gpo, mobu, pbt");
    }

    #[test]
    fn the_settings_order_and_keys_cover_every_format_once() {
        let mut sorted = Format::SETTINGS_ORDER;
        sorted.sort();
        assert_eq!(sorted, Format::ALL, "each format once");
        let keys: Vec<&str> = Format::SETTINGS_ORDER
            .iter()
            .map(|f| f.settings_key())
            .collect();
        // the keys users' files hold, in the file's order
        assert_eq!(
            keys,
            [
                "global_position_and_orientation",
                "c3d",
                "bvh",
                "motionbuilder",
                "position_bend_twist"
            ]
        );
        for (k, a) in Format::ALL.iter().enumerate() {
            for b in &Format::ALL[k + 1..] {
                assert_ne!(a.flag_help(), b.flag_help());
            }
        }
    }

    #[test]
    fn every_format_opens_and_writes_and_the_streamed_ones_give_lines() {
        let model = BodyModel::new(Subject::default(), 5);
        let options = WriterOptions {
            model: &model,
            parts: &BodyPart::ALL,
            rate_hz: 100.0,
            toes: true,
            delimiter: Delimiter::Comma,
        };
        let pose = SimPerformer::new(Subject::default(), 1).truth(Motion::Walk, 0.5);
        for format in Format::ALL {
            let mut writer = format.open_in(Cursor::new(Vec::new()), &options).unwrap();
            writer.write_pose(&pose, 0.0).unwrap();
            writer.finish().unwrap();
            let lines = format.line_writer(&options);
            assert_eq!(lines.is_some(), format.streams(), "{format:?}");
            if let Some(mut lines) = lines {
                let line = lines.line(&pose, 10.0);
                assert!(line.ends_with(b"\n"), "{format:?}");
                assert_eq!(line.iter().filter(|b| **b == b'\n').count(), 1);
            }
        }
    }

    #[test]
    fn a_file_that_cannot_be_created_is_named() {
        let model = BodyModel::new(Subject::default(), 5);
        let options = WriterOptions {
            model: &model,
            parts: &BodyPart::ALL,
            rate_hz: 100.0,
            toes: false,
            delimiter: Delimiter::Space,
        };
        let path = Path::new("/nonexistent-folder/take.bvh");
        let Err(e) = Format::Bvh.open(path, &options) else {
            panic!("created");
        };
        assert!(matches!(e, OpenError::Create { .. }));
        assert_eq!(e.to_string(), "cannot create /nonexistent-folder/take.bvh");
    }

    #[cfg(feature = "clap")]
    #[test]
    fn the_command_line_takes_the_names() {
        use clap::ValueEnum;
        for format in Format::ALL {
            assert_eq!(Format::from_str(format.name(), false), Ok(format));
        }
        assert!(Format::from_str("txt", false).is_err());
    }
}
