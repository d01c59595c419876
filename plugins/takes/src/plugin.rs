//! [`TakesPlugin`]: raw recording and VCR playback in the ECS. A take being played feeds
//! the suit pipeline through [`FedEvents`] before it takes in the readers' frames, so
//! everything downstream (solve, export, stream, avatar) sees no difference; while a
//! take is open it replaces the live tapes ([`ReadersMuted`]), and closing it puts the
//! live session back as it was. Recording takes every frame the pipeline took in.

use crate::messages::{TakeClosed, TakeCommand};
use crate::notice::TakeNotice;
use crate::player::{TakePlayer, Transport, FAST_FORWARD};
use crate::recorder::RawRecorder;
use crate::remote::systems::remote_trigger;
use crate::state::Takes;
use crate::take::Take;
use crate::trigger::systems::{serial_trigger, trigger_frames};
use bevy_app::{App, AppExit, Last, Plugin, PreUpdate};
use bevy_ecs::prelude::*;
use shapewrap::{
    BodyModel, BodyPart, CalibrationDir, Calibrations, FedEvents, HomingCounts, ReadersMuted,
    SuitSystems, TapeReadings, TapeStatuses,
};
use std::time::Instant;

#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TakeSystems {
    /// Commands, then the played take's frames into the pipeline (before it receives).
    Feed,
    /// The frames taken in, into the raw files (after the pipeline receives).
    Record,
    /// Closing the raw files when the app stops (in `Last`).
    Finish,
}

pub struct TakesPlugin;

impl Plugin for TakesPlugin {
    fn build(&self, app: &mut App) {
        if !app.world().contains_resource::<Takes>() {
            app.insert_resource(Takes::new(100.0));
        }
        app.add_message::<TakeCommand>()
            .add_message::<TakeNotice>()
            .add_message::<TakeClosed>()
            .configure_sets(PreUpdate, TakeSystems::Feed.before(SuitSystems::Receive))
            // after the calibrations follow the frames just taken in: a tape calibrated only
            // now is recorded from this frame on
            .configure_sets(PreUpdate, TakeSystems::Record.after(SuitSystems::Calibrate))
            .add_systems(
                PreUpdate,
                (remote_trigger, serial_trigger, take_commands, feed_take)
                    .chain()
                    .in_set(TakeSystems::Feed),
            )
            .add_systems(
                PreUpdate,
                (trigger_frames, record_raw)
                    .chain()
                    .in_set(TakeSystems::Record),
            )
            .add_systems(Last, finish_on_exit.in_set(TakeSystems::Finish));
    }
}

/// The resources a take's playback replaces.
#[derive(bevy_ecs::system::SystemParam)]
struct Pipeline<'w> {
    model: ResMut<'w, BodyModel>,
    homing: ResMut<'w, HomingCounts>,
    calibrations: ResMut<'w, Calibrations>,
    calibration_dir: ResMut<'w, CalibrationDir>,
    readings: ResMut<'w, TapeReadings>,
    statuses: ResMut<'w, TapeStatuses>,
    fed: ResMut<'w, FedEvents>,
    muted: ResMut<'w, ReadersMuted>,
}

/// The live session's side of what an open take replaces, put back when it is closed.
struct LiveSession {
    model: BodyModel,
    homing: HomingCounts,
    calibrations: Calibrations,
    calibration_dir: CalibrationDir,
    readings: TapeReadings,
    statuses: TapeStatuses,
}

impl LiveSession {
    fn of(pipeline: &Pipeline) -> Self {
        LiveSession {
            model: pipeline.model.clone(),
            homing: pipeline.homing.clone(),
            calibrations: pipeline.calibrations.clone(),
            calibration_dir: pipeline.calibration_dir.clone(),
            readings: pipeline.readings.clone(),
            statuses: pipeline.statuses.clone(),
        }
    }

    fn restore(self, pipeline: &mut Pipeline) {
        *pipeline.model = self.model;
        *pipeline.homing = self.homing;
        *pipeline.calibrations = self.calibrations;
        *pipeline.calibration_dir = self.calibration_dir;
        *pipeline.readings = self.readings;
        *pipeline.statuses = self.statuses;
    }
}

