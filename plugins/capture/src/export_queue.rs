//! The export queue: closed takes' joint data, written one take after another by one
//! worker thread beside the capture, so that a burst of takes (or of triggers) never
//! makes a thread each.

use crate::joint_files::JointFiles;
use anyhow::{Context, Result};
use bevy::prelude::Resource;
use std::path::{Path, PathBuf};

/// The name of the one thread that exports closed takes.
pub const EXPORT_THREAD: &str = "take export";

/// An export's outcome: the take, and its joint samples or why it failed.
pub type ExportDone = (PathBuf, Result<u64>);

/// How the worker writes one take's joint data into its files, returning the samples
/// written: the offline export's replay (`offline::export_quietly`), handed in
/// by whoever builds the app, since that replay is itself built from the plugin group
/// this queue serves.
pub type ExportTake = fn(&Path, JointFiles) -> Result<u64>;

/// Closed takes' joint data, written one take after another by one worker thread
/// beside the capture (started with the first take), so that a burst of takes (or of
/// triggers) never makes a thread each.
#[derive(Resource)]
pub struct ExportQueue {
    export: ExportTake,
    jobs: Option<crossbeam_channel::Sender<(PathBuf, JointFiles)>>,
    done: Option<crossbeam_channel::Receiver<ExportDone>>,
    worker: Option<std::thread::JoinHandle<()>>,
    /// Takes queued or being exported.
    waiting: usize,
}

impl ExportQueue {
    /// A queue whose worker exports each take with `export`.
    pub fn new(export: ExportTake) -> Self {
        ExportQueue {
            export,
            jobs: None,
            done: None,
            worker: None,
            waiting: 0,
        }
    }

    /// Queues `take`'s export into `files`.
    pub fn push(&mut self, take: &Path, files: JointFiles) -> Result<()> {
        if self.jobs.is_none() {
            let (jobs, queue) = crossbeam_channel::unbounded::<(PathBuf, JointFiles)>();
            let (report, done) = crossbeam_channel::unbounded();
            let export = self.export;
            let worker = std::thread::Builder::new()
                .name(EXPORT_THREAD.into())
                .spawn(move || {
                    for (take, files) in queue {
                        // a panic in one export must not take the queue with it
                        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            export(&take, files)
                        }))
                        .unwrap_or_else(|_| Err(anyhow::anyhow!("the export failed")));
                        if report.send((take, result)).is_err() {
                            return;
                        }
                    }
                })
                .context("cannot start the export thread")?;
            self.jobs = Some(jobs);
            self.done = Some(done);
            self.worker = Some(worker);
        }
        self.jobs
            .as_ref()
            .expect("started above")
            .send((take.to_path_buf(), files))
            .map_err(|_| anyhow::anyhow!("the export thread has stopped"))?;
        self.waiting += 1;
        Ok(())
    }

    /// Takes queued or being exported.
    pub fn waiting(&self) -> usize {
        self.waiting
    }

    /// The exports finished since the last call; never waits.
    pub fn finished(&mut self) -> Vec<ExportDone> {
        let done: Vec<ExportDone> = self.done.iter().flat_map(|d| d.try_iter()).collect();
        self.waiting = self.waiting.saturating_sub(done.len());
        done
    }

    /// Waits for every queued export, and stops the worker.
    pub fn finish(&mut self) -> Vec<ExportDone> {
        drop(self.jobs.take());
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
        let done: Vec<ExportDone> = self.done.take().iter().flat_map(|d| d.try_iter()).collect();
        self.waiting = 0;
        done
    }
}
