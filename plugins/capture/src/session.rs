//! [`SessionPlugin`]: the calibration session that starts every live capture. The
//! simulated suit is calibrated by itself (flat offsets, then the homing pose held and
//! captured); real tapes get a countdown to homing. Once homed, joint data, the raw
//! take asked for and the serial-port trigger all start in the same update, so that the
//! take replays into the same joint data.

use anyhow::{bail, Context, Result};
use bevy::prelude::*;
use export::JointRecording;
use shapewrap::reader::{PortConfig, ReaderConfig, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimSuit};
use shapewrap::{
    BodyModel, BodyPart, CalibrationDir, Subject, SuitCommand, SuitInput, SuitNotice, TapeStatuses,
};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use takes::{SerialTrigger, TakeCommand};

/// Runs the calibration session (see the module's doc). Needs [`SessionOptions`], and
/// a [`SimulatedSuit`] for the simulated suit.
pub struct SessionPlugin;

impl Plugin for SessionPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(Session::WaitingForTapes)
            .init_resource::<TakeToRecord>()
            .add_systems(Update, (run_session, start_recording).chain());
    }
}

/// Where the tapes' data comes from.
#[derive(Clone, Debug)]
pub enum Source {
    /// The built-in simulated suit on pseudo-terminals, calibrated automatically
    /// (flat offsets, then homing), then playing `motion`.
    Simulated { motion: Motion },
    /// Real tapes; homing is captured `home_after` the start.
    Ports {
        ports: Vec<PortConfig>,
        home_after: Duration,
    },
}

/// The tapes a session will read, their source started ([`Source::start`]).
pub struct SessionTapes {
    ports: Vec<PortConfig>,
    calibration_dir: PathBuf,
    home_after: Duration,
    motion: Motion,
}

impl Source {
    /// Starts the source. The simulated suit starts on its pseudo-terminals, its tapes'
    /// calibration files written into `calibration_dir` (none: a `calibration` folder
    /// beside its ports), and is kept as a [`SimulatedSuit`] in `app`; real tapes need
    /// `calibration_dir`, the folder of their files.
    pub fn start(
        self,
        app: &mut App,
        subject: &Subject,
        calibration_dir: Option<PathBuf>,
    ) -> Result<SessionTapes> {
        match self {
            Source::Simulated { motion } => {
                let sim = SimSuit::start(SimConfig {
                    subject: subject.clone(),
                    motion: Motion::Flat,
                    ..SimConfig::default()
                })?;
                let dir = calibration_dir
                    .unwrap_or_else(|| sim.port_path(BodyPart::Back).with_file_name("calibration"));
                sim.write_calibrations(&dir)
                    .context("writing the simulated tapes' calibration files")?;
                println!(
                    "simulated suit: {} tapes, calibration in {}",
                    sim.parts().len(),
                    dir.display()
                );
                let tapes = SessionTapes {
                    ports: sim.port_configs(),
                    calibration_dir: dir,
                    home_after: Duration::ZERO,
                    motion,
                };
                app.insert_resource(SimulatedSuit(sim));
                Ok(tapes)
            }
            Source::Ports { ports, home_after } => {
                let Some(calibration_dir) = calibration_dir else {
                    bail!(
                        "real tapes need --calibration-dir: the suit folder of their .mst and calibration files"
                    );
                };
                Ok(SessionTapes {
                    ports,
                    calibration_dir,
                    home_after,
                    motion: Motion::Idle,
                })
            }
        }
    }
}

impl SessionTapes {
    /// The body parts of the tapes, in their ports' order.
    pub fn parts(&self) -> Vec<BodyPart> {
        self.ports.iter().map(|port| port.part).collect()
    }

    /// Starts reading the tapes (a reader thread per port, polled `poll_hz` times a
    /// second) and the session's clock: with real tapes, homing is captured
    /// `home_after` the capture `started`.
    pub fn start_reading(self, app: &mut App, poll_hz: f64, started: Instant) {
        let reader = SuitReader::start(
            self.ports,
            ReaderConfig {
                poll_hz,
                ..ReaderConfig::default()
            },
        );
        app.insert_resource(SuitInput(reader))
            .insert_resource(CalibrationDir(Some(self.calibration_dir)))
            .insert_resource(SessionOptions {
                homing_at: started + self.home_after,
                motion: self.motion,
            });
    }
}

/// Where a session is in its calibration.
#[derive(Resource, Clone, Debug, PartialEq)]
pub enum Session {
    WaitingForTapes,
    CapturingFlat { captured: usize },
    HoldingHoming { since: Instant },
    CountingDown { until: Instant, last_said: u64 },
    Live,
}

