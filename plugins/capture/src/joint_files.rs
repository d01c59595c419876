//! Joint-data files: which to write ([`JointFiles`], each [`Format`] to a path, or
//! [`AutoExport`], the formats to write into each closed take's folder), opening them,
//! and completing them.

use anyhow::{bail, Result};
use export::{BoxedWriter, Delimiter, Format, JointRecording, WriterOptions};
use shapewrap::{BodyModel, BodyPart};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The joint-data files a user asked for (the Output Settings' format boxes, or the
/// command line's `--bvh FILE` and the like).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointFiles {
    /// Each format's file, in [`Format`]'s order.
    pub files: BTreeMap<Format, PathBuf>,
    /// BVH with toe joints.
    pub toes: bool,
    pub delimiter: Delimiter,
}

/// Formats to write next to each raw take when it closes (triggered recording).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AutoExport {
    pub formats: Vec<Format>,
    pub toes: bool,
    pub delimiter: Delimiter,
}

impl AutoExport {
    /// The files in the take's folder, named after it with each format's
    /// [`Format::suffix`]: `shot1/shot1.bvh`, `shot1.c3d`, `shot1.txt` (GPO),
    /// `shot1.mobu.txt`, `shot1.pbt.txt`.
    pub fn files_for(&self, take: &Path) -> JointFiles {
        let name = take.file_name().unwrap_or_default().to_string_lossy();
        JointFiles {
            files: self
                .formats
                .iter()
                .map(|format| (*format, take.join(format!("{name}{}", format.suffix()))))
                .collect(),
            toes: self.toes,
            delimiter: self.delimiter,
        }
    }
}

/// An open joint-data file.
pub type OpenWriter = (BoxedWriter, PathBuf);

impl JointFiles {
    /// The files of `files` that are given (`None`: not asked for).
    pub fn new(
        files: impl IntoIterator<Item = (Format, Option<PathBuf>)>,
        toes: bool,
        delimiter: Delimiter,
    ) -> Self {
        JointFiles {
            files: files
                .into_iter()
                .filter_map(|(format, path)| Some((format, path?)))
                .collect(),
            toes,
            delimiter,
        }
    }

    pub fn paths(&self) -> Vec<&PathBuf> {
        self.files.values().collect()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Creates every file, for a suit of `parts` solved by `model`, at `rate_hz`; if any
    /// cannot be created, fails naming every one that could not.
    pub fn open(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<Vec<OpenWriter>> {
        let (writers, failures) = self.open_each(model, parts, rate_hz);
        if !failures.is_empty() {
            bail!("{}", reasons(failures));
        }
        Ok(writers)
    }

    /// Every file created, in a [`JointRecording`] at `rate_hz`; if any cannot be
    /// created, fails naming every one that could not (a live capture's files).
    pub fn open_recording(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<JointRecording> {
        let mut recording = JointRecording::new(rate_hz);
        for (writer, path) in self.open(model, parts, rate_hz)? {
            recording.add(writer, path);
        }
        Ok(recording)
    }

    /// Creates every file it can; the others come back with why, so that an export
    /// can still write the rest.
    pub fn open_each(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> (Vec<OpenWriter>, Vec<(PathBuf, String)>) {
        let options = WriterOptions {
            model,
            parts,
            rate_hz,
            toes: self.toes,
            delimiter: self.delimiter,
        };
        let mut writers: Vec<OpenWriter> = Vec::new();
        let mut failures = Vec::new();
        for (format, path) in &self.files {
            match format.open(path, &options) {
                Ok(writer) => writers.push((writer, path.clone())),
                // the cause after the file: "cannot create x.bvh: Permission denied"
                Err(e) => failures.push((path.clone(), format!("{:#}", anyhow::Error::new(e)))),
            }
        }
        (writers, failures)
    }

    /// Every file it can create, in a [`JointRecording`] at `rate_hz`; those that could
    /// not be created are in it as failures, reported when it finishes. Fails only when
    /// none could be.
    pub(crate) fn recording(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<JointRecording> {
        let (writers, failures) = self.open_each(model, parts, rate_hz);
        if writers.is_empty() && !failures.is_empty() {
            bail!("{}", reasons(failures));
        }
        let mut recording = JointRecording::new(rate_hz);
        for (writer, path) in writers {
            recording.add(writer, path);
        }
        for (path, why) in failures {
            recording.add_failed(path, why);
        }
        Ok(recording)
    }
}

/// Each failure's why, a line each.
fn reasons(failures: Vec<(PathBuf, String)>) -> String {
    let why: Vec<String> = failures.into_iter().map(|(_, why)| why).collect();
    why.join("\n")
}

/// Completes the files; fails if any file failed, naming each with why, and the files
/// that were completed all the same.
pub(crate) fn finish(recording: &mut JointRecording) -> Result<()> {
    let finished = recording.finish();
    if finished.failures.is_empty() {
        return Ok(());
    }
    let complete: Vec<String> = finished
        .complete
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    bail!(
        "{}\n{}",
        finished.failures.join("\n"),
        if complete.is_empty() {
            "no file was completed".to_string()
        } else {
            format!("completed all the same: {}", complete.join(", "))
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_takes_files_are_named_after_it_in_its_folder() {
        let export = AutoExport {
            formats: vec![Format::Gpo, Format::Pbt, Format::Bvh],
            toes: true,
            delimiter: Delimiter::Comma,
        };
        let files = export.files_for(Path::new("takes/shot1"));
        let names: Vec<String> = files
            .paths()
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        assert_eq!(
            names,
            [
                "takes/shot1/shot1.bvh",
                "takes/shot1/shot1.txt",
                "takes/shot1/shot1.pbt.txt"
            ]
        );
        assert!(files.toes);
        assert_eq!(files.delimiter, Delimiter::Comma);
    }

    #[test]
    fn only_the_files_given_are_written() {
        let files = JointFiles::new(
            [
                (Format::Bvh, None),
                (Format::C3d, Some(PathBuf::from("a.c3d"))),
                (Format::Gpo, None),
            ],
            false,
            Delimiter::Space,
        );
        assert_eq!(files.paths(), [&PathBuf::from("a.c3d")]);
        assert!(JointFiles::new([(Format::Mobu, None)], false, Delimiter::Space).is_empty());
    }
}
