//! Joint-data files: which to write ([`JointFiles`], each [`Format`] to a path, or
//! [`AutoExport`], the formats to write into each closed take's folder), opening them,
//! and completing them; what failed is a [`FilesError`] of [`ExportFailure`]s.

use export::{BoxedWriter, Delimiter, ExportFailure, Format, JointRecording, WriterOptions};
use shapewrap::{BodyModel, BodyPart};
use std::collections::BTreeMap;
use std::fmt;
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

/// Why a set of joint-data files failed, each file with its [`ExportFailure`].
#[derive(Clone, Debug, PartialEq)]
pub enum FilesError {
    /// These files could not be created (a live capture: any; an export: all).
    Open(Vec<ExportFailure>),
    /// These files failed; those in `complete` were completed all the same.
    Finish {
        failures: Vec<ExportFailure>,
        complete: Vec<PathBuf>,
    },
}

impl FilesError {
    /// Every file that failed.
    pub fn failures(&self) -> &[ExportFailure] {
        match self {
            FilesError::Open(failures) | FilesError::Finish { failures, .. } => failures,
        }
    }
}

/// A line per file that failed, then (completing) the files completed all the same.
impl fmt::Display for FilesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, failure) in self.failures().iter().enumerate() {
            if k > 0 {
                f.write_str("\n")?;
            }
            write!(f, "{failure}")?;
        }
        let FilesError::Finish { complete, .. } = self else {
            return Ok(());
        };
        if complete.is_empty() {
            return f.write_str("\nno file was completed");
        }
        let complete: Vec<String> = complete.iter().map(|p| p.display().to_string()).collect();
        write!(f, "\ncompleted all the same: {}", complete.join(", "))
    }
}

impl std::error::Error for FilesError {}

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
    ) -> Result<Vec<OpenWriter>, FilesError> {
        let (writers, failures) = self.open_each(model, parts, rate_hz);
        if !failures.is_empty() {
            return Err(FilesError::Open(failures));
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
    ) -> Result<JointRecording, FilesError> {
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
    ) -> (Vec<OpenWriter>, Vec<ExportFailure>) {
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
                Err(e) => failures.push(ExportFailure::from(e)),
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
    ) -> Result<JointRecording, FilesError> {
        let (writers, failures) = self.open_each(model, parts, rate_hz);
        if writers.is_empty() && !failures.is_empty() {
            return Err(FilesError::Open(failures));
        }
        let mut recording = JointRecording::new(rate_hz);
        for (writer, path) in writers {
            recording.add(writer, path);
        }
        for failure in failures {
            recording.add_failed(failure);
        }
        Ok(recording)
    }
}

/// Completes the files; fails if any file failed, naming each with why, and the files
/// that were completed all the same.
pub(crate) fn finish(recording: &mut JointRecording) -> Result<(), FilesError> {
    let finished = recording.finish();
    if finished.failures.is_empty() {
        return Ok(());
    }
    Err(FilesError::Finish {
        failures: finished.failures,
        complete: finished.complete,
    })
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

    fn denied(path: &str) -> ExportFailure {
        ExportFailure {
            path: path.into(),
            stage: export::ExportStage::Create,
            why: "Permission denied".into(),
        }
    }

    /// The lines people read, as they were before failures were data.
    #[test]
    fn the_files_errors_read_as_before() {
        let open = FilesError::Open(vec![denied("a.bvh"), denied("b.c3d")]);
        assert_eq!(
            open.to_string(),
            "cannot create a.bvh: Permission denied\ncannot create b.c3d: Permission denied"
        );
        let none = FilesError::Finish {
            failures: vec![denied("a.bvh")],
            complete: vec![],
        };
        assert_eq!(
            none.to_string(),
            "cannot create a.bvh: Permission denied\nno file was completed"
        );
        let some = FilesError::Finish {
            failures: vec![denied("a.bvh")],
            complete: vec!["b.txt".into(), "c.c3d".into()],
        };
        assert_eq!(
            some.to_string(),
            "cannot create a.bvh: Permission denied\ncompleted all the same: b.txt, c.c3d"
        );
    }

    #[test]
    fn a_file_that_cannot_be_created_is_a_failure_of_its_own() {
        let files = JointFiles::new(
            [
                (Format::Bvh, Some(PathBuf::from("/nonexistent-dir/a.bvh"))),
                (Format::Gpo, Some(PathBuf::from("/nonexistent-dir/a.txt"))),
            ],
            false,
            Delimiter::Space,
        );
        let model = BodyModel::new(shapewrap::Subject::default(), 5);
        let Err(e) = files.recording(&model, &BodyPart::ALL, 100.0) else {
            panic!("created");
        };
        let FilesError::Open(failures) = &e else {
            panic!("{e:?}");
        };
        let paths: Vec<&Path> = failures.iter().map(|f| f.path.as_path()).collect();
        assert_eq!(
            paths,
            [
                Path::new("/nonexistent-dir/a.bvh"),
                Path::new("/nonexistent-dir/a.txt")
            ]
        );
        assert!(failures
            .iter()
            .all(|f| f.stage == export::ExportStage::Create));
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
