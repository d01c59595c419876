//! Plugin assembly: the headless live app (`MinimalPlugins` + the suit pipeline + a
//! status line), and the calibration session that starts every capture.

use crate::export_queue::ExportQueue;
use crate::joint_files::{AutoExport, JointFiles};
use crate::settings::{
    follow_remote_trigger_settings, follow_trigger_settings, OutputSettings, OutputSettingsPlugin,
    StreamedSuit,
};
use anyhow::{bail, Context, Result};
use bevy::app::{AppExit, ScheduleRunnerPlugin};
use bevy::prelude::*;
use export::{ExportPlugin, JointRecording};
use shapewrap::reader::{PortConfig, ReaderConfig, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimSuit};
use shapewrap::{
    BodyModel, BodyPart, BodyPose, CalibrationDir, Joint, ShapeWrapPlugin, Subject, SuitCommand,
    SuitInput, SuitNotice, TapeStatuses,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stream::{
    OutputServer, OutputStream, ServerConfig, ServerCounters, StreamNotice, StreamPlugin, VmcOutput,
};
use takes::remote::{AllowedSources, RemoteTrigger};
use takes::trigger::{TriggerLine, TriggerSettings, TriggeredTakes};
use takes::{
    RemoteTakes, SerialTrigger, TakeClosed, TakeCommand, TakeNotice, TakeSystems, Takes,
    TakesPlugin,
};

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

#[derive(Clone, Debug)]
pub struct LiveOptions {
    pub source: Source,
    pub subject: Subject,
    pub calibration_dir: Option<PathBuf>,
    pub poll_hz: f64,
    pub interval: u32,
    pub run_for: Option<Duration>,
    /// Joint data recorded from homing on.
    pub record: JointFiles,
    /// A raw take recorded from homing on, into this new folder.
    pub take: Option<PathBuf>,
    /// Takes started and stopped by an optical system's UDP packets received here,
    /// recorded into `takes_dir/<Name>`.
    pub remote_trigger: Option<std::net::SocketAddr>,
    /// The sources the remote trigger takes packets from (`--remote-trigger-from`); none:
    /// the Output Settings' `remote_trigger_from` when the capture follows them, else this
    /// host's addresses and interface subnets ([`takes::remote::SourceFilter::default_for`]).
    pub remote_trigger_from: Option<AllowedSources>,
    pub takes_dir: PathBuf,
    /// Serial-port triggered recording, armed once homing is captured.
    pub trigger: Option<TriggerOptions>,
    /// The output server.
    pub stream: Option<StreamOptions>,
    /// The studio's Output Settings instead of `stream`: the output server follows them
    /// as they change.
    pub output_settings: Option<OutputSettings>,
}

/// The output server's settings and the lines it sends.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamOptions {
    pub server: ServerConfig,
    /// A format the server can send ([`export::Format::streams`]).
    pub format: export::Format,
    pub delimiter: export::Delimiter,
    /// VMC bundles to this receiver, this many times a second.
    pub vmc: Option<(std::net::SocketAddr, f64)>,
}

