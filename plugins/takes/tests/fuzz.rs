//! Property-based fuzzing of the takes' parsers of outside input: `.rsd` headers and
//! records, a take folder (`take.toml`, its `.rsd` files and tape calibration files) and
//! the remote trigger's XML packets (and its `ADDR/PREFIX` source filter). Arbitrary
//! bytes, and valid inputs mutated: bytes flipped, set, cut and spliced, and fields out
//! of range with their checksums made right again, so that the fuzz reaches past the
//! first check. Each must never panic, never hang, and take memory in proportion to what
//! it holds, not to what a file declares.
//!
//! Long runs: `FUZZ_CASES=1000000 cargo test --release -p shapestudio-takes --test fuzz -- --ignored --nocapture`.

#[path = "../../shapewrap/tests/fuzz/support.rs"]
mod support;

use proptest::collection::vec;
use proptest::prelude::*;
use shapewrap::body::regions_needed;
use shapewrap::vendor::suit::{calibration_file_name, settings_file_name};
use shapewrap::{BodyPart, Subject};
use std::path::Path;
use support::{
    bound, bounded, fuzz, long_cases, mutate, mutate_text, mutations, scratch, Mutation,
};
use takes::remote::{parse_packet, take_folder_name, AllowedSources, RemoteCapture};
use takes::take::{rsd_path, HomingCounts, META_FILE};
use takes::{RsdError, RsdReader, Take, TakeMeta};

// ---- `.rsd` files, written here from the format's table (rsd/mod.rs) ----

/// CRC-32 (IEEE), as the format's header and records carry.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[derive(Clone, Debug)]
struct Header {
    version: u16,
    header_len: u16,
    /// `None`: the right one for the sensors.
    record_len: Option<u16>,
    serial: u16,
    sensors: u16,
    part: u8,
    rate_hz: f64,
    started_unix_ns: u64,
}

impl Header {
    fn record_len(&self) -> usize {
        28 + 2 * self.sensors as usize
    }

    fn encode(&self) -> Vec<u8> {
        let mut h = vec![0u8; 64];
        h[0..8].copy_from_slice(b"SWRSD\r\n\x1a");
        h[8..10].copy_from_slice(&self.version.to_le_bytes());
        h[10..12].copy_from_slice(&self.header_len.to_le_bytes());
        let record_len = self.record_len.unwrap_or(self.record_len() as u16);
        h[12..14].copy_from_slice(&record_len.to_le_bytes());
        h[14..16].copy_from_slice(&self.serial.to_le_bytes());
        h[16..18].copy_from_slice(&self.sensors.to_le_bytes());
        h[18] = self.part;
        h[20..28].copy_from_slice(&self.rate_hz.to_le_bytes());
        h[28..36].copy_from_slice(&self.started_unix_ns.to_le_bytes());
        let crc = crc32(&h[..60]);
        h[60..64].copy_from_slice(&crc.to_le_bytes());
        h
    }
}

#[derive(Clone, Debug)]
struct Record {
    /// Added to the record's own number (0: right).
    misnumber: u32,
    /// Its tick before the one before it.
    tick_back: bool,
    tick: u32,
    host_ns: u64,
    timer: u32,
    counter: u16,
    flags: u8,
    spare: u8,
    counts: Vec<u16>,
}

impl Record {
    fn encode(&self, index: u32, sensors: usize, out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&index.wrapping_add(self.misnumber).to_le_bytes());
        out.extend_from_slice(&self.tick.to_le_bytes());
        out.extend_from_slice(&self.host_ns.to_le_bytes());
        out.extend_from_slice(&self.timer.to_le_bytes());
        out.extend_from_slice(&self.counter.to_le_bytes());
        out.extend_from_slice(&[self.flags, self.spare]);
        for i in 0..sensors {
            let count = self.counts.get(i % self.counts.len().max(1)).copied();
            out.extend_from_slice(&count.unwrap_or(0).to_le_bytes());
        }
        let crc = crc32(&out[start..]);
        out.extend_from_slice(&crc.to_le_bytes());
    }
}

