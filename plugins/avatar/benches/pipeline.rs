//! The ECS pipeline's CPU time per frame with the full suit, rendering excluded: eight
//! tapes' frames taken in, calibrated and solved, a joint-data sample written (GPO and
//! BVH), a stream line published, and the mannequin's 68 bones driven and their
//! transforms propagated. Goal: ≤ 1 ms. `cargo bench -p shapestudio-avatar --bench pipeline`
//! (here, beside the avatar, so that it builds without the renderer).

use avatar::mannequin::Character;
use avatar::plugin::spawn_rig;
use avatar::retarget::{BoneMap, Retarget, Rig};
use avatar::{Avatar, AvatarPlugin};
use bevy_app::App;
use bevy_ecs::prelude::*;
use bevy_transform::prelude::*;
use bevy_transform::TransformPlugin;
use criterion::{criterion_group, criterion_main, Criterion};
use export::{
    BvhSkeleton, BvhWriter, Delimiter, ExportPlugin, GpoLayout, GpoWriter, JointRecording,
};
use shapewrap::protocol::{DecodeStats, TapeFrame};
use shapewrap::reader::{ReaderEvent, ReceivedFrame};
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPart, Calibrations, FedEvents, ShapeWrapPlugin, Subject};
use std::io;
use std::time::{Duration, Instant};
use stream::{OutputServer, OutputStream, ServerConfig, StreamPlugin};

/// A BVH sink that keeps nothing (BVH needs to seek back for its frame count).
#[derive(Default)]
struct Sink {
    at: u64,
}

impl io::Write for Sink {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.at += bytes.len() as u64;
        Ok(bytes.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl io::Seek for Sink {
    fn seek(&mut self, to: io::SeekFrom) -> io::Result<u64> {
        if let io::SeekFrom::Start(at) = to {
            self.at = at;
        }
        Ok(self.at)
    }
}

fn pipeline(c: &mut Criterion) {
    let performer = SimPerformer::new(Subject::default(), 1);
    let samples: Vec<Vec<Vec<u16>>> = (0..1000)
        .map(|k| performer.all_counts(Motion::Walk, k as f32 / 100.0))
        .collect();
    let serials: Vec<u16> = BodyPart::ALL
        .iter()
        .map(|p| performer.calibration(*p).serial)
        .collect();

    let mut model = BodyModel::new(Subject::default(), 5);
    let homing = performer.all_counts(Motion::Homing, 0.0);
    let angles: Vec<_> = BodyPart::ALL
        .iter()
        .map(|p| {
            performer
                .calibration(*p)
                .angles(&homing[p.index()])
                .unwrap()
        })
        .collect();
    model.capture_homing(&std::array::from_fn(|i| Some(angles[i].as_slice())));
    let mut recording = JointRecording::new(100.0);
    recording.add(
        Box::new(GpoWriter::new(
            io::sink(),
            GpoLayout::full_suit(),
            Delimiter::Space,
        )),
        "gpo".into(),
    );
    recording.add(
        Box::new(BvhWriter::new(Sink::default(), BvhSkeleton::new(&model, true), 0.01).unwrap()),
        "bvh".into(),
    );
    recording.start();
    let server = OutputServer::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        ..ServerConfig::default()
    })
    .unwrap();
    let stream = OutputStream::new(
        server,
        export::Format::Gpo,
        &BodyPart::ALL,
        &model,
        Delimiter::Space,
        100.0,
    )
    .expect("GPO is streamed");
    let rig = Rig::from_gltf(&Character::mannequin().glb(&model)).unwrap();
    let avatar = Avatar::new(
        Retarget::new(rig.clone(), &BoneMap::mannequin(), &model),
        model.subject().standing_hip_height() / 1000.0,
    );

    let mut app = App::new();
    app.add_plugins((
        TransformPlugin,
        ShapeWrapPlugin,
        ExportPlugin,
        StreamPlugin,
        AvatarPlugin,
    ))
    .insert_resource(Calibrations(std::array::from_fn(|i| {
        Some(performer.calibration(BodyPart::ALL[i]).clone())
    })))
    .insert_resource(model)
    .insert_resource(recording)
    .insert_resource(stream);
    let root = app.world_mut().spawn((Transform::default(), avatar)).id();
    let mut queue = bevy_ecs::world::CommandQueue::default();
    let mut commands = Commands::new(&mut queue, app.world());
    spawn_rig(&mut commands, root, &rig);
    queue.apply(app.world_mut());

    let base = Instant::now();
    let mut k = 0usize;
    let mut frame = move |app: &mut App| {
        let counts = &samples[k % samples.len()];
        let received = base + Duration::from_millis(10 * k as u64);
        let events = BodyPart::ALL.iter().map(|part| {
            ReaderEvent::Frame(ReceivedFrame {
                part: *part,
                frame: TapeFrame::new(serials[part.index()], &counts[part.index()]),
                received,
                decode: DecodeStats::default(),
            })
        });
        app.world_mut().resource_mut::<FedEvents>().0.extend(events);
        app.update();
        k += 1;
    };
    for _ in 0..10 {
        frame(&mut app); // the bones found, everything warm
    }
    c.bench_function("one frame of the full suit through the ECS pipeline", |b| {
        b.iter(|| frame(&mut app))
    });
    let samples = app.world().resource::<JointRecording>().samples();
    assert!(samples > 10, "joint data was written: {samples} samples");
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