impl StreamOptions {
    /// Starts the server, for lines of a suit of `parts` solved by `model`, at
    /// `rate_hz` samples a second.
    pub fn start(
        &self,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<OutputStream> {
        let server = OutputServer::start(self.server.clone())
            .with_context(|| format!("cannot start the output server on {}", self.server.bind))?;
        let stream = OutputStream::new(server, self.format, parts, model, self.delimiter, rate_hz)?;
        println!(
            "output server on {} ({}, {}){}",
            stream.server.address(),
            self.format.label(),
            if self.server.per_sample {
                "a request per sample"
            } else {
                "continuous"
            },
            if self.server.allow_forwarding {
                "; requests may name other hosts"
            } else {
                ""
            }
        );
        Ok(stream)
    }

    /// The VMC sender, if asked for.
    pub fn start_vmc(&self, model: &BodyModel) -> Result<Option<VmcOutput>> {
        let Some((target, rate)) = self.vmc else {
            return Ok(None);
        };
        let vmc = VmcOutput::new(target, rate, model)
            .with_context(|| format!("cannot send VMC to {target}"))?;
        println!("VMC to {target}, {rate} Hz");
        Ok(Some(vmc))
    }

    /// The output server (and VMC) into `app`.
    pub fn add_to(
        &self,
        app: &mut App,
        model: &BodyModel,
        parts: &[BodyPart],
        rate_hz: f64,
    ) -> Result<()> {
        app.insert_resource(self.start(model, parts, rate_hz)?);
        if let Some(vmc) = self.start_vmc(model)? {
            app.insert_resource(vmc);
        }
        app.add_plugins(StreamPlugin);
        Ok(())
    }
}

/// Serial-port triggered recording: where triggers come from, the Triggered Output
/// Properties, and the joint data written after each take closes.
#[derive(Clone, Debug)]
pub struct TriggerOptions {
    pub port: Option<PathBuf>,
    pub settings: TriggerSettings,
    pub export: AutoExport,
}

/// The simulated suit, kept alive as long as the app.
#[derive(Resource)]
pub struct SimulatedSuit(pub SimSuit);

/// Frames averaged for the simulated suit's flat-offset capture.
const SIM_FLAT_FRAMES: usize = 20;
/// How long the simulated performer holds the homing pose before it is captured.
const SIM_HOMING_HOLD: Duration = Duration::from_millis(300);

/// Where a session is in its calibration.
#[derive(Resource, Clone, Debug, PartialEq)]
pub enum Session {
    WaitingForTapes,
    CapturingFlat { captured: usize },
    HoldingHoming { since: Instant },
    CountingDown { until: Instant, last_said: u64 },
    Live,
}

#[derive(Resource)]
struct RunOptions {
    started: Instant,
    run_for: Option<Duration>,
    home_after: Duration,
    motion: Motion,
}

/// A flag that Ctrl-C sets; the handler is installed once per process.
pub fn interrupted_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || set.store(true, Ordering::Relaxed)) {
            eprintln!("Ctrl-C will not stop cleanly: {e}");
        }
        flag
    })
    .clone()
}