/// A header, mostly right; at times one field out of range (its checksum still right).
fn header() -> impl Strategy<Value = Header> {
    let good = (
        any::<u16>(),
        1..=6u16,
        0..8u8,
        prop_oneof![Just(100.0f64), 1.0..=1000.0f64],
        any::<u64>(),
    );
    let spoil = prop_oneof![
        8 => Just(0u8),
        1 => 1..=7u8,
    ];
    let bad_value = any::<u64>();
    (good, spoil, bad_value).prop_map(|((serial, groups, part, rate, started), spoil, bad)| {
        let mut h = Header {
            version: 1,
            header_len: 64,
            record_len: None,
            serial,
            sensors: 8 * groups,
            part,
            rate_hz: rate,
            started_unix_ns: started,
        };
        match spoil {
            1 => h.version = bad as u16,
            2 => h.header_len = bad as u16,
            3 => h.record_len = Some(bad as u16),
            4 => h.sensors = [0, 7, 56, 64, 65535, bad as u16][bad as usize % 6],
            5 => h.part = 8 + (bad as u8 % 248),
            6 => {
                h.rate_hz = [
                    f64::NAN,
                    f64::INFINITY,
                    -1.0,
                    0.0,
                    1e300,
                    f64::from_bits(bad),
                ][bad as usize % 6]
            }
            7 => h.started_unix_ns = u64::MAX - bad % 1000,
            _ => {}
        }
        h
    })
}

fn record() -> impl Strategy<Value = Record> {
    let spoil = prop_oneof![8 => Just(0u8), 1 => 1..=5u8];
    (
        (
            any::<u32>(),
            any::<u64>(),
            0..=0xFF_FFFFu32,
            any::<u16>(),
            0..16u8,
        ),
        vec(any::<u16>(), 1..8),
        spoil,
        any::<u32>(),
    )
        .prop_map(
            |((tick, host_ns, timer, counter, flags), counts, spoil, bad)| {
                let mut r = Record {
                    misnumber: 0,
                    tick_back: false,
                    tick: tick % 1000,
                    host_ns: host_ns % 10_000_000_000,
                    timer,
                    counter,
                    flags,
                    spare: 0,
                    counts,
                };
                match spoil {
                    1 => r.misnumber = bad.max(1),
                    2 => r.flags = 16 | bad as u8,
                    3 => r.spare = (bad as u8).max(1),
                    4 => r.host_ns = u64::MAX - u64::from(bad),
                    5 => r.tick_back = true,
                    _ => {}
                }
                r
            },
        )
}

#[derive(Clone, Debug)]
struct RsdFile {
    header: Header,
    records: Vec<Record>,
    /// Bytes of zeros after the records (a file of garbage), in KiB.
    zeros_kib: usize,
    mutations: Vec<Mutation>,
}

impl RsdFile {
    fn bytes(&self) -> Vec<u8> {
        let mut bytes = self.header.encode();
        let sensors = (self.header.sensors as usize).min(48);
        // ticks in order, as a recorder writes them
        let mut records = self.records.clone();
        let mut tick = 0;
        for r in &mut records {
            tick += r.tick % 4;
            r.tick = if r.tick_back { tick / 2 } else { tick };
        }
        for (i, r) in records.iter().enumerate() {
            r.encode(i as u32, sensors, &mut bytes);
        }
        bytes.resize(bytes.len() + 1024 * self.zeros_kib, 0);
        mutate(&mut bytes, &self.mutations);
        bytes
    }

    fn untouched(&self) -> bool {
        let h = &self.header;
        h.version == 1
            && h.header_len == 64
            && h.record_len.is_none()
            && h.part < 8
            && matches!(h.sensors, 8 | 16 | 24 | 32 | 40 | 48)
            && h.started_unix_ns < 1 << 63
            && self.mutations.is_empty()
            && self.zeros_kib == 0
    }

    /// No record has a field spoiled.
    fn records_untouched(&self) -> bool {
        self.records.iter().all(|r| {
            r.misnumber == 0 && !r.tick_back && r.flags < 16 && r.spare == 0 && r.host_ns < 1 << 62
        })
    }

    /// Records spoiled so that they are damaged on their own (a wrong number, unknown
    /// flags, a spare byte set).
    fn records_damaged(&self) -> u64 {
        let damaged = self
            .records
            .iter()
            .filter(|r| r.misnumber != 0 || r.flags >= 16 || r.spare != 0);
        damaged.count() as u64
    }
}

