//! A one-hour take at 100 Hz (360,000 frames) written to BVH, C3D and Global Position
//! and Orientation text, each on its own, to a sink that keeps only the byte count: the
//! cost measured is the formats' (conversion and number formatting), not the disk's.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use export::bvh::{BvhSkeleton, BvhWriter};
use export::c3d::C3dWriter;
use export::gpo::{GpoLayout, GpoWriter};
use export::Delimiter;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyModel, BodyPose, Joint, Subject};
use std::io::{self, Seek, SeekFrom, Write};
use std::time::Duration;

const FRAMES: usize = 360_000;

/// Counts bytes and seeks; keeps nothing.
#[derive(Default)]
struct Sink {
    at: u64,
    end: u64,
}

impl Write for Sink {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.at += bytes.len() as u64;
        self.end = self.end.max(self.at);
        Ok(bytes.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for Sink {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        self.at = match to {
            SeekFrom::Start(at) => at,
            SeekFrom::End(d) => (self.end as i64 + d) as u64,
            SeekFrom::Current(d) => (self.at as i64 + d) as u64,
        };
        Ok(self.at)
    }
}

fn hour(c: &mut Criterion) {
    let performer = SimPerformer::new(Subject::default(), 1);
    // a walk cycle of distinct poses, played over and over
    let poses: Vec<BodyPose> = (0..1100)
        .map(|k| performer.truth(Motion::Walk, k as f32 / 100.0))
        .collect();
    let model = BodyModel::new(Subject::default(), 5);
    let take = || (0..FRAMES).map(|k| &poses[k % poses.len()]);

    let bvh = || {
        let mut w = BvhWriter::new(Sink::default(), BvhSkeleton::new(&model, true), 0.01).unwrap();
        for pose in take() {
            w.write_pose(pose).unwrap();
        }
        w.finish().unwrap();
        w.into_inner().end
    };
    let c3d = || {
        let mut w = C3dWriter::new(Sink::default(), Joint::ALL.to_vec(), 100.0).unwrap();
        for pose in take() {
            w.write_pose(pose).unwrap();
        }
        w.finish().unwrap();
        w.into_inner().end
    };
    let gpo = || {
        let mut w = GpoWriter::new(Sink::default(), GpoLayout::full_suit(), Delimiter::Space);
        for (k, pose) in take().enumerate() {
            w.write_pose(pose, k as f64 * 10.0).unwrap();
        }
        w.into_inner().end
    };

    let mut group = c.benchmark_group("one-hour take, 360,000 frames");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    for (name, write) in [
        ("BVH", &bvh as &dyn Fn() -> u64),
        ("C3D", &c3d),
        ("GPO text", &gpo),
    ] {
        group.throughput(Throughput::Bytes(write()));
        group.bench_function(name, |b| b.iter(write));
    }
    group.finish();
}

criterion_group!(benches, hour);
criterion_main!(benches);
