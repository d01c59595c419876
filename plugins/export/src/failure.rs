//! [`ExportFailure`]: why one joint-data file failed, as data: which file, at which
//! stage ([`ExportStage`]), and the error. Its `Display` is the line people read
//! ("cannot write take.bvh (after 5 samples): …"); the capture and the studio decide
//! on the stage, never on that text.

use crate::format::OpenError;
use std::error::Error;
use std::fmt;
use std::path::PathBuf;

/// One joint-data file that failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExportFailure {
    pub path: PathBuf,
    pub stage: ExportStage,
    /// The error, with its causes after it (`Permission denied (os error 13)`).
    pub why: String,
}

/// Where a joint-data file failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ExportStage {
    /// The file could not be created.
    Create,
    /// It was created, but its header could not be written.
    Start,
    /// A sample could not be written, after `after_samples` were. The file was then
    /// finished at once, so that what it did write stays readable: `finished` says
    /// whether that worked, or why not.
    Write {
        after_samples: u64,
        finished: Result<(), String>,
    },
    /// Completing it failed (a BVH's or C3D's frame count, the buffer written out).
    Finish,
}

impl fmt::Display for ExportFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.path.display();
        let why = &self.why;
        match &self.stage {
            ExportStage::Create => write!(f, "cannot create {path}: {why}"),
            ExportStage::Start => write!(f, "writing {path}: {why}"),
            ExportStage::Write {
                after_samples,
                finished,
            } => {
                write!(
                    f,
                    "cannot write {path} (after {after_samples} samples): {why}"
                )?;
                match finished {
                    Ok(()) => f.write_str("; the samples before it are complete in the file"),
                    Err(e) => write!(f, "; nor could it be finished: {e}"),
                }
            }
            ExportStage::Finish => write!(f, "cannot finish {path}: {why}"),
        }
    }
}

impl From<OpenError> for ExportFailure {
    fn from(e: OpenError) -> Self {
        let (path, stage, source) = match e {
            OpenError::Create { path, source } => (path, ExportStage::Create, source),
            OpenError::Start { path, source } => (path, ExportStage::Start, source),
        };
        ExportFailure {
            path,
            stage,
            why: with_causes(&source),
        }
    }
}

/// `e` and each of its causes after it, `: ` between them (as `anyhow`'s `{:#}`).
fn with_causes(e: &dyn Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text += &format!(": {c}");
        cause = c.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io;

    fn failure(path: &str, stage: ExportStage, why: &str) -> String {
        ExportFailure {
            path: path.into(),
            stage,
            why: why.into(),
        }
        .to_string()
    }

    /// The lines people read, as they were before failures were data.
    #[test]
    fn each_stage_reads_as_before() {
        assert_eq!(
            failure("/readonly/b.bvh", ExportStage::Create, "Permission denied"),
            "cannot create /readonly/b.bvh: Permission denied"
        );
        assert_eq!(
            failure("a.c3d", ExportStage::Start, "disk full"),
            "writing a.c3d: disk full"
        );
        let write = |finished| ExportStage::Write {
            after_samples: 5,
            finished,
        };
        assert_eq!(
            failure("/full/a.bvh", write(Ok(())), "no space"),
            "cannot write /full/a.bvh (after 5 samples): no space; the samples before it \
             are complete in the file"
        );
        assert_eq!(
            failure("/full/a.bvh", write(Err("gone".into())), "no space"),
            "cannot write /full/a.bvh (after 5 samples): no space; nor could it be \
             finished: gone"
        );
        assert_eq!(
            failure("/gone/c.c3d", ExportStage::Finish, "went away"),
            "cannot finish /gone/c.c3d: went away"
        );
    }

    #[derive(Debug, thiserror::Error)]
    #[error("the header")]
    struct Header(#[source] io::Error);

    #[test]
    fn an_open_error_keeps_its_stage_and_its_causes() {
        let create = OpenError::Create {
            path: "x.bvh".into(),
            source: io::Error::from(io::ErrorKind::PermissionDenied),
        };
        let said = format!(
            "{create}: {}",
            io::Error::from(io::ErrorKind::PermissionDenied)
        );
        let failure = ExportFailure::from(create);
        assert_eq!(failure.stage, ExportStage::Create);
        assert_eq!(failure.path, PathBuf::from("x.bvh"));
        assert_eq!(failure.to_string(), said);
        let start = OpenError::Start {
            path: "y.c3d".into(),
            source: io::Error::other(Header(io::Error::other("too many frames"))),
        };
        let failure = ExportFailure::from(start);
        assert_eq!(failure.stage, ExportStage::Start);
        assert_eq!(
            failure.to_string(),
            "writing y.c3d: the header: too many frames"
        );
    }
}