fn rsd_file() -> impl Strategy<Value = RsdFile> {
    (
        header(),
        vec(record(), 0..24),
        // up to 256 KiB of zeros: some 6,000 damaged records, whose errors, all kept,
        // would pass the scan's flat bound below
        prop_oneof![19 => Just(0usize), 1 => 1..=256usize],
        mutations(4),
    )
        .prop_map(|(header, records, zeros_kib, mutations)| RsdFile {
            header,
            records,
            zeros_kib,
            mutations,
        })
}

/// Opens, reads every record (in order, and a few by number out of order and past the
/// end), scans; checks what a reader promises: its counts add up to the file's size,
/// each record is intact or a clear error, and the scan's memory does not grow with the
/// damage (the first few hundred errors are kept, the rest counted).
fn check_rsd(path: &Path, bytes: &[u8]) -> Option<u64> {
    std::fs::write(path, bytes).expect("writing the input");
    // flat: the read-ahead (256 records) and the first damaged records' errors, however
    // long the file
    bounded(bytes, bound(0, 0, 256 << 10), || {
        let mut reader = RsdReader::open(path).ok()?;
        let record_len = reader.header().record_len() as u64;
        assert_eq!(
            64 + reader.len() * record_len + reader.trailing_bytes(),
            bytes.len() as u64
        );
        assert!(reader.trailing_bytes() < record_len);
        let records = reader.len();
        for index in [records / 2, 0, records.saturating_sub(1)] {
            if index < records {
                if let Ok(record) = reader.read(index) {
                    assert_eq!(u64::from(record.index), index);
                    assert_eq!(record.frame.serial, reader.header().serial);
                }
            }
        }
        for past in [records, records + 1, u64::MAX] {
            assert!(matches!(
                reader.read(past),
                Err(RsdError::OutOfRange { .. })
            ));
        }
        let scan = reader.scan();
        assert_eq!(scan.intact + scan.damaged.count(), records);
        assert!(scan.damaged.kept().len() <= takes::rsd::KEPT_ERRORS);
        assert_eq!(scan.trailing_bytes, reader.trailing_bytes());
        Some(scan.intact)
    })
}