/// Builds the headless live app.
pub fn headless_app(options: LiveOptions) -> Result<App> {
    if let Some(take) = options.take.as_ref().filter(|take| take.exists()) {
        bail!(
            "{}: the take already exists; takes are never overwritten",
            take.display()
        );
    }
    let mut app = App::new();
    app.add_plugins(MinimalPlugins.set(ScheduleRunnerPlugin::run_loop(Duration::from_millis(5))));
    let reader_config = ReaderConfig {
        poll_hz: options.poll_hz,
        ..ReaderConfig::default()
    };
    let (ports, calibration_dir, home_after, motion) = match options.source {
        Source::Simulated { motion } => {
            let sim = SimSuit::start(SimConfig {
                subject: options.subject.clone(),
                motion: Motion::Flat,
                ..SimConfig::default()
            })?;
            let dir = options
                .calibration_dir
                .clone()
                .unwrap_or_else(|| sim.port_path(BodyPart::Back).with_file_name("calibration"));
            sim.write_calibrations(&dir)
                .context("writing the simulated tapes' calibration files")?;
            println!(
                "simulated suit: {} tapes, calibration in {}",
                sim.parts().len(),
                dir.display()
            );
            let ports = sim.port_configs();
            app.insert_resource(SimulatedSuit(sim));
            (ports, Some(dir), Duration::ZERO, motion)
        }
        Source::Ports { ports, home_after } => (
            ports,
            options.calibration_dir.clone(),
            home_after,
            Motion::Idle,
        ),
    };
    if calibration_dir.is_none() {
        bail!("real tapes need --calibration-dir: the folder of their tape-<serial>.toml files");
    }
    let model = BodyModel::new(options.subject, options.interval);
    let parts: Vec<BodyPart> = ports.iter().map(|p: &PortConfig| p.part).collect();
    let mut recording = JointRecording::new(options.poll_hz);
    for (writer, path) in options.record.open(&model, &parts, options.poll_hz)? {
        recording.add(writer, path);
    }
    if let Some(address) = options.remote_trigger {
        let allowed = options.remote_trigger_from.or_else(|| {
            let settings = options.output_settings.as_ref()?;
            settings.remote_trigger_from
        });
        let trigger = RemoteTrigger::start(address, allowed)
            .with_context(|| format!("cannot listen for capture packets on {address}"))?;
        println!(
            "listening for CaptureStart/CaptureStop on {} from {}; takes go to {}",
            trigger.address(),
            trigger.allowed(),
            options.takes_dir.display()
        );
        app.insert_resource(RemoteTakes::new(trigger, options.takes_dir.clone()));
        if options.remote_trigger_from.is_none() && options.output_settings.is_some() {
            // the command line's choice stands; otherwise the dialog's field is followed
            app.add_systems(Update, follow_remote_trigger_settings);
        }
    }
    if let Some(trigger) = &options.trigger {
        let machine = TriggeredTakes::new(trigger.settings.clone())
            .context("cannot arm the serial-port trigger")?;
        app.insert_resource(SerialTrigger {
            line: trigger.port.clone().map(TriggerLine::start),
            machine,
            armed: false,
        })
        .insert_resource(ExportsAfterTakes {
            export: trigger.export.clone(),
            queue: ExportQueue::default(),
        })
        .add_systems(Last, export_closed_takes.after(TakeSystems::Finish));
    }
    app.add_message::<StreamNotice>();
    if let Some(stream) = &options.stream {
        stream.add_to(&mut app, &model, &parts, options.poll_hz)?;
    } else if let Some(settings) = options.output_settings {
        app.insert_resource(settings)
            .insert_resource(StreamedSuit {
                parts: parts.clone(),
                rate_hz: options.poll_hz,
            })
            .add_plugins((StreamPlugin, OutputSettingsPlugin))
            .insert_resource(ExportsAfterTakes {
                export: AutoExport::default(),
                queue: ExportQueue::default(),
            })
            .add_systems(Update, follow_trigger_settings)
            .add_systems(Last, export_closed_takes.after(TakeSystems::Finish));
    }
    let reader = SuitReader::start(ports, reader_config);
    app.set_runner(run_on_frames);
    app.insert_resource(model)
        .insert_resource(recording)
        .insert_resource(Takes::new(options.poll_hz))
        .insert_resource(TakeToRecord(options.take.clone()))
        .add_plugins((ShapeWrapPlugin, TakesPlugin, ExportPlugin))
        .insert_resource(SuitInput(reader))
        .insert_resource(CalibrationDir(calibration_dir))
        .insert_resource(RunOptions {
            started: Instant::now(),
            run_for: options.run_for,
            home_after,
            motion,
        })
        .insert_resource(Session::WaitingForTapes)
        .insert_resource(Interrupted(interrupted_flag()))
        .add_systems(
            Update,
            (
                (run_session, start_recording).chain(),
                print_notices,
                print_status,
                stop_when_done,
            ),
        );
    run_schedules_on_this_thread(&mut app);
    Ok(app)
}

/// Runs every schedule of `app` with the single-threaded executor, so that each system
/// runs on the thread that calls `update()`. The root crate enables Bevy's
/// `multi_threaded` (the studio window needs it), under which the systems would run on
/// the shared compute task pool at normal priority (in the studio, behind rendering
/// tasks): the capture thread's raised priority ([`run_on_frames`]) would reach none of
/// them. The pipeline is a chain of small systems, which gain nothing from the pool.
/// Schedules added afterwards keep the default executor: call it again after them.
pub fn run_schedules_on_this_thread(app: &mut App) {
    use bevy::ecs::schedule::{Schedules, SingleThreadedExecutor};
    let mut schedules = app.world_mut().resource_mut::<Schedules>();
    for (_, schedule) in schedules.iter_mut() {
        schedule.set_executor(SingleThreadedExecutor::new());
    }
}

/// Whether the capture's thread runs at a raised priority (`Err`: why not).
#[derive(Resource, Clone, Debug)]
pub struct CapturePriority(pub Result<shapewrap::reader::Raised, String>);

/// Longest wait between updates when no frame comes.
const IDLE_WAIT: Duration = Duration::from_millis(5);

