//! [`StatusPlugin`]: what a performer or operator reads on the terminal. Every notice
//! (the suit's, the takes', the output server's, the joint data's and each triggered
//! take's export) as a line; each tape's problem when it appears or changes, and when
//! it is gone; and a status line a second: tapes, rate, drops, homing, the output
//! server's and the triggers' counters, a few joints.

use crate::runner::CapturePriority;
use crate::triggered_export::{export_closed_takes, TakeExportNotice};
use bevy::prelude::*;
use export::{ExportNotice, ExportSystems};
use shapewrap::{BodyModel, BodyPart, BodyPose, Joint, SuitNotice, TapeStatuses};
use std::time::{Duration, Instant};
use stream::{OutputServer, OutputStream, ServerCounters, StreamNotice};
use takes::{RemoteTakes, SerialTrigger, TakeNotice};

/// Prints the notices and the status line.
pub struct StatusPlugin;

impl Plugin for StatusPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<StatusClock>()
            .add_message::<TakeExportNotice>()
            .add_systems(Update, (print_notices, print_tape_problems, print_status))
            // the files' notices come as they are completed, at exit too
            .add_systems(
                Last,
                print_export_notices
                    .after(ExportSystems::Finish)
                    .after(export_closed_takes),
            );
    }
}

/// When the capture started: the status line's clock.
#[derive(Resource, Clone, Copy, Debug)]
pub struct StatusClock {
    pub started: Instant,
}

impl Default for StatusClock {
    fn default() -> Self {
        StatusClock {
            started: Instant::now(),
        }
    }
}

/// The status line's second: a repeating timer ticked by real time.
struct StatusTimer(Timer);

impl FromWorld for StatusTimer {
    /// Made in the first update, with the time since the capture started already on
    /// it (real time's first update counts none): the lines fall on whole seconds of
    /// [`StatusClock`]'s, the first a second after the start (at once, if starting
    /// took longer).
    fn from_world(world: &mut World) -> Self {
        let mut timer = Timer::new(Duration::from_secs(1), TimerMode::Repeating);
        // set, not ticked: the first tick finds it finished when over a second
        timer.set_elapsed(world.resource::<StatusClock>().started.elapsed());
        StatusTimer(timer)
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
        match notice {
            // as the capture's other errors
            StreamNotice::CannotStart { .. } => eprintln!("{notice}"),
            _ => println!("{notice}"),
        }
    }
    for notice in take_notices.read() {
        println!("{notice}");
    }
}

/// Each tape's problem (its files, its frames, its port) on standard error as it appears
/// or changes, and a line when it is gone: the status line only counts them.
fn print_tape_problems(statuses: Res<TapeStatuses>, mut said: Local<Vec<Option<String>>>) {
    said.resize(statuses.0.len(), None);
    for ((part, status), said) in BodyPart::ALL.iter().zip(&statuses.0).zip(said.iter_mut()) {
        let now = status.problem.as_ref().map(ToString::to_string);
        if now == *said {
            continue;
        }
        match &now {
            Some(problem) => eprintln!("{part}: {problem}"),
            None => println!("{part}: its problem is gone"),
        }
        *said = now;
    }
}

/// A file's failure goes to standard error, as the capture's other errors.
fn print_export_notices(
    mut notices: MessageReader<ExportNotice>,
    mut take_exports: MessageReader<TakeExportNotice>,
) {
    for notice in notices.read() {
        match notice {
            ExportNotice::Recorded { .. } => println!("{notice}"),
            ExportNotice::Failed(_) => eprintln!("{notice}"),
        }
    }
    for notice in take_exports.read() {
        println!("{notice}");
    }
}

/// One line a second: tapes, rate, drops, a few joints.
#[allow(clippy::too_many_arguments)] // a system: each is a resource it reads
fn print_status(
    clock: Res<StatusClock>,
    statuses: Res<TapeStatuses>,
    pose: Res<BodyPose>,
    model: Res<BodyModel>,
    stream: Option<Res<OutputStream>>,
    remote: Option<Res<RemoteTakes>>,
    trigger: Option<Res<SerialTrigger>>,
    priority: Option<Res<CapturePriority>>,
    real: Res<Time<Real>>,
    mut timer: Local<StatusTimer>,
) {
    if !timer.0.tick(real.delta()).just_finished() {
        return;
    }
    let mut line = status_line(
        clock.started.elapsed(),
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
