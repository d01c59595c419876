//! The Suit panel's "Open suit folder…" (issue 14, point 5): the folder's `.mst` files
//! read, this machine's ports (and those asked for) probed and each tape matched to its
//! port by serial number, as `live --suit DIR` does ([`suit_on_ports`] is shared with
//! the command line), then the capture restarted on those ports with the folder as its
//! calibration folder. No tape found: the running capture is kept, and the panel says
//! why.

use super::link::StudioLink;
use super::{Capture, Dialog};
use crate::app::{LiveOptions, Source};
use crate::offline::JointFiles;
use crate::outputs::Outputs;
use anyhow::{bail, Result};
use bevy::prelude::*;
use console::panels::{FoundTapeLine, SuitFolderAction, SuitFolderForm, SuitFolderView};
use shapewrap::reader::probe::{
    find_tape_ports, read_mst_folder, FoundPorts, MstFolder, ProbeConfig,
};
use shapewrap::reader::PortConfig;
use shapewrap::vendor::tape_settings::TapeSettings;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The suit folder's `.mst` files, and what answered on the ports.
pub struct SuitOnPorts {
    pub folder: MstFolder,
    pub found: FoundPorts,
}

/// Reads the suit folder `dir` and finds its tapes on the system's ports and `probe`;
/// `overrides` (`--port PART=PATH`) are placed first and their ports not probed. A
/// folder without `.mst` files is an error; nothing is printed (the caller says what it
/// found).
pub fn suit_on_ports(
    dir: &Path,
    probe: &[PathBuf],
    overrides: &[PortConfig],
) -> Result<SuitOnPorts> {
    let folder = read_mst_folder(dir)?;
    if folder.tapes.is_empty() && folder.unreadable.is_empty() {
        bail!("{} holds no .mst files", dir.display());
    }
    let tapes: Vec<TapeSettings> = folder.tapes.iter().map(|f| f.settings.clone()).collect();
    let found = find_tape_ports(&tapes, probe, overrides, &ProbeConfig::default());
    Ok(SuitOnPorts { folder, found })
}

/// Why the system's serial ports could not be listed (`error`), as a note to show; an
/// error when no port was given to `probe` instead, since then none is probed at all.
pub fn listing_note(error: Option<&str>, probe: &[PathBuf]) -> Result<Option<String>> {
    match error {
        Some(error) if probe.is_empty() => bail!("listing serial ports: {error}"),
        Some(error) => Ok(Some(format!(
            "cannot list serial ports ({error}): probing only those given"
        ))),
        None => Ok(None),
    }
}

/// What an open found: the panel's lines, and the ports to capture from.
pub struct SuitFound {
    pub view: SuitFolderView,
    pub ports: Vec<PortConfig>,
}

/// The suit folder `dir`'s tapes on this machine's ports and `probe`, with each problem
/// worded as the command line's warnings are.
pub fn find_suit(dir: &Path, probe: &[PathBuf]) -> Result<SuitFound> {
    let SuitOnPorts { folder, found } = suit_on_ports(dir, probe, &[])?;
    let mut problems: Vec<String> = folder
        .tapes
        .iter()
        .flat_map(|f| f.warnings.iter().map(ToString::to_string))
        .collect();
    problems.extend(listing_note(found.listing_error.as_deref(), probe)?);
    problems.extend(folder.unreadable.iter().map(ToString::to_string));
    problems.extend(found.matched.problems.iter().map(ToString::to_string));
    let tapes = found
        .matched
        .placed
        .iter()
        .map(|tape| FoundTapeLine {
            part: tape.port.part,
            port: tape.port.path.clone(),
            serial: tape.serial,
        })
        .collect();
    Ok(SuitFound {
        view: SuitFolderView {
            in_use: None,
            tapes,
            problems,
            failed: None,
            searching: None,
        },
        ports: found.matched.port_configs(),
    })
}

/// Homing is captured this long after the start on a suit folder opened over the
/// simulated suit (`live --home-after`'s default).
const HOME_AFTER: Duration = Duration::from_secs(5);

/// Restarts `capture` on the suit folder `dir`'s tapes (found on the system's ports and
/// `probe`), with `dir` as its calibration folder; returns what the panel shows. No tape
/// found, or a capture that does not start on them: the capture keeps (or is given back)
/// its options, and the view says why.
pub fn open_suit_folder(capture: &mut Capture, dir: &Path, probe: &[PathBuf]) -> SuitFolderView {
    restart_on_suit(capture, dir, find_suit(dir, probe))
}

/// Restarts `capture` on the suit folder `dir`'s tapes as [`find_suit`] found them (see
/// [`open_suit_folder`]).
pub fn restart_on_suit(
    capture: &mut Capture,
    dir: &Path,
    found: Result<SuitFound>,
) -> SuitFolderView {
    let in_use = suit_in_use(capture.options());
    let failed = |view: SuitFolderView, why: String| SuitFolderView {
        in_use: in_use.clone(),
        failed: Some(why),
        ..view
    };
    let found = match found {
        Ok(found) => found,
        Err(e) => return failed(SuitFolderView::default(), format!("{e:#}")),
    };
    if found.ports.is_empty() {
        let why = format!(
            "no tape of the suit in {} answers on a port: the capture goes on as it was",
            dir.display()
        );
        return failed(found.view, why);
    }
    let mut live: LiveOptions = capture.options().clone();
    let home_after = match &live.source {
        Source::Ports { home_after, .. } => *home_after,
        Source::Simulated { .. } => HOME_AFTER,
    };
    live.source = Source::Ports {
        ports: found.ports,
        home_after,
    };
    live.calibration_dir = Some(dir.to_path_buf());
    // a take and joint-data files asked for at the start were the first capture's,
    // completed as it stopped: the new capture must not write over them
    live.take = None;
    live.record = JointFiles::default();
    match capture.restart(live) {
        Ok(()) => SuitFolderView {
            in_use: Some(dir.to_path_buf()),
            ..found.view
        },
        Err(e) => failed(
            found.view,
            format!("the capture did not start on the suit: {e:#}"),
        ),
    }
}