/// Runs the app, updating as soon as a tape's frame arrives (or every [`IDLE_WAIT`]
/// without one), so that a frame reaches the solve, the files and the network within a
/// fraction of a millisecond rather than after a fixed sleep.
fn run_on_frames(mut app: App) -> AppExit {
    // the thread that updates: each frame is solved, recorded and sent from here
    let priority = shapewrap::reader::raise_thread_priority();
    if let Err(why) = &priority {
        app.world_mut()
            .write_message(SuitNotice::CaptureThreadPriority {
                why: why.to_string(),
            });
    }
    app.insert_resource(CapturePriority(priority));
    while app.plugins_state() == bevy::app::PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    // again, for the schedules of plugins added after `headless_app` (the studio's link)
    run_schedules_on_this_thread(&mut app);
    update_on_frames(&mut app)
}

/// The loop of [`run_on_frames`], on an app that is ready to update, until it exits.
pub fn update_on_frames(app: &mut App) -> AppExit {
    let frames = app.world().resource::<SuitInput>().0.events().clone();
    loop {
        let mut select = crossbeam_channel::Select::new();
        select.recv(&frames);
        let ready = select.ready_timeout(IDLE_WAIT).is_ok();
        if ready && frames.is_empty() {
            // ready with nothing in it: the readers are gone
            std::thread::sleep(IDLE_WAIT);
        }
        app.update();
        if let Some(exit) = app.should_exit() {
            return exit;
        }
    }
}

/// Builds and runs the headless live app until it stops.
pub fn run_headless(options: LiveOptions) -> Result<()> {
    match headless_app(options)?.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => bail!("stopped with code {code}"),
    }
}

fn run_session(
    mut session: ResMut<Session>,
    options: Res<RunOptions>,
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
                until: options.started + options.home_after,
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

/// The raw take asked for on the command line, until it starts.
#[derive(Resource)]
struct TakeToRecord(Option<PathBuf>);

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

fn print_notices(
    mut notices: MessageReader<SuitNotice>,
    mut take_notices: MessageReader<TakeNotice>,
    mut stream_notices: MessageReader<StreamNotice>,
) {
    for notice in notices.read() {
        println!("{notice}");
    }
    for notice in stream_notices.read() {
        println!("{notice}");
    }
    for notice in take_notices.read() {
        println!("{notice}");
    }
}

/// One line a second: tapes, rate, drops, a few joints.
#[allow(clippy::too_many_arguments)] // a system: each is a resource it reads
fn print_status(
    options: Res<RunOptions>,
    statuses: Res<TapeStatuses>,
    pose: Res<BodyPose>,
    model: Res<BodyModel>,
    stream: Option<Res<OutputStream>>,
    remote: Option<Res<RemoteTakes>>,
    trigger: Option<Res<SerialTrigger>>,
    priority: Option<Res<CapturePriority>>,
    mut next: Local<Option<Instant>>,
) {
    let now = Instant::now();
    let due = next.get_or_insert(options.started + Duration::from_secs(1));
    if now < *due {
        return;
    }
    *due += Duration::from_secs(1);
    let mut line = status_line(
        options.started.elapsed(),
        &statuses,
        &pose,
        &model,
        priority.as_deref().map(|p| &p.0),
    );
    if let Some(stream) = stream {
        line += &stream_status(&stream.server);
    }
    if let Some(remote) = remote {
        line += &format!("  | remote trigger {} refused", remote.refused());
    }
    if let Some(line_in) = trigger.as_ref().and_then(|t| t.line.as_ref()) {
        line += &format!("  | trigger port {}", line_in.counters().summary());
    }
    println!("{line}");
}

/// The output server's part of the status line: clients, datagrams sent, requests
/// refused (with the reasons that occurred), datagrams held back by a byte cap, and
/// clients dropped because their address was unreachable.
pub fn stream_status(server: &OutputServer) -> String {
    let c = server.counters();
    let get = ServerCounters::get;
    let refusals = c.refusals();
    let refused: u64 = refusals.iter().map(|(_, n)| n).sum();
    let mut line = format!(
        "  | stream {} clients, {} sent, {} requests refused",
        server.clients(),
        get(&c.datagrams),
        refused
    );
    let reasons: Vec<String> = refusals
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(reason, n)| format!("{n} {reason}"))
        .collect();
    if !reasons.is_empty() {
        line += &format!(" ({})", reasons.join(", "));
    }
    for (n, what) in [
        (get(&c.throttled), "held back by the byte cap"),
        (get(&c.unreachable), "dropped as unreachable"),
    ] {
        if n > 0 {
            line += &format!(", {n} {what}");
        }
    }
    line
}

