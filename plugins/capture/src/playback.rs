//! `shapestudio play`: a take played headless through the suit pipeline, with the VCR
//! transport typed on standard input (one command a line) and a status line of where it
//! is and what the pose is. The take goes through the capture's own plugins
//! ([`CapturePlugins::pipeline`]), and to the output server with `serve --play`.

use crate::group::CapturePlugins;
use crate::outputs::StreamOptions;
use crate::status::joints_glance;
use anyhow::{bail, Result};
use bevy::app::{AppExit, ScheduleRunnerPlugin};
use bevy::prelude::*;
use crossbeam_channel::Receiver;
use shapewrap::BodyPose;
use std::io::BufRead;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use takes::{TakeCommand, TakeNotice, Takes, Transport};

/// What the player understands on standard input.
pub const COMMANDS: &str = "play, stop, ff, rew, back, fwd, seek FRAME, quit";

/// One typed line as a transport command (`None` for quit), or why it is not one.
pub fn parse_command(line: &str) -> Result<Option<TakeCommand>, String> {
    let mut words = line.split_whitespace();
    let command = match (words.next(), words.next()) {
        (Some("play"), None) => TakeCommand::Play,
        (Some("stop"), None) => TakeCommand::Stop,
        (Some("ff"), None) => TakeCommand::FastForward,
        (Some("rew"), None) => TakeCommand::Rewind,
        (Some("back"), None) => TakeCommand::StepBack,
        (Some("fwd"), None) => TakeCommand::StepForward,
        (Some("seek"), Some(frame)) => TakeCommand::Seek(
            frame
                .parse()
                .map_err(|_| format!("`{frame}` is not a frame number"))?,
        ),
        (Some("quit"), None) => return Ok(None),
        _ => return Err(format!("`{}`: the commands are {COMMANDS}", line.trim())),
    };
    if words.next().is_some() {
        return Err(format!("`{}`: one command a line", line.trim()));
    }
    Ok(Some(command))
}

/// Typed lines, read on their own thread; the channel closes at end of input.
#[derive(Resource)]
struct Typed(Receiver<String>);

#[derive(Resource)]
struct PlayState {
    input_closed: bool,
    last_said: Option<(usize, bool)>,
    next_status: Instant,
}

/// `shapestudio serve --play TAKE`: the take played once from the start, its samples
/// served; the transport still works on standard input.
pub fn serve_take(take: PathBuf, stream: &StreamOptions) -> Result<()> {
    let opened = takes::Take::open(&take)?;
    let model =
        shapewrap::BodyModel::for_subject(opened.meta.subject.clone(), opened.meta.interval);
    let (parts, rate_hz) = (opened.parts(), opened.meta.rate_hz);
    drop(opened);
    play(take, true, |app| {
        stream.start_in(app.world_mut(), &model, &parts, rate_hz)
    })
}

pub fn run_player(take: PathBuf, start_playing: bool) -> Result<()> {
    play(take, start_playing, |_| Ok(()))
}

fn play(
    take: PathBuf,
    start_playing: bool,
    outputs: impl FnOnce(&mut App) -> Result<()>,
) -> Result<()> {
    let (tx, typed) = crossbeam_channel::unbounded();
    std::thread::spawn(move || {
        for line in std::io::stdin().lock().lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut app = App::new();
    app.add_plugins(MinimalPlugins.set(ScheduleRunnerPlugin::run_loop(Duration::from_millis(5))))
        .add_plugins(CapturePlugins::pipeline())
        .insert_resource(Typed(typed))
        .insert_resource(PlayState {
            input_closed: false,
            last_said: None,
            next_status: Instant::now(),
        })
        .add_systems(Update, (read_commands, say_notices, say_where));
    outputs(&mut app)?;
    app.world_mut()
        .write_message(TakeCommand::Open(take.clone()));
    if start_playing {
        app.world_mut().write_message(TakeCommand::Play);
    }
    println!("commands: {COMMANDS}");
    match app.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(_) => bail!("{}: could not be played", take.display()),
    }
}

fn read_commands(
    typed: Res<Typed>,
    mut state: ResMut<PlayState>,
    takes: Res<Takes>,
    mut commands: MessageWriter<TakeCommand>,
    mut exit: MessageWriter<AppExit>,
) {
    // one command an update, so that each one's landing is shown
    let mut commanded = false;
    match typed.0.try_recv() {
        Ok(line) if line.trim().is_empty() => commanded = true,
        Ok(line) => match parse_command(&line) {
            Ok(Some(command)) => {
                commands.write(command);
                commanded = true;
            }
            Ok(None) => {
                exit.write(AppExit::Success);
            }
            Err(e) => {
                println!("{e}");
                commanded = true;
            }
        },
        Err(crossbeam_channel::TryRecvError::Empty) => {}
        Err(crossbeam_channel::TryRecvError::Disconnected) => state.input_closed = true,
    }
    // with nothing more to come, the player stops once the take does
    let stopped = takes
        .player
        .as_ref()
        .is_none_or(|p| p.transport() == Transport::Stopped);
    if state.input_closed && stopped && !commanded {
        exit.write(AppExit::Success);
    }
}

fn say_notices(
    mut notices: MessageReader<TakeNotice>,
    takes: Res<Takes>,
    mut exit: MessageWriter<AppExit>,
) {
    for notice in notices.read() {
        println!("{notice}");
        if takes.player.is_none() && matches!(notice, TakeNotice::CannotOpen { .. }) {
            exit.write(AppExit::error());
        }
    }
}

/// A line when the frame shown changes (at most a few a second while playing).
fn say_where(takes: Res<Takes>, pose: Res<BodyPose>, mut state: ResMut<PlayState>) {
    let Some(player) = &takes.player else {
        return;
    };
    let Some(frame) = player.position() else {
        return;
    };
    let playing = player.transport() != Transport::Stopped;
    let now = Instant::now();
    if state.last_said == Some((frame, playing)) || (playing && now < state.next_status) {
        return;
    }
    state.last_said = Some((frame, playing));
    state.next_status = now + Duration::from_millis(250);
    // the frame's time: its sample's time stamp in the joint data
    let line = format!(
        "frame {frame}/{}  {:8.3} s  {}",
        player.len(),
        player.frame_time(frame).as_secs_f64(),
        match player.transport() {
            Transport::Stopped => "stopped".to_string(),
            Transport::Playing { speed } => format!("playing {speed}×"),
        }
    );
    println!("{line}{}", joints_glance(&pose));
}