/// The suit folder a capture on `live` runs on: its calibration folder, with tapes on
/// ports (`live --suit DIR`, or a folder opened).
pub fn suit_in_use(live: &LiveOptions) -> Option<PathBuf> {
    live.calibration_dir
        .clone()
        .filter(|_| matches!(live.source, Source::Ports { .. }))
}

/// The running capture, shared by the window's systems (an open restarts it) and
/// [`super::run_studio`] (which stops it when the window closes).
#[derive(Resource, Clone)]
pub struct RunningCapture(pub Arc<Mutex<Capture>>);

/// The Open suit folder form, what it last found, an open asked for, and the search of
/// the ports under way.
#[derive(Resource, Default)]
pub struct SuitFolder {
    pub form: SuitFolderForm,
    pub view: SuitFolderView,
    pub asked: Option<SuitFolderAction>,
    pub pending: Option<PendingOpen>,
}

/// A suit folder's tapes being looked for on the ports, on a thread of their own:
/// polling each port takes up to a second, and the window keeps drawing meanwhile.
pub struct PendingOpen {
    folder: PathBuf,
    search: std::thread::JoinHandle<Result<SuitFound>>,
}

impl SuitFolder {
    /// The form for a capture on `live`: its suit folder, if it has one, in use and typed
    /// in.
    pub fn for_capture(live: &LiveOptions) -> Self {
        let in_use = suit_in_use(live);
        SuitFolder {
            form: SuitFolderForm {
                folder: in_use
                    .as_ref()
                    .map(|dir| dir.display().to_string())
                    .unwrap_or_default(),
                also_probe: String::new(),
            },
            view: SuitFolderView {
                in_use,
                ..SuitFolderView::default()
            },
            asked: None,
            pending: None,
        }
    }
}

/// Carries out an open asked for in the panel: the ports searched on a thread of their
/// own, then, once it is done, the capture restarted on what it found and the studio's
/// link to it replaced in the same step (so that the old capture's end does not close
/// the window).
pub fn open_asked_suit_folder(
    mut folder: ResMut<SuitFolder>,
    running: Res<RunningCapture>,
    dialog: Res<Dialog>,
    mut link: ResMut<StudioLink>,
) {
    if let Some(SuitFolderAction::Open { folder: dir, probe }) = folder.asked.take() {
        folder.start_search(dir, probe);
    }
    let Some((dir, found)) = folder.finished_search() else {
        return;
    };
    let Ok(mut capture) = running.0.lock() else {
        return;
    };
    // the new capture follows the Output Settings as they are now
    capture.options_mut().outputs = Outputs::FollowSettings(dialog.0.settings.clone());
    folder.view = restart_on_suit(&mut capture, &dir, found);
    *link = capture.link();
}

impl SuitFolder {
    /// Starts looking for the suit folder `dir`'s tapes on the ports (and `probe`) on a
    /// thread of its own, unless a search is under way; the view says it is searching.
    pub fn start_search(&mut self, dir: PathBuf, probe: Vec<PathBuf>) {
        if self.pending.is_some() {
            return;
        }
        let search_dir = dir.clone();
        let search = std::thread::Builder::new()
            .name("suit search".into())
            .spawn(move || find_suit(&search_dir, &probe));
        match search {
            Ok(search) => {
                self.view.searching = Some(dir.clone());
                self.pending = Some(PendingOpen {
                    folder: dir,
                    search,
                });
            }
            Err(e) => self.view.failed = Some(format!("cannot look for the suit's tapes: {e}")),
        }
    }

    /// The search's folder and what it found, once it is done (the view no longer
    /// searching); `None` while it goes on, or with none started.
    pub fn finished_search(&mut self) -> Option<(PathBuf, Result<SuitFound>)> {
        if !self.pending.as_ref()?.search.is_finished() {
            return None;
        }
        let PendingOpen { folder, search } = self.pending.take()?;
        self.view.searching = None;
        let found = search
            .join()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("the search for the suit's tapes failed")));
        Some((folder, found))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ports_are_searched_on_a_thread_and_one_search_at_a_time() {
        let dir = tempfile::tempdir().unwrap();
        let mut folder = SuitFolder::default();
        // an empty folder: the search ends with why it found nothing
        folder.start_search(dir.path().to_path_buf(), Vec::new());
        assert_eq!(folder.view.searching.as_deref(), Some(dir.path()));
        folder.start_search(PathBuf::from("/elsewhere"), Vec::new());
        let started = std::time::Instant::now();
        let (searched, found) = loop {
            if let Some(done) = folder.finished_search() {
                break done;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "the search never ended"
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        assert_eq!(searched, dir.path(), "the second open waited for the first");
        assert!(found.is_err());
        assert_eq!(folder.view.searching, None);
        assert!(folder.finished_search().is_none());
    }
}
