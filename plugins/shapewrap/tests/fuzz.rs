//! Property-based fuzzing of the parsers of outside input in this crate: the serial frame
//! decoder, tape calibration files and subject files. Arbitrary bytes, and valid inputs
//! mutated (bytes flipped, set, deleted, inserted, repeated, cut short; fields out of
//! range) so that the fuzz reaches past the first check. Each must never panic, never
//! hang, and allocate in proportion to what it read.
//!
//! Long runs: `FUZZ_CASES=1000000 cargo test --release -p shapewrap --test fuzz -- --ignored --nocapture`.

#[path = "fuzz/support.rs"]
mod support;

use proptest::collection::vec;
use proptest::prelude::*;
// the former calibration format: read only to be converted, but outside input still
use shapewrap::calibration::former::{FormerCalibration as TapeCalibration, RegionCalibration};
use shapewrap::protocol::{FrameDecoder, TapeFrame, MAX_FRAME_LEN};
use shapewrap::Subject;
use std::path::Path;
use support::{bound, bounded, fuzz, long_cases, mutate, mutate_text, mutations};

// ---- the serial frame decoder ----

/// A frame as a tape could send it.
fn frame() -> impl Strategy<Value = TapeFrame> {
    let serial = prop_oneof![0..=4096u16, 4097..=u16::MAX, Just(1000u16), Just(5001u16)];
    (
        serial,
        1..=6usize,
        vec(any::<u16>(), 48),
        any::<(bool, bool, bool)>(),
        any::<u16>(),
        0..=0xFF_FFFFu32,
    )
        .prop_map(|(serial, groups, counts, (s0, s1, t), counter, timer)| {
            let mut frame = TapeFrame::new(serial, &counts[..8 * groups]);
            frame.inputs.switch0 = s0;
            frame.inputs.switch1 = s1;
            frame.inputs.trigger = t;
            if frame.counter.is_some() {
                frame.counter = Some(counter);
                frame.timer = Some(timer);
            }
            frame
        })
}

/// Frames of one tape (as a port carries), or of several (after a reconnect).
fn frames() -> impl Strategy<Value = Vec<TapeFrame>> {
    prop_oneof![
        (frame(), vec(frame(), 1..16)).prop_map(|(first, rest)| {
            // the same tape: its serial and groups on every frame
            let groups = first.led_groups() as usize;
            rest.into_iter()
                .map(|f| {
                    let mut same =
                        TapeFrame::new(first.serial, &f.counts().repeat(6)[..8 * groups]);
                    same.inputs = f.inputs;
                    same.counter = first.counter.and(f.counter.or(Some(7)));
                    same.timer = first.timer.and(f.timer.or(Some(9)));
                    same
                })
                .collect()
        }),
        vec(frame(), 0..8),
    ]
}

/// How the bytes arrive: read sizes, and whether the decoder knows its tape beforehand.
#[derive(Clone, Debug)]
struct Arrival {
    reads: Vec<usize>,
    expecting: Option<(u16, u8)>,
}

fn arrival() -> impl Strategy<Value = Arrival> {
    (
        vec(1usize..400, 1..16),
        prop_oneof![3 => Just(None), 1 => (any::<u16>(), 1..=6u8).prop_map(Some)],
    )
        .prop_map(|(reads, expecting)| Arrival { reads, expecting })
}

