//! Serial throughput over the simulated suit's pseudo-terminals: one poll and its
//! decoded 81-byte frame per iteration, through the same reader code as live capture.
//! A real tape at 115200 baud (10 bits a byte) answers at most 115200 / 810 ≈ 142
//! frames a second; the pty itself must not be what limits us.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use shapewrap::reader::{ReaderConfig, ReaderEvent, SuitReader};
use shapewrap::sim::{Motion, SimConfig, SimSuit};
use shapewrap::BodyPart;
use std::time::Duration;

fn suit(parts: Vec<BodyPart>, pace: Option<u32>, tag: &str) -> (SimSuit, SuitReader) {
    let sim = SimSuit::start(SimConfig {
        parts,
        pace_baud: pace,
        motion: Motion::Walk,
        link_dir: Some(
            std::env::temp_dir().join(format!("bench-serial-{tag}-{}", std::process::id())),
        ),
        ..SimConfig::default()
    })
    .unwrap();
    let ports = sim.port_configs();
    let reader = SuitReader::start(
        ports,
        ReaderConfig {
            poll_hz: 0.0,
            ..ReaderConfig::default()
        },
    );
    (sim, reader)
}

/// Waits for `n` frames from the readers.
fn frames(reader: &SuitReader, n: u64) {
    let mut got = 0;
    while got < n {
        if let ReaderEvent::Frame(_) = reader
            .events()
            .recv_timeout(Duration::from_secs(5))
            .unwrap()
        {
            got += 1;
        }
    }
}

fn throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("serial over pty");
    group.throughput(Throughput::Elements(1));
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));

    let (_sim, reader) = suit(vec![BodyPart::LeftArm], None, "one");
    group.bench_function("one tape, unpaced: frames", |b| {
        b.iter(|| frames(&reader, 1))
    });
    drop(reader);

    let (_sim, reader) = suit(vec![BodyPart::LeftArm], Some(115_200), "paced");
    group.bench_function("one tape, paced at 115200 baud: frames", |b| {
        b.iter(|| frames(&reader, 1))
    });
    drop(reader);

    let (_sim, reader) = suit(BodyPart::ALL.to_vec(), None, "suit");
    group.throughput(Throughput::Elements(8));
    group.bench_function("eight tapes at once, unpaced: frames", |b| {
        b.iter(|| frames(&reader, 8))
    });
    group.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
