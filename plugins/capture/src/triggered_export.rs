//! [`TriggeredExportPlugin`]: each raw take that closes gets its joint data written into
//! its folder ([`AfterTakeExport`]: the formats, with their toes and delimiter), by one
//! export thread for them all ([`ExportQueue`]: a burst of triggers queues takes, never
//! threads), so that capture goes on meanwhile. What each came to is a
//! [`TakeExportNotice`]; at exit every queued take is waited for.

use crate::export_queue::ExportQueue;
use crate::joint_files::{AutoExport, FilesError};
use bevy::prelude::*;
use std::fmt;
use std::path::PathBuf;
use takes::{TakeClosed, TakeSystems};

/// Exports each closed take. Needs an [`ExportQueue`] (the live app inserts one that
/// replays takes with the offline export).
pub struct TriggeredExportPlugin;

impl Plugin for TriggeredExportPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<AfterTakeExport>()
            .add_message::<TakeExportNotice>()
            .add_systems(Last, export_closed_takes.after(TakeSystems::Finish));
    }
}

/// The joint data written into each closed take's folder (none: nothing is).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct AfterTakeExport(pub AutoExport);

/// What exporting a closed take came to.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum TakeExportNotice {
    /// Its joint data is written: this many samples.
    Exported { take: PathBuf, samples: u64 },
    /// It could not be queued or written: why.
    Failed {
        take: PathBuf,
        why: TakeExportFailure,
    },
}

/// Why a closed take's joint data was not written.
#[derive(Clone, Debug, PartialEq)]
pub enum TakeExportFailure {
    /// Its files failed, each with its stage and error.
    Files(FilesError),
    /// It could not be queued, read or replayed: the error, with its causes.
    Other(String),
}

impl From<anyhow::Error> for TakeExportFailure {
    fn from(e: anyhow::Error) -> Self {
        match e.downcast::<FilesError>() {
            Ok(files) => TakeExportFailure::Files(files),
            Err(e) => TakeExportFailure::Other(format!("{e:#}")),
        }
    }
}

impl fmt::Display for TakeExportFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TakeExportFailure::Files(e) => e.fmt(f),
            TakeExportFailure::Other(why) => f.write_str(why),
        }
    }
}

impl fmt::Display for TakeExportNotice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TakeExportNotice::Exported { take, samples } => {
                write!(f, "joint data of {}: {samples} samples", take.display())
            }
            TakeExportNotice::Failed { take, why } => {
                write!(f, "joint data of {}: {why}", take.display())
            }
        }
    }
}

pub(crate) fn export_closed_takes(
    mut closed: MessageReader<TakeClosed>,
    mut exits: MessageReader<AppExit>,
    export: Res<AfterTakeExport>,
    mut queue: ResMut<ExportQueue>,
    mut notices: MessageWriter<TakeExportNotice>,
) {
    for TakeClosed(take) in closed.read() {
        let files = export.0.files_for(take);
        if files.is_empty() {
            continue;
        }
        if let Err(e) = queue.push(take, files) {
            notices.write(TakeExportNotice::Failed {
                take: take.clone(),
                why: e.into(),
            });
        }
    }
    // finished ones are told; at exit, every one is waited for
    let done = if exits.read().next().is_some() {
        queue.finish()
    } else {
        queue.finished()
    };
    notices.write_batch(done.into_iter().map(|(take, result)| match result {
        Ok(samples) => TakeExportNotice::Exported { take, samples },
        Err(e) => TakeExportNotice::Failed {
            take,
            why: e.into(),
        },
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    use export::{ExportFailure, ExportStage};

    fn denied() -> FilesError {
        FilesError::Open(vec![ExportFailure {
            path: "takes/take3/take3.bvh".into(),
            stage: ExportStage::Create,
            why: "Permission denied".into(),
        }])
    }

    #[test]
    fn the_notices_read_as_before() {
        let take = PathBuf::from("takes/take3");
        assert_eq!(
            TakeExportNotice::Exported {
                take: take.clone(),
                samples: 12
            }
            .to_string(),
            "joint data of takes/take3: 12 samples"
        );
        assert_eq!(
            TakeExportNotice::Failed {
                take: take.clone(),
                why: TakeExportFailure::Files(denied())
            }
            .to_string(),
            "joint data of takes/take3: cannot create takes/take3/take3.bvh: Permission denied"
        );
        assert_eq!(
            TakeExportNotice::Failed {
                take,
                why: TakeExportFailure::Other("takes/take3: could not be opened".into())
            }
            .to_string(),
            "joint data of takes/take3: takes/take3: could not be opened"
        );
    }

    /// The export's files' failures come through its `anyhow` error as data; anything
    /// else as its text, causes and all.
    #[test]
    fn a_files_error_stays_data() {
        let files: anyhow::Error = denied().into();
        assert_eq!(
            TakeExportFailure::from(files),
            TakeExportFailure::Files(denied())
        );
        let other = anyhow::anyhow!("no frames").context("takes/take3");
        assert_eq!(
            TakeExportFailure::from(other),
            TakeExportFailure::Other("takes/take3: no frames".into())
        );
    }
}