/// Feeds `bytes` in reads, taking every frame out after each; checks what a decoder
/// promises whatever the bytes: every frame it gives is a whole, checked frame that is in
/// the stream, in order; it holds less than one frame back; its work is bounded (each
/// call returns, and it cannot give more frames than the bytes hold).
fn decode(bytes: &[u8], arrival: &Arrival) -> Vec<TapeFrame> {
    let mut decoder = match arrival.expecting {
        Some((serial, groups)) => FrameDecoder::expecting(serial, groups),
        None => FrameDecoder::new(),
    };
    let mut out = Vec::new();
    let mut at = 0;
    let mut reads = arrival.reads.iter().cycle();
    while at < bytes.len() {
        let n = (*reads.next().unwrap()).min(bytes.len() - at);
        decoder.push(&bytes[at..at + n]);
        at += n;
        while let Some(frame) = decoder.next_frame() {
            out.push(frame);
            // the shortest frame is 20 bytes
            assert!(
                out.len() <= bytes.len() / 20,
                "more frames than the bytes hold"
            );
        }
        assert!(
            decoder.pending() < MAX_FRAME_LEN,
            "{} bytes held back",
            decoder.pending()
        );
    }
    assert_eq!(decoder.stats().frames, out.len() as u64);
    let mut cursor = 0;
    for frame in &out {
        let wire = frame.encode();
        // the extended frames' 8 filler bytes are not read, so not compared; nor are
        // the header's bits 3 and 7, which mean nothing (a frame re-encodes without them)
        let filler = if frame.counter.is_some() { 8..16 } else { 0..0 };
        let same = |window: &[u8]| {
            window
                .iter()
                .zip(&wire)
                .enumerate()
                .all(|(i, (a, b))| filler.contains(&i) || a == b || (i == 0 && a & !0x88 == *b))
        };
        let found = (cursor..=bytes.len().saturating_sub(wire.len()))
            .find(|&p| p + wire.len() <= bytes.len() && same(&bytes[p..p + wire.len()]));
        let p =
            found.unwrap_or_else(|| panic!("{frame:?} is not in the stream after byte {cursor}"));
        cursor = p + wire.len();
    }
    out
}

fn decoder_arbitrary(cases: u32) {
    fuzz(
        "frame decoder, arbitrary bytes",
        cases,
        (vec(any::<u8>(), 0..4096), arrival()),
        |(bytes, arrival)| {
            !bounded(&bytes, bound(bytes.len(), 8, 64 << 10), || {
                decode(&bytes, &arrival)
            })
            .is_empty()
        },
    );
}

fn decoder_structured(cases: u32) {
    fuzz(
        "frame decoder, valid frames mutated",
        cases,
        (frames(), mutations(8), arrival()),
        |(frames, mutations, arrival)| {
            let mut bytes = Vec::new();
            for frame in &frames {
                frame.encode_into(&mut bytes);
            }
            mutate(&mut bytes, &mutations);
            let decoded = bounded(&bytes, bound(bytes.len(), 8, 64 << 10), || {
                decode(&bytes, &arrival)
            });
            // untouched frames of one tape all come through (a decoder told another
            // tape, or a stream mixing tapes, may rightly refuse some)
            let one_tape = frames
                .windows(2)
                .all(|w| (w[0].serial, w[0].led_groups()) == (w[1].serial, w[1].led_groups()));
            let expected = frames.first().map(|f| (f.serial, f.led_groups()));
            if mutations.is_empty()
                && one_tape
                && (arrival.expecting.is_none() || arrival.expecting == expected)
            {
                assert_eq!(decoded, frames);
            }
            !decoded.is_empty()
        },
    );
}

#[test]
fn fuzz_frame_decoder() {
    decoder_arbitrary(support::SHORT_CASES);
    decoder_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_frame_decoder_long() {
    decoder_arbitrary(long_cases());
    decoder_structured(long_cases());
}

// ---- tape calibration files ----

/// A value out of range, or not a number at all.
fn bad_number() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(-1.0),
        Just(-0.001),
        Just(65535.5),
        Just(f32::MAX),
        any::<f32>(),
    ]
}

/// One field of a calibration spoiled: which (offsets, coefficients, region count,
/// offset count), where, and to what.
#[derive(Clone, Debug)]
enum Spoil {
    Offset(usize, f32),
    Coefficient(usize, f32),
    Regions(usize),
    OffsetCount(usize),
}

