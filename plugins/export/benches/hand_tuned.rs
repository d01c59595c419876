//! The hand-written number formatting ([`export::text`]) and `atan2` ([`export::angles`])
//! against what the standard library gives, on the values an hour-long export writes
//! (about 60 million numbers and as many angles): the reason they are kept by hand.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use export::angles::atan2_4;
use export::text::{TextLine, DEGREES, MM};
use export::Delimiter;
use glam::Vec4;
use std::hint::black_box;
use std::io::Write;

/// Millimetres and degrees of the sizes a pose has, spread over their ranges.
fn values() -> Vec<f64> {
    (0..4096)
        .map(|k| {
            let t = k as f64 * 0.618_033_988_7;
            (t.fract() - 0.5) * if k % 2 == 0 { 3_600.0 } else { 360.0 }
        })
        .collect()
}

fn numbers(c: &mut Criterion) {
    let values = values();
    let mut group = c.benchmark_group("a line of 4,096 numbers");
    group.throughput(Throughput::Elements(values.len() as u64));
    let mut line = TextLine::new(Delimiter::Space);
    group.bench_function("text::TextLine (by hand)", |b| {
        b.iter(|| {
            line.clear();
            for (k, &v) in values.iter().enumerate() {
                if k % 2 == 0 {
                    line.push::<MM>(v)
                } else {
                    line.push::<DEGREES>(v)
                }
            }
            black_box(line.finish().len())
        })
    });
    let mut out = Vec::with_capacity(64 * 1024);
    group.bench_function("write!(\"{:.N}\") (std)", |b| {
        b.iter(|| {
            out.clear();
            for (k, &v) in values.iter().enumerate() {
                let _ = if k % 2 == 0 {
                    write!(out, " {v:.3}")
                } else {
                    write!(out, " {v:.4}")
                };
            }
            out.push(b'\n');
            black_box(out.len())
        })
    });
    group.finish();
}

fn angles(c: &mut Criterion) {
    let points: Vec<(Vec4, Vec4)> = (0..1024)
        .map(|k| {
            let a = k as f32 * 0.7;
            let y = Vec4::new(a.sin(), (a + 1.0).sin(), (a + 2.0).sin(), (a + 3.0).sin());
            let x = Vec4::new(a.cos(), (a + 1.5).cos(), (a + 2.5).cos(), (a + 3.5).cos());
            (y, x)
        })
        .collect();
    let mut group = c.benchmark_group("4,096 atan2");
    group.throughput(Throughput::Elements(4 * points.len() as u64));
    group.bench_function("angles::atan2_4 (by hand, four lanes)", |b| {
        b.iter(|| {
            let mut sum = Vec4::ZERO;
            for &(y, x) in &points {
                sum += atan2_4(black_box(y), black_box(x));
            }
            black_box(sum)
        })
    });
    group.bench_function("f32::atan2 (libm), four calls", |b| {
        b.iter(|| {
            let mut sum = Vec4::ZERO;
            for &(y, x) in &points {
                let (y, x) = (black_box(y), black_box(x));
                sum += Vec4::new(
                    y.x.atan2(x.x),
                    y.y.atan2(x.y),
                    y.z.atan2(x.z),
                    y.w.atan2(x.w),
                );
            }
            black_box(sum)
        })
    });
    group.finish();
}

criterion_group!(benches, numbers, angles);
criterion_main!(benches);
