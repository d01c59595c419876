//! Damaged `.rsd` files: 1,000 random byte flips and truncations. Never a panic; the
//! error names the file and the record; every intact record before the damage reads
//! back as written; the take still opens and plays what is intact.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use shapewrap::protocol::TapeFrame;
use shapewrap::sim::{Motion, SimPerformer};
use shapewrap::{BodyPart, Subject};
use takes::take::{create_take, rsd_path, TakeMeta};
use takes::{RsdError, RsdHeader, RsdReader, RsdWriter, Take, TakePlayer};

const RECORDS: u32 = 200;
const HEADER_LEN: usize = 64;

#[test]
fn a_thousand_damaged_files() {
    let dir = std::env::temp_dir().join(format!("rsd-corruption-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let performer = SimPerformer::new(Subject::default(), 3);
    let part = BodyPart::RightLeg;
    let calibration = performer.calibration(part).clone();
    let meta = TakeMeta {
        name: "damaged".into(),
        started_unix_ns: 1_765_000_000_000_000_000,
        rate_hz: 100.0,
        interval: None,
        subject: Subject::default(),
        homing: Vec::new(),
    };
    create_take(&dir, &meta, &[&calibration]).unwrap();
    let path = rsd_path(&dir, part);

    // a clean file of a walk, as recorded
    let frames: Vec<TapeFrame> = (0..RECORDS)
        .map(|k| {
            let counts = performer.all_counts(Motion::Walk, k as f32 / 100.0);
            TapeFrame::new(calibration.serial, &counts[part.index()])
        })
        .collect();
    let header = RsdHeader {
        part,
        serial: calibration.serial,
        sensors: frames[0].sensor_count() as u16,
        rate_hz: 100.0,
        started_unix_ns: meta.started_unix_ns,
    };
    let mut writer = RsdWriter::create(&path, header).unwrap();
    for (k, frame) in frames.iter().enumerate() {
        writer
            .append(k as u32, k as u64 * 10_000_000, frame)
            .unwrap();
    }
    drop(writer);
    let clean = std::fs::read(&path).unwrap();
    let record_len = header.record_len();

    let mut rng = SmallRng::seed_from_u64(11);
    let (mut refused, mut damaged_records) = (0, 0);
    for trial in 0..1000 {
        let mut bytes = clean.clone();
        // the first damaged byte: everything before it must survive
        let mut first_damage = bytes.len();
        if trial % 3 != 1 {
            for _ in 0..rng.random_range(1..=8) {
                let at = rng.random_range(0..bytes.len());
                bytes[at] ^= rng.random_range(1..=255u8);
                first_damage = first_damage.min(at);
            }
        }
        if trial % 3 != 0 {
            let keep = rng.random_range(0..bytes.len());
            bytes.truncate(keep);
            first_damage = first_damage.min(keep);
        }
        std::fs::write(&path, &bytes).unwrap();

        let mut reader = match RsdReader::open(&path) {
            Ok(reader) => reader,
            Err(e) => {
                // only a damaged header refuses the whole file
                assert!(first_damage < HEADER_LEN, "trial {trial}: {e}");
                assert_eq!(e.path(), path, "{e}");
                refused += 1;
                continue;
            }
        };
        let intact_before = (first_damage.saturating_sub(HEADER_LEN) / record_len) as u64;
        for index in 0..reader.len() {
            match reader.read(index) {
                Ok(record) => {
                    assert_eq!(u64::from(record.index), index);
                    if index < intact_before {
                        assert_eq!(record.frame, frames[index as usize], "trial {trial}");
                    }
                }
                Err(e) => {
                    assert!(index >= intact_before, "trial {trial}: record {index}: {e}");
                    match &e {
                        RsdError::Record {
                            path: file,
                            index: named,
                            ..
                        } => assert_eq!((file, *named), (&path, index), "{e}"),
                        other => panic!("trial {trial}: {other}"),
                    }
                    damaged_records += 1;
                }
            }
        }
        // the take opens and plays whatever is intact
        let mut player = TakePlayer::new(Take::open(&dir).unwrap());
        let mut shown = 0;
        while player.has_next() {
            shown += player.next_frame().len();
        }
        assert!(shown as u64 >= intact_before, "trial {trial}");
    }
    println!("{refused} files refused (header damaged), {damaged_records} damaged records named");
    assert!(refused > 0 && damaged_records > 100);
    let _ = std::fs::remove_dir_all(&dir);
}