fn take_commands(
    mut commands: MessageReader<TakeCommand>,
    mut takes: ResMut<Takes>,
    mut pipeline: Pipeline,
    mut live: Local<Option<LiveSession>>,
    mut notices: MessageWriter<TakeNotice>,
    mut closed: MessageWriter<TakeClosed>,
) {
    for command in commands.read() {
        let takes = &mut *takes;
        let mut say = |notice: TakeNotice| {
            notices.write(notice);
        };
        if takes.recorder.is_some() && *command != TakeCommand::Stop {
            say(TakeNotice::Refused {
                command: command.clone(),
            });
            continue;
        }
        match command {
            TakeCommand::StartRecording(dir) => {
                if takes.player.is_some() {
                    say(TakeNotice::CloseTheTakeFirst);
                    continue;
                }
                match RawRecorder::start(
                    dir,
                    takes.rate_hz,
                    &pipeline.model,
                    &pipeline.homing,
                    &pipeline.calibrations,
                    &pipeline.readings,
                ) {
                    Ok(recorder) => {
                        say(TakeNotice::Recording { dir: dir.clone() });
                        takes.recorder = Some(recorder);
                    }
                    Err(e) => say(cannot_record(dir, e)),
                }
            }
            TakeCommand::AppendTo(dir) => {
                if takes.player.is_some() {
                    say(TakeNotice::CloseTheTakeFirst);
                    continue;
                }
                match RawRecorder::resume(dir, &pipeline.readings) {
                    Ok(recorder) => {
                        say(TakeNotice::Appending { dir: dir.clone() });
                        takes.recorder = Some(recorder);
                    }
                    Err(e) => say(cannot_record(dir, e)),
                }
            }
            TakeCommand::Stop => {
                if let Some(recorder) = takes.recorder.take() {
                    closed.write(TakeClosed(recorder.dir().to_path_buf()));
                    say(finished(recorder));
                } else if let Some(player) = &mut takes.player {
                    player.stop();
                }
            }
            TakeCommand::Open(dir) => match Take::open(dir) {
                Ok(take) => {
                    let player = TakePlayer::new(take);
                    say(opened(&player));
                    // the take replaces the live tapes until it is closed (kept from
                    // before the first take, when one replaces another)
                    if live.is_none() {
                        *live = Some(LiveSession::of(&pipeline));
                    }
                    pipeline.muted.0 = true;
                    pipeline.fed.0.clear();
                    load_take(&player, &mut pipeline);
                    if takes.offline {
                        takes.player.insert(player).play(1.0);
                    } else {
                        let mut player = player;
                        pipeline.fed.0.extend(player.seek(0));
                        takes.player = Some(player);
                    }
                }
                Err(e) => say(TakeNotice::CannotOpen {
                    dir: dir.clone(),
                    why: e.into(),
                }),
            },
            TakeCommand::Close => {
                if takes.player.take().is_some() {
                    pipeline.fed.0.clear();
                    if let Some(live) = live.take() {
                        live.restore(&mut pipeline);
                    }
                    pipeline.muted.0 = false;
                    say(TakeNotice::Closed);
                }
            }
            transport => {
                let Some(player) = &mut takes.player else {
                    say(TakeNotice::NoTakeOpen {
                        command: transport.clone(),
                    });
                    continue;
                };
                let events = match transport {
                    TakeCommand::Play => {
                        player.play(1.0);
                        Vec::new()
                    }
                    TakeCommand::FastForward => {
                        player.play(FAST_FORWARD);
                        Vec::new()
                    }
                    TakeCommand::Rewind => player.rewind(),
                    TakeCommand::StepBack => player.step_back(),
                    TakeCommand::StepForward => player.step_forward(),
                    TakeCommand::Seek(frame) => {
                        player.stop();
                        player.seek(*frame)
                    }
                    _ => unreachable!("the other commands are matched above"),
                };
                pipeline.fed.0.extend(events);
            }
        }
    }
}

