//! Flat offsets: capturing them from the tapes lying flat and still (all or nothing,
//! saved with the replaced calibration kept), and putting back the previous ones.

use super::calibrate::{CalibrationDir, Calibrations};
use super::command::SuitCommand;
use super::notice::{
    CalibrationChange, FlatCancel, FlatRefusal, FlatSaved, SuitNotice, TapeRefusal,
};
use super::receive::{ReadersMuted, TapeReadings};
use super::status::TapeStatuses;
use crate::body::BodyModel;
use crate::calibration::{CalibrationError, FlatCapture, MAX_FLAT_SPREAD};
use crate::skeleton::BodyPart;
use bevy_ecs::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const PARTS: usize = BodyPart::ALL.len();

/// How long a flat capture waits for a tape's next frame (from the start, then from its
/// last frame) before it is refused, naming the silent tapes: a tape whose port opens but
/// never answers (switched off, the wrong port) must not keep the capture waiting for
/// good. 3 s by default.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlatCaptureLimit(pub Duration);

impl Default for FlatCaptureLimit {
    fn default() -> Self {
        FlatCaptureLimit(Duration::from_secs(3))
    }
}

/// The capture under way, if any.
#[derive(Resource, Default)]
pub(super) struct FlatCaptureState {
    /// A capture is under way: nothing is stored until every tape in it is done.
    active: bool,
    /// The calibration folder it was asked for in: it saves there or not at all.
    dir: Option<PathBuf>,
    /// When each tape last gave a frame (at first, when the capture started).
    last_frame: [Option<Instant>; PARTS],
    /// The tapes in it (those connected when it was asked for).
    taking_part: [bool; PARTS],
    /// Tapes that went away before their frames were in.
    lost: [bool; PARTS],
    remaining: [usize; PARTS],
    captures: [FlatCapture; PARTS],
}