/// How the session goes.
#[derive(Resource, Clone, Debug)]
pub struct SessionOptions {
    /// With real tapes: when homing is captured (the performer stands in the pose).
    pub homing_at: Instant,
    /// What the simulated suit plays once calibrated.
    pub motion: Motion,
}

/// The simulated suit, kept alive as long as the app.
#[derive(Resource)]
pub struct SimulatedSuit(pub SimSuit);

/// The raw take asked for on the command line, until it starts.
#[derive(Resource, Default)]
pub struct TakeToRecord(pub Option<PathBuf>);

/// Frames averaged for the simulated suit's flat-offset capture.
const SIM_FLAT_FRAMES: usize = 20;
/// How long the simulated performer holds the homing pose before it is captured.
const SIM_HOMING_HOLD: Duration = Duration::from_millis(300);

fn run_session(
    mut session: ResMut<Session>,
    options: Res<SessionOptions>,
    sim: Option<Res<SimulatedSuit>>,
    input: Res<SuitInput>,
    statuses: Res<TapeStatuses>,
    mut notices: MessageReader<SuitNotice>,
    mut commands: MessageWriter<SuitCommand>,
) {
    let tapes = input.0.ports().len();
    let ready = statuses
        .0
        .iter()
        .filter(|s| s.connected && s.frames > 5)
        .count();
    let (mut captured_now, mut refused) = (0, false);
    for notice in notices.read() {
        captured_now += usize::from(matches!(notice, SuitNotice::FlatCaptured { .. }));
        refused |= matches!(notice, SuitNotice::FlatNotCaptured { .. });
    }
    let next = match (&*session, &sim) {
        (Session::WaitingForTapes, Some(_)) if ready == tapes => {
            commands.write(SuitCommand::CaptureFlat {
                frames: SIM_FLAT_FRAMES,
            });
            Some(Session::CapturingFlat { captured: 0 })
        }
        (Session::WaitingForTapes, None) => {
            println!("stand in the homing pose: arms forward, palms down, feet forward");
            Some(Session::CountingDown {
                until: options.homing_at,
                last_said: u64::MAX,
            })
        }
        (Session::CapturingFlat { .. }, Some(_)) if refused => {
            // a capture refused (a tape slow to answer on a busy machine): try again,
            // rather than wait for good for offsets that will never come
            commands.write(SuitCommand::CaptureFlat {
                frames: SIM_FLAT_FRAMES,
            });
            Some(Session::CapturingFlat { captured: 0 })
        }
        (Session::CapturingFlat { captured }, Some(sim)) => {
            let captured = captured + captured_now;
            if captured >= tapes {
                sim.0.set_motion(Motion::Homing);
                Some(Session::HoldingHoming {
                    since: Instant::now(),
                })
            } else {
                Some(Session::CapturingFlat { captured })
            }
        }
        (Session::HoldingHoming { since }, Some(sim)) if since.elapsed() >= SIM_HOMING_HOLD => {
            commands.write(SuitCommand::CaptureHoming);
            sim.0.set_motion(options.motion);
            println!("playing {}", options.motion);
            Some(Session::Live)
        }
        (Session::CountingDown { until, last_said }, _) => {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                commands.write(SuitCommand::CaptureHoming);
                Some(Session::Live)
            } else {
                let secs = left.as_secs() + 1;
                if secs != *last_said {
                    println!("homing in {secs}…");
                }
                Some(Session::CountingDown {
                    until: *until,
                    last_said: secs,
                })
            }
        }
        _ => None,
    };
    if let Some(next) = next {
        *session = next;
    }
}

/// Joint data and the raw take are recorded from homing on, starting in the same update,
/// so that the take replays into the same joint data.
fn start_recording(
    session: Res<Session>,
    model: Res<BodyModel>,
    mut recording: ResMut<JointRecording>,
    mut take: ResMut<TakeToRecord>,
    mut take_commands: MessageWriter<TakeCommand>,
    trigger: Option<ResMut<SerialTrigger>>,
) {
    if *session != Session::Live || !model.is_homed() {
        return;
    }
    if let Some(mut trigger) = trigger.filter(|t| !t.armed) {
        trigger.armed = true;
        println!(
            "trigger armed: takes go to {}",
            trigger.machine.settings().base.display()
        );
    }
    if !recording.is_empty() && !recording.is_recording() {
        recording.start();
        println!("recording joint data");
    }
    if let Some(dir) = take.0.take() {
        take_commands.write(TakeCommand::StartRecording(dir));
    }
}
