//! `.rsd`: our raw take file, one per tape. ShapeRecorder's own `.rsd` is undocumented;
//! this one is documented here and in the README.
//!
//! All numbers little-endian. A 64-byte header:
//!
//! | bytes | field |
//! | --- | --- |
//! | 0–7 | magic `SWRSD\r\n\x1a` (a text-mode copy or a truncation at 8 bytes shows) |
//! | 8–9 | version, 1 |
//! | 10–11 | header length, 64 |
//! | 12–13 | record length: 28 + 2 × sensors |
//! | 14–15 | tape serial |
//! | 16–17 | sensors per frame (8 to 48, a multiple of 8) |
//! | 18 | body part (0 left arm, 1 right arm, 2 left leg, 3 right leg, 4 back, 5 head, 6 left hand, 7 right hand) |
//! | 19 | 0 |
//! | 20–27 | poll rate, Hz (f64) |
//! | 28–35 | when the take started, ns since the Unix epoch |
//! | 36–59 | 0 |
//! | 60–63 | CRC-32 of bytes 0–59 |
//!
//! then fixed-size records, one per frame, appended as they arrive:
//!
//! | bytes | field |
//! | --- | --- |
//! | 0–3 | record number in this file, from 0 |
//! | 4–7 | tick: the pipeline update that took the frame in (frames of one tick were solved together) |
//! | 8–15 | host time stamp: when the host read the frame, ns since the take started |
//! | 16–19 | tape timer (u24; 0 when the tape sends none) |
//! | 20–21 | tape frame counter |
//! | 22 | bits: 0 counter and timer sent, 1 switch 0, 2 switch 1, 3 external trigger |
//! | 23 | 0 |
//! | 24– | counts, u16 per sensor |
//! | last 4 | CRC-32 of the record's other bytes |
//!
//! Each record goes to the file in one `write`, so a killed process loses at most the
//! record being written; a record cut short at the end is reported, not an error.
//!
//! One job a file: `format.rs` encodes and decodes the header and a record, `writer.rs`
//! appends ([`RsdWriter`]), `reader.rs` reads and checks ([`RsdReader`]), `error.rs` says
//! what went wrong ([`RsdError`]). The checksums are `crc32fast`'s CRC-32 (IEEE).

mod error;
mod format;
mod reader;
mod writer;

pub use error::RsdError;
pub use format::{RsdHeader, RsdRecord, HEADER_LEN, MAGIC, VERSION};
pub use reader::{Damage, InOrder, RsdReader, Scan, KEPT_ERRORS};
pub use writer::RsdWriter;

#[cfg(test)]
mod tests {
    use super::*;
    use shapewrap::protocol::TapeFrame;
    use shapewrap::BodyPart;
    use std::fs::OpenOptions;
    use std::io::Write;

    /// The format's checksum is the IEEE CRC-32 (zip's, PNG's): files written before
    /// `crc32fast` read as they did.
    #[test]
    fn the_checksum_is_the_ieee_crc32() {
        assert_eq!(crc32fast::hash(b"123456789"), 0xcbf4_3926);
        assert_eq!(crc32fast::hash(b""), 0);
    }

    fn header() -> RsdHeader {
        RsdHeader {
            part: BodyPart::LeftLeg,
            serial: 5003,
            sensors: 32,
            rate_hz: 100.0,
            started_unix_ns: 1_765_000_000_000_000_000,
        }
    }

    fn frame(k: u16) -> TapeFrame {
        let counts: Vec<u16> = (0..32).map(|i| 1000 + 7 * k + i).collect();
        let mut frame = TapeFrame::new(5003, &counts);
        frame.counter = Some(k);
        frame.timer = Some(0xab_cdef - u32::from(k));
        frame.inputs.trigger = k.is_multiple_of(3);
        frame.inputs.switch1 = k.is_multiple_of(5);
        frame
    }

