//! [`StreamPlugin`]: each solved pose, as one line of Global Position and Orientation or
//! MotionBuilder text (the same writers as the files), published to the output server.

use crate::server::OutputServer;
use crate::vmc::VmcSkeleton;
use bevy_app::{App, Plugin, PreUpdate, Update};
use bevy_ecs::prelude::*;
use export::{Delimiter, GpoLayout, GpoWriter, MobuWriter, SampleClock};
use shapewrap::{BodyModel, BodyPart, BodyPose, SuitSystems, TapeReadings};
use std::net::{SocketAddr, UdpSocket};
use std::time::Instant;

/// The line format the server sends (the manual offers these two).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamFormat {
    Gpo,
    Mobu,
}

enum LineWriter {
    Gpo(GpoWriter<Vec<u8>>),
    Mobu(Box<MobuWriter<Vec<u8>>>),
}

/// The output server and the writer of its lines.
#[derive(Resource)]
pub struct OutputStream {
    pub server: OutputServer,
    writer: LineWriter,
    /// One sample per poll period, as the joint-data files; time stamps count from
    /// the first sample on the data clock, as theirs do.
    clock: SampleClock,
    last_sequence: u64,
}

impl OutputStream {
    /// Lines for a suit of `parts`, solved by `model`, at `rate_hz` samples a second.
    /// `delimiter` is the Output Settings' "Comma delimited": GPO lines follow it, as
    /// the GPO files do (the server sends that format's lines); MotionBuilder lines are
    /// always space-delimited, as the files, since the plug-ins read them so.
    pub fn new(
        server: OutputServer,
        format: StreamFormat,
        parts: &[BodyPart],
        model: &BodyModel,
        delimiter: Delimiter,
        rate_hz: f64,
    ) -> Self {
        let writer = match format {
            StreamFormat::Gpo => {
                LineWriter::Gpo(GpoWriter::new(Vec::new(), GpoLayout::new(parts), delimiter))
            }
            StreamFormat::Mobu => LineWriter::Mobu(Box::new(MobuWriter::new(Vec::new(), model))),
        };
        OutputStream {
            server,
            writer,
            clock: SampleClock::new(rate_hz),
            last_sequence: 0,
        }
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
        let line = match &mut self.writer {
            LineWriter::Gpo(w) => w.write_pose(pose, time_ms).map(|_| w.get_mut()),
            LineWriter::Mobu(w) => w.write_pose(pose, time_ms).map(|_| w.get_mut()),
        };
        // writing into a Vec cannot fail
        if let Ok(line) = line {
            self.server.publish(std::mem::take(line));
        }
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

/// What the stream tells the operator (refused requests and the like).
#[derive(Message, Clone, Debug, PartialEq)]
pub struct StreamNotice(pub String);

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
        for line in stream.server.log().try_iter() {
            notices.write(StreamNotice(line));
        }
    }
}