fn calibration() -> impl Strategy<Value = TapeCalibration> {
    let spoil = prop_oneof![
        (any::<usize>(), bad_number()).prop_map(|(i, v)| Spoil::Offset(i, v)),
        (any::<usize>(), bad_number()).prop_map(|(i, v)| Spoil::Coefficient(i, v)),
        prop_oneof![Just(0usize), Just(25), Just(26), Just(1000)].prop_map(Spoil::Regions),
        (0..60usize).prop_map(Spoil::OffsetCount),
    ];
    (
        any::<u16>(),
        any::<bool>(),
        1..=24usize,
        vec(0.0f32..=65535.0, 2 * 24),
        vec(-0.01f32..0.01, 16 * 24),
        prop_oneof![2 => Just(None), 1 => spoil.prop_map(Some)],
    )
        .prop_map(
            |(serial, bend_only, regions, offsets, coefficients, spoil)| {
                let mut regions = regions;
                let mut offsets_len = 2 * regions;
                match spoil {
                    Some(Spoil::Regions(n)) => regions = n,
                    Some(Spoil::OffsetCount(n)) => offsets_len = n,
                    _ => {}
                }
                let coefficient = |i: usize| coefficients[i % coefficients.len()];
                let region = |r: usize| {
                    let c = |q: usize| -> [f32; 4] {
                        std::array::from_fn(|k| coefficient(16 * r + 4 * q + k))
                    };
                    RegionCalibration {
                        bend_up_twist_pos: c(0),
                        bend_up_twist_neg: c(1),
                        bend_down_twist_pos: c(2),
                        bend_down_twist_neg: c(3),
                    }
                };
                let mut calibration = TapeCalibration {
                    serial,
                    bend_only,
                    flat_offsets: (0..offsets_len)
                        .map(|i| offsets[i % offsets.len()])
                        .collect(),
                    regions: (0..regions).map(region).collect(),
                };
                match spoil {
                    Some(Spoil::Offset(i, v)) if offsets_len > 0 => {
                        calibration.flat_offsets[i % offsets_len] = v
                    }
                    Some(Spoil::Coefficient(i, v)) if regions > 0 => {
                        let region = &mut calibration.regions[i % regions];
                        region.bend_down_twist_neg[i % 4] = v;
                    }
                    _ => {}
                }
                calibration
            },
        )
}

/// A calibration file written by hand or by us: TOML serialises what we made (some of it
/// out of range on purpose), `toml` cannot write NaN the way a hand might, so a few
/// lines are spliced in as text too.
fn calibration_text() -> impl Strategy<Value = String> {
    let spliced = prop_oneof![
        8 => Just(""),
        1 => Just("flat_offsets = [nan, inf]\n"),
        1 => Just("serial = 70000\n"),
        1 => Just("serial = -1\n"),
        1 => Just("[[regions]]\nbend_up_twist_pos = [1, 2, 3]\n"),
        1 => Just("bend_only = \"yes\"\n"),
        1 => Just("regions = []\n"),
        1 => Just("unknown = 1\n"),
    ];
    (calibration(), spliced, any::<bool>()).prop_map(|(c, spliced, first)| {
        let text = toml::to_string(&c).unwrap_or_default();
        if first {
            format!("{spliced}{text}")
        } else {
            format!("{text}{spliced}")
        }
    })
}

/// Parses, and checks what a calibration that loads promises: the file's checks hold, the
/// angles of any counts of its size can be taken, and it survives a round trip.
fn check_calibration(text: &str) -> bool {
    let path = Path::new("tape-5001.toml");
    let parsed = bounded(text.as_bytes(), bound(text.len(), 64, 64 << 10), || {
        TapeCalibration::from_toml(text, path)
    });
    let Ok(calibration) = parsed else {
        return false;
    };
    let regions = calibration.region_count();
    assert!((1..=24).contains(&regions), "{regions} regions");
    assert_eq!(calibration.flat_offsets.len(), 2 * regions);
    assert!(calibration
        .flat_offsets
        .iter()
        .all(|o| (0.0..=65535.0).contains(o)));
    let counts: Vec<u16> = (0..2 * regions)
        .map(|i| (i * 2_654_435_761 % 65_536) as u16)
        .collect();
    let angles = calibration.angles(&counts).expect("counts of its own size");
    assert_eq!(angles.len(), regions);
    assert!(calibration.angles(&counts[..2 * regions - 1]).is_err());
    let again = TapeCalibration::from_toml(&calibration.to_toml(), path).expect("round trip");
    assert_eq!(again, calibration);
    true
}

fn calibration_arbitrary(cases: u32) {
    fuzz(
        "calibration file, arbitrary text",
        cases,
        prop_oneof![any::<String>(), support::toml_like()],
        |text| check_calibration(&text),
    );
}

fn calibration_structured(cases: u32) {
    fuzz(
        "calibration file, valid and out-of-range files mutated",
        cases,
        (calibration_text(), mutations(4)),
        |(text, mutations)| check_calibration(&mutate_text(&text, &mutations)),
    );
}