fn opened(player: &TakePlayer) -> TakeNotice {
    let take = player.take();
    TakeNotice::Opened {
        name: take.meta.name.clone(),
        dir: take.dir.clone(),
        frames: player.len(),
        tapes: take.tapes.len(),
        cut_short: take
            .tapes
            .iter()
            .filter(|tape| tape.trailing_bytes() > 0)
            .map(|tape| (tape.path().to_path_buf(), tape.trailing_bytes()))
            .collect(),
        damaged: player
            .damage
            .kept()
            .first()
            .map(|first| (player.damage.count(), first.to_string())),
    }
}

fn cannot_record(dir: &std::path::Path, error: crate::take::TakeError) -> TakeNotice {
    TakeNotice::CannotRecord {
        dir: dir.to_path_buf(),
        why: error.into(),
    }
}

/// The take's subject, calibrations and homing in place of the live session's.
fn load_take(player: &TakePlayer, pipeline: &mut Pipeline) {
    let take = player.take();
    let mut model = BodyModel::for_subject(take.meta.subject.clone(), take.meta.interval);
    // each tape's layout, fitted from the take's copy of its files when it was opened,
    // before homing finds its mounts on it
    let fitted = take.tapes.iter().zip(&take.calibrations).zip(&take.layouts);
    for ((tape, calibration), layout) in fitted {
        model.fit(tape.header().part, calibration.serial, layout.clone());
    }
    let homing: [Option<Vec<u16>>; BodyPart::ALL.len()] =
        std::array::from_fn(|i| take.homing_counts(BodyPart::ALL[i]).map(<[u16]>::to_vec));
    let angles: Vec<Option<Vec<_>>> = BodyPart::ALL
        .iter()
        .map(|part| {
            let counts = homing[part.index()].as_ref()?;
            let tape = take.tapes.iter().position(|t| t.header().part == *part)?;
            take.calibrations[tape].angles(counts).ok()
        })
        .collect();
    if angles.iter().any(Option::is_some) {
        model.capture_homing(&std::array::from_fn(|i| angles[i].as_deref()));
    }
    *pipeline.model = model;
    pipeline.homing.0 = Some(homing);
    pipeline.calibrations.0 = Default::default();
    pipeline.calibration_dir.0 = Some(take.dir.clone());
    *pipeline.readings = TapeReadings::default();
    *pipeline.statuses = TapeStatuses::default();
    pipeline.fed.0.extend(player.connect_events());
}

fn finished(recorder: RawRecorder) -> TakeNotice {
    let dir = recorder.dir().to_path_buf();
    let frames = recorder.frames();
    let problems = recorder.finish();
    TakeNotice::Finished {
        dir,
        frames,
        problems,
    }
}

fn feed_take(mut takes: ResMut<Takes>, mut fed: ResMut<FedEvents>) {
    let offline = takes.offline;
    let Some(player) = &mut takes.player else {
        return;
    };
    if offline {
        // every record of one update of the recording, as the live pipeline took them
        if player.transport() != Transport::Stopped {
            fed.0.extend(player.next_update());
        }
    } else {
        fed.0.extend(player.due(Instant::now()));
    }
}

fn record_raw(
    mut takes: ResMut<Takes>,
    readings: Res<TapeReadings>,
    calibrations: Res<Calibrations>,
    mut notices: MessageWriter<TakeNotice>,
) {
    if let Some(recorder) = &mut takes.recorder {
        let mut problems = recorder.calibrated(&calibrations);
        problems.extend(recorder.record(&readings.received));
        notices.write_batch(problems.into_iter().map(TakeNotice::Recorder));
    }
}

/// Closes the raw files when the app stops. Its [`TakeNotice::Finished`] comes after
/// the app's last `Update`: an app that tells its notices reads them after
/// [`TakeSystems::Finish`] (as the headless capture does) or once it has stopped.
fn finish_on_exit(
    mut exits: MessageReader<AppExit>,
    mut takes: ResMut<Takes>,
    mut closed: MessageWriter<TakeClosed>,
    mut notices: MessageWriter<TakeNotice>,
) {
    if exits.read().next().is_none() {
        return;
    }
    if let Some(recorder) = takes.recorder.take() {
        closed.write(TakeClosed(recorder.dir().to_path_buf()));
        notices.write(finished(recorder));
    }
}
