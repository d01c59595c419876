//! [`StreamPlugin`]: each solved pose, as one line of a streamed format's text (Global
//! Position and Orientation or MotionBuilder: the same writers as the files), published
//! to the output server; and as VMC bundles to one receiver.

use crate::notice::StreamNotice;
use crate::server::OutputServer;
use crate::vmc::VmcSkeleton;
use bevy_app::{App, Plugin, PreUpdate, Update};
use bevy_ecs::prelude::*;
use export::{Delimiter, Format, LineWriter, SampleClock, WriterOptions};
use shapewrap::{BodyModel, BodyPart, BodyPose, SuitSystems, TapeReadings};
use std::net::{SocketAddr, UdpSocket};
use std::time::Instant;

/// A format the output server cannot send (only [`Format::streams`] ones: the manual
/// offers those two).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "{} cannot be streamed: the output server sends {} lines",
    .0.label(),
    Format::streamed_names()
)]
pub struct NotStreamed(pub Format);

/// `format`, if the output server can send it.
pub fn streamed(format: Format) -> Result<Format, NotStreamed> {
    if format.streams() {
        Ok(format)
    } else {
        Err(NotStreamed(format))
    }
}

/// The output server and the writer of its lines.
#[derive(Resource)]
pub struct OutputStream {
    pub server: OutputServer,
    writer: Box<dyn LineWriter + Send + Sync>,
    /// One sample per poll period, as the joint-data files; time stamps count from
    /// the first sample on the data clock, as theirs do.
    clock: SampleClock,
    last_sequence: u64,
}

impl OutputStream {
    /// Lines for a suit of `parts`, solved by `model`, at `rate_hz` samples a second.
    /// `delimiter` is the Output Settings' "Comma delimited": GPO lines follow it, as
    /// the GPO files do (the server sends that format's lines); MotionBuilder lines are
    /// always space-delimited, as the files, since the plug-ins read them so. Refuses a
    /// format the server cannot send.
    pub fn new(
        server: OutputServer,
        format: Format,
        parts: &[BodyPart],
        model: &BodyModel,
        delimiter: Delimiter,
        rate_hz: f64,
    ) -> Result<Self, NotStreamed> {
        let options = WriterOptions {
            model,
            parts,
            rate_hz,
            toes: false,
            delimiter,
        };
        let writer = format.line_writer(&options).ok_or(NotStreamed(format))?;
        Ok(OutputStream {
            server,
            writer,
            clock: SampleClock::new(rate_hz),
            last_sequence: 0,
        })
    }

    /// When the data clock's time stamps start (the first sample's arrival), once a
    /// sample was sent: a line's time stamp plus this is when its newest frame was read.
    pub fn clock_start(&self) -> Option<Instant> {
        self.clock.origin()
    }

    /// Publishes the pose as of `arrival` (the data clock), due on the sample clock:
    /// its time stamp is [`SampleClock::time_ms`], the files' definition.
    pub fn publish(&mut self, pose: &BodyPose, arrival: Instant) {
        let time_ms = self.clock.time_ms(arrival);
        self.server.publish(self.writer.line(pose, time_ms));
    }
}

/// VMC output: the pose as OSC bundles to one receiver, at its own rate.
#[derive(Resource)]
pub struct VmcOutput {
    socket: UdpSocket,
    target: SocketAddr,
    skeleton: VmcSkeleton,
    clock: SampleClock,
    started: Option<Instant>,
    last_sequence: u64,
    pub bundles_sent: u64,
    pub send_errors: u64,
}

impl VmcOutput {
    /// Bundles to `target` at `rate_hz`, for poses solved by `model`.
    pub fn new(target: SocketAddr, rate_hz: f64, model: &BodyModel) -> std::io::Result<Self> {
        let bind: SocketAddr = if target.is_ipv4() {
            ([0, 0, 0, 0], 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(bind)?;
        // a send never holds up the schedule; a full buffer is a dropped bundle
        socket.set_nonblocking(true)?;
        Ok(VmcOutput {
            socket,
            target,
            skeleton: VmcSkeleton::new(model),
            clock: SampleClock::new(rate_hz),
            started: None,
            last_sequence: 0,
            bundles_sent: 0,
            send_errors: 0,
        })
    }

    pub fn target(&self) -> SocketAddr {
        self.target
    }

    fn send(&mut self, pose: &BodyPose, at: Instant) {
        let started = *self.started.get_or_insert(at);
        let time_s = at.duration_since(started).as_secs_f32();
        for bundle in self.skeleton.bundles(pose, time_s) {
            match self.socket.send_to(&bundle, self.target) {
                Ok(_) => self.bundles_sent += 1,
                Err(_) => self.send_errors += 1,
            }
        }
    }
}

pub struct StreamPlugin;

impl Plugin for StreamPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<StreamNotice>()
            .add_systems(
                PreUpdate,
                (publish_pose, send_vmc).after(SuitSystems::Solve),
            )
            .add_systems(Update, server_notices);
    }
}

/// When a new pose is due on an output's sample clock: its data-clock time.
fn due_sample(
    last_sequence: &mut u64,
    clock: &mut SampleClock,
    pose: &BodyPose,
    readings: &TapeReadings,
) -> Option<Instant> {
    if pose.sequence == 0 || pose.sequence == *last_sequence {
        return None;
    }
    *last_sequence = pose.sequence;
    let arrival = readings.newest_arrival().unwrap_or_else(Instant::now);
    clock.due(arrival).then_some(arrival)
}

fn publish_pose(
    stream: Option<ResMut<OutputStream>>,
    pose: Res<BodyPose>,
    readings: Res<TapeReadings>,
) {
    let Some(mut stream) = stream else {
        return;
    };
    let stream = &mut *stream;
    if let Some(arrival) = due_sample(
        &mut stream.last_sequence,
        &mut stream.clock,
        &pose,
        &readings,
    ) {
        stream.publish(&pose, arrival);
    }
}

fn send_vmc(vmc: Option<ResMut<VmcOutput>>, pose: Res<BodyPose>, readings: Res<TapeReadings>) {
    let Some(mut vmc) = vmc else {
        return;
    };
    let vmc = &mut *vmc;
    if let Some(arrival) = due_sample(&mut vmc.last_sequence, &mut vmc.clock, &pose, &readings) {
        vmc.send(&pose, arrival);
    }
}

fn server_notices(stream: Option<Res<OutputStream>>, mut notices: MessageWriter<StreamNotice>) {
    if let Some(stream) = stream {
        notices.write_batch(stream.server.log().try_iter());
    }
}