    #[test]
    fn a_file_without_our_magic_says_what_it_is_not_and_the_vendors_text_points_to_import_raw() {
        let dir = std::env::temp_dir().join(format!("rsd-foreign-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("back.rsd");
        // the vendor's raw-data text: frame, time, 16 counts; short of a header's 64 bytes
        let line: String = (0..16).map(|i| format!(",{}", 2000 + i)).collect();
        for (bytes, vendor_text) in [
            (
                format!("0,0.000{line}\r\n1,0.010{line}\r\n").into_bytes(),
                true,
            ),
            (b"3 0.03 1 2 3 4 5 6 7 8".to_vec(), true),
            (vec![0x50; 100], false),
            (b"1 2 3".to_vec(), false),
        ] {
            std::fs::write(&path, &bytes).unwrap();
            let error = RsdReader::open(&path).err().expect("refused");
            assert!(
                matches!(&error, RsdError::Foreign { vendor_text: v, .. } if *v == vendor_text),
                "{error:?}"
            );
            let text = error.to_string();
            assert!(!text.contains("no .rsd magic at the start,"), "{text}");
            assert_eq!(
                text.contains("shapestudio import-raw"),
                vendor_text,
                "{text}"
            );
        }
        // a file cut short inside our magic is ours, cut short
        std::fs::write(&path, &MAGIC[..5]).unwrap();
        assert!(matches!(
            RsdReader::open(&path),
            Err(RsdError::Header { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn records_read_back_exactly_and_by_number() {
        let dir = std::env::temp_dir().join(format!("rsd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("left-leg.rsd");
        let _ = std::fs::remove_file(&path);
        let mut writer = RsdWriter::create(&path, header()).unwrap();
        for k in 0..600 {
            writer
                .append(u32::from(k) / 2, u64::from(k) * 10_000_000, &frame(k))
                .unwrap();
        }
        assert!(
            RsdWriter::create(&path, header()).is_err(),
            "never overwrites"
        );
        let mut reader = RsdReader::open(&path).unwrap();
        assert_eq!(*reader.header(), header());
        assert_eq!(reader.len(), 600);
        for k in [0u16, 599, 300, 1, 257, 256, 255] {
            let record = reader.read(u64::from(k)).unwrap();
            assert_eq!(record.frame, frame(k));
            assert_eq!(
                (record.index, record.tick, record.host_ns),
                (u32::from(k), u32::from(k) / 2, u64::from(k) * 10_000_000)
            );
        }
        assert!(matches!(reader.read(600), Err(RsdError::OutOfRange { .. })));
        let scan = reader.scan();
        assert_eq!(
            (scan.intact, scan.damaged.count(), scan.trailing_bytes),
            (600, 0, 0)
        );

        // appending drops a record cut short and numbers on
        let mut file = OpenOptions::new().append(true).open(&path).unwrap();
        file.write_all(&[1, 2, 3]).unwrap();
        assert_eq!(RsdReader::open(&path).unwrap().trailing_bytes(), 3);
        let mut writer = RsdWriter::append_to(&path).unwrap();
        writer.append(300, 6_000_000_000, &frame(600)).unwrap();
        let mut reader = RsdReader::open(&path).unwrap();
        assert_eq!((reader.len(), reader.trailing_bytes()), (601, 0));
        assert_eq!(reader.read(600).unwrap().frame, frame(600));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_frame_of_another_tape_is_refused() {
        let dir = std::env::temp_dir().join(format!("rsd-wrong-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("left-leg.rsd");
        let _ = std::fs::remove_file(&path);
        let mut writer = RsdWriter::create(&path, header()).unwrap();
        let other = TapeFrame::new(5004, &[0; 32]);
        let error = writer.append(0, 0, &other).unwrap_err();
        assert!(
            matches!(&error, RsdError::WrongTape {
                path: named,
                serial: 5004,
                sensors: 32,
                file_serial: 5003,
                file_sensors: 32,
            } if *named == path),
            "{error}"
        );
        assert_eq!(
            error.to_string(),
            format!(
                "{}: tape 5004 with 32 sensors cannot go in a file of tape 5003 with 32",
                path.display()
            )
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