#[allow(clippy::too_many_arguments)]
pub(super) fn capture_flat(
    mut commands: MessageReader<SuitCommand>,
    mut state: ResMut<FlatCaptureState>,
    readings: Res<TapeReadings>,
    statuses: Res<TapeStatuses>,
    dir: Res<CalibrationDir>,
    mut calibrations: ResMut<Calibrations>,
    mut model: ResMut<BodyModel>,
    muted: Res<ReadersMuted>,
    limit: Res<FlatCaptureLimit>,
    mut notices: MessageWriter<SuitNotice>,
) {
    let mut say = |notice: SuitNotice| {
        notices.write(notice);
    };
    let now = Instant::now();
    // a take opened (or the calibration folder changed) under a capture: its frames are
    // not the live tapes', and its folder is not the one to save into
    if state.active && (muted.0 || state.dir != dir.0) {
        state.active = false;
        let why = if muted.0 {
            FlatCancel::TakeOpened
        } else {
            FlatCancel::FolderChanged
        };
        say(SuitNotice::FlatCaptureCancelled { why });
    }
    for command in commands.read() {
        match command {
            // an open take's tapes are not the live ones, and its calibrations are its own
            SuitCommand::CaptureFlat { .. } | SuitCommand::RestorePreviousFlat if muted.0 => {
                say(SuitNotice::FlatNotChangedTakeOpen);
            }
            SuitCommand::CaptureFlat { frames } => {
                if state.active {
                    say(SuitNotice::FlatCaptureUnderWay);
                    continue;
                }
                let state = &mut *state;
                for part in BodyPart::ALL {
                    let i = part.index();
                    let connected = statuses.0[i].connected;
                    state.taking_part[i] = connected;
                    state.lost[i] = false;
                    state.remaining[i] = if connected { (*frames).max(1) } else { 0 };
                    state.captures[i] = FlatCapture::default();
                    state.last_frame[i] = Some(now);
                }
                state.dir.clone_from(&dir.0);
                state.active = state.taking_part.iter().any(|t| *t);
                if !state.active {
                    say(SuitNotice::FlatNotCaptured {
                        why: FlatRefusal::NoTapeConnected,
                    });
                }
            }
            SuitCommand::RestorePreviousFlat => {
                let restored =
                    restore_previous_flat(dir.0.as_deref(), &model, &mut calibrations, &mut say);
                if restored && model.is_homed() {
                    model.mark_homing_stale();
                    say(SuitNotice::HomingStale {
                        why: CalibrationChange::PreviousRestored,
                    });
                }
            }
            SuitCommand::CaptureHoming | SuitCommand::ClearHoming => {}
        }
    }
    if !state.active {
        return;
    }
    let state = &mut *state;
    for part in BodyPart::ALL {
        let i = part.index();
        if state.remaining[i] == 0 {
            continue;
        }
        if !statuses.0[i].connected {
            state.lost[i] = true;
            state.remaining[i] = 0;
            continue;
        }
        let Some(received) = readings.latest[i].as_ref().filter(|_| readings.fresh[i]) else {
            continue;
        };
        state.captures[i].add(received.frame.counts());
        state.remaining[i] -= 1;
        state.last_frame[i] = Some(now);
    }
    // a tape connected but silent (switched off, or another device on its port) would
    // keep the capture waiting for good
    let silent: Vec<SuitNotice> = BodyPart::ALL
        .iter()
        .filter(|p| state.remaining[p.index()] > 0)
        .filter(|p| state.last_frame[p.index()].is_some_and(|t| now.duration_since(t) > limit.0))
        .map(|part| {
            let i = part.index();
            let got = state.captures[i].frames();
            SuitNotice::TapeSilent {
                part: *part,
                limit: limit.0,
                got,
                wanted: got + state.remaining[i],
            }
        })
        .collect();
    if !silent.is_empty() {
        state.active = false;
        for refusal in silent {
            say(refusal);
        }
        say(SuitNotice::FlatNotCaptured {
            why: FlatRefusal::TapeSilent,
        });
        return;
    }
    if state.remaining.iter().any(|r| *r > 0) {
        return;
    }
    state.active = false;
    // all or nothing: one tape moving means the performer was not lying the suit flat
    let mut refusals = Vec::new();
    for part in BodyPart::ALL
        .iter()
        .filter(|p| state.taking_part[p.index()])
    {
        let i = part.index();
        let capture = &state.captures[i];
        let refused = |why| SuitNotice::FlatTapeRefused { part: *part, why };
        let Some(cal) = &calibrations.0[i] else {
            refusals.push(refused(TapeRefusal::NoCalibration));
            continue;
        };
        let sensors = cal.sensors();
        if state.lost[i] {
            refusals.push(refused(TapeRefusal::Disconnected));
        } else if let Some((sensor, spread)) =
            capture.spread(sensors).filter(|s| s.1 > MAX_FLAT_SPREAD)
        {
            refusals.push(refused(TapeRefusal::NotStill {
                sensor,
                spread,
                frames: capture.frames(),
            }));
        } else if capture.offsets().is_none_or(|o| o.len() < sensors) {
            refusals.push(refused(TapeRefusal::FramesDoNotFit));
        }
    }
    if !refusals.is_empty() {
        for refusal in refusals {
            say(refusal);
        }
        say(SuitNotice::FlatNotCaptured {
            why: FlatRefusal::NotFlatAndStill,
        });
        return;
    }
    for part in BodyPart::ALL
        .iter()
        .filter(|p| state.taking_part[p.index()])
    {
        let i = part.index();
        let Some(cal) = calibrations.0[i].as_mut() else {
            continue;
        };
        // the file as it is now is kept as the previous, then the new flat line saved
        let kept = state.dir.as_ref().map(|_| cal.save_previous());
        state.captures[i].apply_to(cal);
        let saved = match kept {
            Some(kept) => match kept.and_then(|kept| cal.save_flat().map(|file| (file, kept))) {
                Ok((file, previous)) => FlatSaved::To { file, previous },
                Err(e) => FlatSaved::Failed(e.to_string()),
            },
            None => FlatSaved::NoFolder,
        };
        say(SuitNotice::FlatCaptured {
            part: *part,
            frames: state.captures[i].frames(),
            saved,
        });
    }
    if model.is_homed() {
        model.mark_homing_stale();
        say(SuitNotice::HomingStale {
            why: CalibrationChange::FlatOffsetsCaptured,
        });
    }
}

/// Puts back every loaded tape's previous calibration, keeping the one it replaces as
/// the previous in turn (so a restore can itself be undone). True if any was restored.
fn restore_previous_flat(
    dir: Option<&Path>,
    model: &BodyModel,
    calibrations: &mut Calibrations,
    say: &mut impl FnMut(SuitNotice),
) -> bool {
    if dir.is_none() {
        say(SuitNotice::RestoreWithoutFolder);
        return false;
    }
    let mut restored = false;
    let mut none = Vec::new();
    for part in BodyPart::ALL {
        let i = part.index();
        let Some(current) = calibrations.0[i].as_ref() else {
            continue;
        };
        let path = current.previous_path();
        let previous = current
            .load_previous()
            .and_then(|p| p.check_fits(part, model.regions_needed(part)).map(|_| p));
        match previous {
            Ok(previous) => match current.restore(&previous) {
                Ok(into) => {
                    say(SuitNotice::PreviousFlatRestored {
                        part,
                        from: path,
                        into,
                    });
                    calibrations.0[i] = Some(previous);
                    restored = true;
                }
                Err(e) => say(SuitNotice::PreviousFlatNotRestored {
                    part,
                    error: e.to_string(),
                }),
            },
            Err(CalibrationError::NoPrevious { .. }) => none.push(part),
            Err(e) => say(SuitNotice::PreviousFlatNotRestored {
                part,
                error: e.to_string(),
            }),
        }
    }
    if !none.is_empty() {
        say(SuitNotice::NoPreviousFlat { parts: none });
    }
    restored
}