fn rsd_arbitrary(cases: u32) {
    let dir = scratch("rsd-bytes");
    let path = dir.join("back.rsd");
    fuzz(
        ".rsd file, arbitrary bytes after a right magic or none",
        cases,
        (any::<bool>(), vec(any::<u8>(), 0..2048)),
        |(magic, tail)| {
            let mut bytes = if magic {
                b"SWRSD\r\n\x1a".to_vec()
            } else {
                Vec::new()
            };
            bytes.extend_from_slice(&tail);
            check_rsd(&path, &bytes).is_some()
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn rsd_structured(cases: u32) {
    let dir = scratch("rsd-files");
    let path = dir.join("back.rsd");
    fuzz(
        ".rsd file, headers and records in and out of range, mutated",
        cases,
        rsd_file(),
        |file| {
            let bytes = file.bytes();
            let intact = check_rsd(&path, &bytes);
            if file.untouched() {
                // a file as a recorder writes it opens, and every record reads back
                let intact = intact.expect("a file as written opens");
                if file.records_untouched() {
                    assert_eq!(intact, file.records.len() as u64);
                } else {
                    let damaged = file.records_damaged();
                    let records = file.records.len() as u64;
                    assert!(intact + damaged <= records, "a damaged record passes");
                }
            }
            intact.is_some()
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzz_rsd() {
    rsd_arbitrary(support::SHORT_CASES);
    rsd_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_rsd_long() {
    rsd_arbitrary(long_cases());
    rsd_structured(long_cases());
}

// ---- take folders: take.toml, the tapes' .rsd files, their calibration files ----

#[derive(Clone, Debug)]
struct TakeFolder {
    meta: TakeMeta,
    /// Lines spliced into take.toml as text (what serde would not write).
    spliced: &'static str,
    tapes: Vec<(BodyPart, u16, u16, usize)>,
    take_mutations: Vec<Mutation>,
    calibration_mutations: Vec<Mutation>,
    rsd_mutations: Vec<Mutation>,
}

fn take_folder() -> impl Strategy<Value = TakeFolder> {
    let rate = prop_oneof![
        6 => Just(100.0f64),
        2 => 1.0..=1000.0f64,
        1 => prop_oneof![
            Just(0.0),
            Just(-100.0),
            Just(1e-300),
            Just(1000.5),
            Just(f64::INFINITY),
            Just(f64::NAN)
        ],
    ];
    let interval = prop_oneof![
        6 => 1..=64u32,
        1 => prop_oneof![Just(0u32), Just(65), Just(4_294_967_295), any::<u32>()],
    ];
    let tape = (
        0..8usize,
        any::<u16>(),
        0..=6u16,
        prop_oneof![4 => Just(0usize), 1 => 0..30usize],
    );
    let spliced = prop_oneof![
        8 => Just(""),
        1 => Just("interval = 4294967295\n"),
        1 => Just("rate_hz = nan\n"),
        1 => Just("rate_hz = inf\n"),
        1 => Just("[[homing]]\npart = \"tail\"\ncounts = [1, 2]\n"),
        1 => Just("[subject]\nshin = -4.0\n"),
        1 => Just("started_unix_ns = -1\n"),
    ];
    (
        (any::<u64>(), rate, interval, vec(tape, 1..3), any::<bool>()),
        spliced,
        (mutations(2), mutations(2), mutations(2)),
        0..4u8,
    )
        .prop_map(
            |((started, rate, interval, tapes, homed), spliced, muts, which)| {
                let tapes: Vec<(BodyPart, u16, u16, usize)> = tapes
                    .into_iter()
                    .map(|(p, serial, groups, regions)| {
                        let part = BodyPart::ALL[p];
                        let needed = regions_needed(part);
                        // the tape's sensors: enough for its layout unless spoiled
                        let sensors = if groups == 0 {
                            (2 * needed as u16).div_ceil(8) * 8
                        } else {
                            8 * groups
                        };
                        let regions = if regions == 0 { needed } else { regions };
                        (part, serial, sensors.min(48), regions)
                    })
                    .collect();
                let homing = if homed {
                    tapes
                        .iter()
                        .map(|(part, _, sensors, _)| HomingCounts {
                            part: part.name().into(),
                            counts: vec![32_000; *sensors as usize],
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                let (a, b, c) = muts;
                // mutations in one file at a time, so that the others' checks are reached
                let none = Vec::new;
                TakeFolder {
                    meta: TakeMeta {
                        name: "walk-01".into(),
                        started_unix_ns: started,
                        rate_hz: rate,
                        interval: Some(interval),
                        subject: Subject::default(),
                        homing,
                    },
                    spliced,
                    tapes,
                    take_mutations: if which == 1 { a } else { none() },
                    calibration_mutations: if which == 2 { b } else { none() },
                    rsd_mutations: if which == 3 { c } else { none() },
                }
            },
        )
}

/// A tape's vendor files for `regions` paired regions (`2·regions` sensors, played back
/// so that any count is a tape's): the `.mst` and calibration file texts.
fn tape_files(serial: u16, regions: usize) -> (String, String) {
    let each = |value: &str| format!(" {value}").repeat(regions);
    let settings = format!(
        "[settings]\ncalibration file {}\nserial number {serial}\ninterp interval 5\n\
         num regions {regions}\nbend only 0\nlength (mm) {}\nnumber of sensors {}\n\
         baud rate 0\nregion length{}\n",
        calibration_file_name(serial),
        40 * regions,
        2 * regions,
        each("40.000000"),
    );
    let mut calibration = format!("[calibration]\nflat{}\n", " 32768".repeat(2 * regions));
    for (field, value) in [
        ("bend top", "0.000100"),
        ("bend bottom", "0.000000"),
        ("twist top", "0.000000"),
        ("twist bottom", "0.000100"),
    ] {
        for quadrant in ["nn", "np", "pn", "pp"] {
            calibration += &format!("{field} {quadrant}{}\n", each(value));
        }
    }
    for field in [
        "y bend up top",
        "y bend down top",
        "y bend up bottom",
        "y bend down bottom",
    ] {
        calibration += &format!("{field}{}\n", each("0"));
    }
    for field in ["hibend_up", "hibend_down"] {
        calibration += &format!("{field}{}\n", each("1.000000"));
    }
    (settings, calibration)
}

fn write_take(dir: &Path, take: &TakeFolder) -> usize {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let text = format!(
        "{}{}",
        take.spliced,
        toml::to_string(&take.meta).unwrap_or_default()
    );
    let text = mutate_text(&text, &take.take_mutations);
    let mut written = text.len();
    std::fs::write(dir.join(META_FILE), text).unwrap();
    for (part, serial, sensors, regions) in &take.tapes {
        let (settings, calibration) = tape_files(*serial, *regions);
        let text = mutate_text(&calibration, &take.calibration_mutations);
        written += text.len() + settings.len();
        std::fs::write(dir.join(settings_file_name(*serial)), settings).unwrap();
        std::fs::write(dir.join(calibration_file_name(*serial)), text).unwrap();
        let file = RsdFile {
            header: Header {
                version: 1,
                header_len: 64,
                record_len: None,
                serial: *serial,
                sensors: *sensors,
                part: part.index() as u8,
                rate_hz: take.meta.rate_hz,
                started_unix_ns: take.meta.started_unix_ns,
            },
            records: (0..3)
                .map(|k| Record {
                    misnumber: 0,
                    tick_back: false,
                    tick: k,
                    host_ns: u64::from(k) * 10_000_000,
                    timer: 0,
                    counter: 0,
                    flags: 0,
                    spare: 0,
                    counts: vec![32_000],
                })
                .collect(),
            zeros_kib: 0,
            mutations: take.rsd_mutations.clone(),
        };
        let bytes = file.bytes();
        written += bytes.len();
        std::fs::write(rsd_path(dir, *part), bytes).unwrap();
    }
    written
}

/// Opens the folder; checks what an open take promises: every field within what the
/// command line allows (poll rate 1–1000 Hz, interval 1–64), each tape file holding its
/// own tape at the take's rate, with a calibration of that tape that covers its layout,
/// and homing counts of each tape's own size.
fn check_take(dir: &Path, written: usize) -> bool {
    let Ok(take) = bounded(&[], bound(written, 64, 512 << 10), || Take::open(dir)) else {
        return false;
    };
    let meta = &take.meta;
    assert!(
        (1.0..=1000.0).contains(&meta.rate_hz),
        "rate {}",
        meta.rate_hz
    );
    assert!(
        meta.interval.is_none_or(|i| (1..=64).contains(&i)),
        "interval {:?}",
        meta.interval
    );
    assert_eq!(take.tapes.len(), take.calibrations.len());
    assert!(!take.tapes.is_empty());
    for (tape, calibration) in take.tapes.iter().zip(&take.calibrations) {
        let header = tape.header();
        assert_eq!(rsd_path(dir, header.part), tape.path());
        assert_eq!(header.rate_hz, meta.rate_hz);
        assert_eq!(calibration.serial, header.serial);
        // its files give the tape a layout, whose regions the calibration covers
        let layout = shapewrap::body::fit_calibration(
            header.part,
            calibration,
            &meta.subject,
            meta.interval,
        )
        .expect("an opened take's tapes fit");
        assert!(calibration.region_count() >= layout.regions_used());
        if let Some(counts) = take.homing_counts(header.part) {
            assert_eq!(counts.len(), header.sensors as usize);
        }
    }
    true
}

fn take_structured(cases: u32) {
    let dir = scratch("take");
    let folder = dir.join("walk-01");
    fuzz(
        "take folder (take.toml, tape and calibration files), in and out of range, mutated",
        cases,
        take_folder(),
        |take| {
            let written = write_take(&folder, &take);
            check_take(&folder, written)
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn take_toml_arbitrary(cases: u32) {
    let dir = scratch("take-toml");
    let folder = dir.join("t");
    let good = TakeFolder {
        meta: TakeMeta {
            name: "t".into(),
            started_unix_ns: 0,
            rate_hz: 100.0,
            interval: None,
            subject: Subject::default(),
            homing: Vec::new(),
        },
        spliced: "",
        tapes: vec![(BodyPart::Back, 5001, 32, regions_needed(BodyPart::Back))],
        take_mutations: Vec::new(),
        calibration_mutations: Vec::new(),
        rsd_mutations: Vec::new(),
    };
    write_take(&folder, &good);
    assert!(check_take(&folder, 4096), "the valid take opens");
    fuzz(
        "take.toml, arbitrary text",
        cases,
        prop_oneof![any::<String>(), support::toml_like()],
        |text| {
            std::fs::write(folder.join(META_FILE), &text).unwrap();
            check_take(&folder, text.len() + 4096)
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzz_take_folder() {
    take_toml_arbitrary(support::SHORT_CASES);
    take_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_take_folder_long() {
    take_toml_arbitrary(long_cases());
    take_structured(long_cases());
}

// ---- the remote trigger's packets ----

#[derive(Clone, Debug)]
struct Packet {
    root: &'static str,
    fields: Vec<(&'static str, String, char)>,
    bom: bool,
    declaration: bool,
    spaces: String,
}

impl Packet {
    fn text(&self) -> String {
        let mut text = String::new();
        if self.bom {
            text.push('\u{feff}');
        }
        if self.declaration {
            text.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
        }
        text.push_str(&self.spaces);
        text.push_str(&format!("<{}>", self.root));
        for (tag, value, quote) in &self.fields {
            let escaped = value
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;")
                .replace('\'', "&apos;");
            text.push_str(&format!(
                "<{tag}{}VALUE={quote}{escaped}{quote}/>",
                self.spaces.clone() + " "
            ));
        }
        text.push_str(&format!("</{}>", self.root));
        text.push_str(&self.spaces);
        text
    }

    /// What parsing it must give, for a packet as made (unmutated): its fields' values
    /// as XML reads an attribute (a tab, newline or carriage return is a space, and
    /// `\r\n` one space); none if a value holds a character that XML does not allow.
    fn expected(&self) -> Option<(RemoteCapture, Option<u64>)> {
        if !self.fields.iter().all(|f| f.1.chars().all(is_xml_char)) {
            return None;
        }
        let field = |name: &str| {
            self.fields
                .iter()
                .find(|f| f.0 == name)
                .map(|f| f.1.replace("\r\n", " ").replace(['\t', '\n', '\r'], " "))
        };
        let id = match field("PacketID") {
            Some(id) => Some(id.trim().parse::<u64>().ok()?),
            None => None,
        };
        let name = field("Name")?;
        let event = match self.root {
            "CaptureStart" => {
                let delay = match field("Delay") {
                    Some(ms) => ms.trim().parse::<u64>().ok()?,
                    None => 0,
                };
                RemoteCapture::Start {
                    name,
                    database_path: field("DatabasePath").unwrap_or_default(),
                    delay: std::time::Duration::from_millis(delay.min(60_000)),
                }
            }
            "CaptureStop" => RemoteCapture::Stop { name },
            _ => return None,
        };
        Some((event, id))
    }
}

/// XML 1.0's `Char`: what a document may hold.
fn is_xml_char(c: char) -> bool {
    matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{d7ff}' | '\u{e000}'..='\u{fffd}' | '\u{10000}'..)
}

fn packet() -> impl Strategy<Value = Packet> {
    let value = prop_oneof![
        "[A-Za-z0-9_ -]{0,16}",
        "[0-9]{1,22}",
        any::<String>(),
        Just("../../etc".to_string()),
        Just(".hidden".to_string()),
        Just("a/b\\c".to_string()),
        Just("<&>\"'".to_string()),
    ];
    let tag = prop_oneof![
        Just("Name"),
        Just("DatabasePath"),
        Just("Delay"),
        Just("PacketID"),
        Just("Other")
    ];
    let quote = prop_oneof![Just('"'), Just('\'')];
    (
        prop_oneof![4 => Just("CaptureStart"), 4 => Just("CaptureStop"), 1 => Just("CaptureAbort")],
        (
            proptest::option::weighted(0.9, ("[A-Za-z0-9_ .-]{0,16}", quote.clone())),
            vec((tag, value, quote), 0..5),
        ),
        any::<(bool, bool)>(),
        "[ \t\r\n]{0,2}",
    )
        .prop_map(
            |(root, (name, mut fields), (bom, declaration), spaces)| Packet {
                root,
                fields: {
                    // most packets name their take
                    if let Some((name, quote)) = name {
                        fields.insert(0, ("Name", name, quote));
                    }
                    fields
                },
                bom,
                declaration,
                spaces,
            },
        )
}

/// Parses; checks what an accepted packet promises: a delay of at most a minute, a name
/// and path taken from the packet (never longer than it), and a folder name from it
/// that cannot leave the takes folder.
fn check_packet(bytes: &[u8]) -> Option<(RemoteCapture, Option<u64>)> {
    let parsed = bounded(bytes, bound(bytes.len(), 16, 16 << 10), || {
        parse_packet(bytes)
    });
    let (event, id) = parsed.ok()?;
    let name = match &event {
        RemoteCapture::Start {
            name,
            database_path,
            delay,
        } => {
            assert!(delay.as_millis() <= 60_000);
            assert!(database_path.len() <= bytes.len());
            name
        }
        RemoteCapture::Stop { name } => name,
    };
    assert!(name.len() <= bytes.len());
    if let Some(folder) = take_folder_name(name) {
        assert!(!folder.is_empty() && !folder.starts_with('.'));
        assert!(!folder.contains(['/', '\\', '\0']), "{folder:?}");
        assert_eq!(Path::new(folder).components().count(), 1, "{folder:?}");
    }
    Some((event, id))
}

fn remote_arbitrary(cases: u32) {
    fuzz(
        "remote trigger packet, arbitrary bytes",
        cases,
        prop_oneof![
            vec(any::<u8>(), 0..512),
            "<[A-Za-z]{0,14}>[<>/=\"' A-Za-z0-9]{0,80}</[A-Za-z]{0,14}>"
                .prop_map(String::into_bytes),
        ],
        |bytes| check_packet(&bytes).is_some(),
    );
}

fn remote_structured(cases: u32) {
    fuzz(
        "remote trigger packet, valid packets mutated",
        cases,
        (packet(), mutations(3)),
        |(packet, mutations)| {
            let text = packet.text();
            let mut bytes = text.clone().into_bytes();
            mutate(&mut bytes, &mutations);
            let parsed = check_packet(&bytes);
            if mutations.is_empty() {
                // a packet as an optical system sends it parses to what it says
                let expected = packet.expected();
                // a field given twice: the first counts, in both
                let doubled = packet
                    .fields
                    .iter()
                    .enumerate()
                    .any(|(i, f)| packet.fields[..i].iter().any(|g| g.0 == f.0));
                if !doubled {
                    assert_eq!(parsed, expected, "{text:?}");
                }
            }
            parsed.is_some()
        },
    );
}

#[test]
fn fuzz_remote_packet() {
    remote_arbitrary(support::SHORT_CASES);
    remote_structured(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_remote_packet_long() {
    remote_arbitrary(long_cases());
    remote_structured(long_cases());
}

// ---- the remote trigger's source filter (`--remote-trigger-from ADDR[/PREFIX]`) ----

fn check_sources(text: &str) -> bool {
    let Ok(allowed) = bounded(text.as_bytes(), bound(text.len(), 16, 4096), || {
        text.parse::<AllowedSources>()
    }) else {
        return false;
    };
    // what it prints reads back as itself, and it answers for any address
    let again: AllowedSources = allowed.to_string().parse().expect("its own text");
    assert_eq!(again, allowed);
    for ip in ["127.0.0.1", "10.1.2.3", "::1", "::ffff:10.1.2.3", "fe80::1"] {
        let _ = allowed.contains(ip.parse().unwrap());
    }
    true
}

fn sources(cases: u32) {
    fuzz(
        "remote trigger sources ADDR[/PREFIX]",
        cases,
        prop_oneof![
            any::<String>(),
            "[0-9]{1,3}\\.[0-9]{1,3}\\.[0-9]{1,3}\\.[0-9]{1,3}(/[0-9]{1,4})?",
            "[0-9a-f:]{0,20}(/[0-9]{1,4})?",
            "[0-9./: -]{0,24}",
        ],
        |text| check_sources(&text),
    );
}

#[test]
fn fuzz_remote_sources() {
    sources(support::SHORT_CASES);
}

#[test]
#[ignore = "long fuzz run: FUZZ_CASES inputs (default 10^6), in release"]
fn fuzz_remote_sources_long() {
    sources(long_cases());
}