#[test]
fn fuzz_calibration_file() {
    calibration_arbitrary(support::SHORT_CASES);
    calibration_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_calibration_file_long() {
    calibration_arbitrary(long_cases());
    calibration_structured(long_cases());
}

// ---- subject files ----

const LENGTHS: [&str; 15] = [
    "hip_width",
    "shoulder_width",
    "lumbar",
    "thoracic",
    "neck",
    "head",
    "upper_arm",
    "forearm",
    "hand",
    "finger",
    "thigh",
    "shin",
    "foot",
    "toe",
    "ankle_height",
];

/// A subject file naming some fields, each with a value of the right kind or not.
fn subject_text() -> impl Strategy<Value = String> {
    let value = prop_oneof![
        4 => (1.0f32..2999.0).prop_map(|v| format!("{v:?}")),
        1 => any::<f32>().prop_map(|v| format!("{v:?}")),
        1 => prop_oneof![
            Just("nan".to_string()),
            Just("-inf".to_string()),
            Just("0".to_string()),
            Just("3000.0".to_string()),
            Just("1e39".to_string()),
            Just("\"tall\"".to_string()),
            Just("[1, 2]".to_string()),
            Just("-0.0".to_string())
        ],
    ];
    let line = (0..LENGTHS.len() + 4, value).prop_map(|(field, value)| match field {
        f if f < LENGTHS.len() => format!("{} = {value}\n", LENGTHS[f]),
        f if f == LENGTHS.len() => format!("name = {value}\n"),
        f if f == LENGTHS.len() + 1 => "name = \"Ana\"\n".to_string(),
        f if f == LENGTHS.len() + 2 => format!(
            "[hand_geometry]\nbones = [[{value}, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1]]\n"
        ),
        _ => format!("[hand_geometry]\nsplay_degrees = [{value}, 0, 0, 0]\n"),
    });
    prop_oneof![
        vec(line, 0..8).prop_map(|lines| lines.concat()),
        Just(toml::to_string(&Subject::default()).unwrap()),
    ]
}

fn check_subject(text: &str) -> bool {
    let path = Path::new("ana.toml");
    let parsed = bounded(text.as_bytes(), bound(text.len(), 64, 64 << 10), || {
        Subject::from_toml(text, path)
    });
    let Ok(subject) = parsed else {
        return false;
    };
    let lengths = [
        subject.hip_width,
        subject.shoulder_width,
        subject.lumbar,
        subject.thoracic,
        subject.neck,
        subject.head,
        subject.upper_arm,
        subject.forearm,
        subject.hand,
        subject.finger,
        subject.thigh,
        subject.shin,
        subject.foot,
        subject.toe,
        subject.ankle_height,
    ];
    let bones = subject.hand_geometry.bones.iter().flatten().copied();
    for length in lengths.into_iter().chain(bones) {
        assert!(
            length.is_finite() && length > 0.0 && length < 3000.0,
            "{length}"
        );
    }
    let text = toml::to_string(&subject).expect("a subject serialises");
    let again = Subject::from_toml(&text, path).expect("round trip");
    // NaN is not equal to itself: compare the files
    assert_eq!(toml::to_string(&again).unwrap(), text);
    true
}

fn subject_arbitrary(cases: u32) {
    fuzz(
        "subject file, arbitrary text",
        cases,
        prop_oneof![any::<String>(), support::toml_like()],
        |text| check_subject(&text),
    );
}

fn subject_structured(cases: u32) {
    fuzz(
        "subject file, fields in and out of range, mutated",
        cases,
        (subject_text(), mutations(3)),
        |(text, mutations)| check_subject(&mutate_text(&text, &mutations)),
    );
}

#[test]
fn fuzz_subject_file() {
    subject_arbitrary(support::SHORT_CASES);
    subject_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_subject_file_long() {
    subject_arbitrary(long_cases());
    subject_structured(long_cases());
}

/// The bound is a real check: an input that makes a parser allocate much more than its
/// size fails its case.
#[test]
fn the_memory_bound_fails_a_parser_that_allocates_what_the_input_declares() {
    let declared = u32::from_le_bytes([0, 0, 16, 0]) as usize; // 1 MiB
    let caught = std::panic::catch_unwind(|| {
        bounded(&[0, 0, 16, 0], bound(4, 64, 64 << 10), || {
            vec![0u8; declared].len()
        })
    });
    assert!(caught.is_err());
    assert_eq!(
        bounded(&[1], bound(1, 64, 64 << 10), || vec![0u8; 1000].len()),
        1000
    );
}