/// The status line: what a performer or operator glances at.
pub fn status_line(
    elapsed: Duration,
    statuses: &TapeStatuses,
    pose: &BodyPose,
    model: &BodyModel,
    capture_priority: Option<&Result<shapewrap::reader::Raised, String>>,
) -> String {
    let connected: Vec<_> = statuses.0.iter().filter(|s| s.connected).collect();
    let rate = if connected.is_empty() {
        0.0
    } else {
        connected.iter().map(|s| s.rate_hz).sum::<f32>() / connected.len() as f32
    };
    let dropped: u64 = statuses.0.iter().map(|s| s.dropped).sum();
    let problems = statuses.0.iter().filter(|s| s.problem.is_some()).count();
    let mut line = format!(
        "{:6.1} s  tapes {}/{}  {:5.1} Hz  dropped {}  {}",
        elapsed.as_secs_f64(),
        connected.len(),
        statuses
            .0
            .iter()
            .filter(|s| s.connected || s.problem.is_some())
            .count(),
        rate,
        dropped,
        match (model.is_homed(), model.homing_stale()) {
            (true, false) => "homed",
            (true, true) => "homing stale (flat offsets changed: home again)",
            (false, _) => "not homed",
        },
    );
    if problems > 0 {
        line += &format!("  problems {problems}");
    }
    // polls may come late under load: say so while it lasts (the notice said why)
    let normal_priority = statuses
        .0
        .iter()
        .any(|s| matches!(s.priority, Some(Err(_))))
        || capture_priority.is_some_and(|p| p.is_err());
    if normal_priority {
        line += "  normal priority";
    }
    line + &joints_glance(pose)
}

/// A few joints' positions (mm, rounded), for status lines.
pub fn joints_glance(pose: &BodyPose) -> String {
    [
        Joint::Hips,
        Joint::LeftWrist,
        Joint::RightWrist,
        Joint::Head,
        Joint::LeftAnkle,
    ]
    .iter()
    .map(|joint| {
        // rounded, and without the minus of a value that rounds to zero
        let p = pose.position(*joint).round() + glam::Vec3::ZERO;
        format!("  | {joint} {} {} {}", p.x, p.y, p.z)
    })
    .collect()
}

/// Set by Ctrl-C (or SIGTERM): the app stops at the end of the update, so that the
/// joint-data files are completed rather than cut off.
#[derive(Resource, Clone)]
struct Interrupted(Arc<AtomicBool>);

fn stop_when_done(
    options: Res<RunOptions>,
    interrupted: Res<Interrupted>,
    mut exit: MessageWriter<AppExit>,
) {
    let out_of_time = options
        .run_for
        .is_some_and(|limit| options.started.elapsed() >= limit);
    if out_of_time || interrupted.0.load(Ordering::Relaxed) {
        exit.write(AppExit::Success);
    }
}

/// Joint data written from each triggered take once it closes, by one export thread
/// for them all (a burst of triggers queues takes, never threads), so that capture goes
/// on meanwhile.
#[derive(Resource)]
pub(crate) struct ExportsAfterTakes {
    pub(crate) export: AutoExport,
    queue: ExportQueue,
}

fn export_closed_takes(
    mut closed: MessageReader<TakeClosed>,
    mut exits: MessageReader<AppExit>,
    mut exports: ResMut<ExportsAfterTakes>,
) {
    for TakeClosed(take) in closed.read() {
        let files = exports.export.files_for(take);
        if files.is_empty() {
            continue;
        }
        if let Err(e) = exports.queue.push(take, files) {
            println!("joint data of {}: {e:#}", take.display());
        }
    }
    // finished ones are reported; at exit, every one is waited for
    let done = if exits.read().next().is_some() {
        exports.queue.finish()
    } else {
        exports.queue.finished()
    };
    for (take, result) in done {
        match result {
            Ok(samples) => println!("joint data of {}: {samples} samples", take.display()),
            Err(e) => println!("joint data of {}: {e:#}", take.display()),
        }
    }
}
