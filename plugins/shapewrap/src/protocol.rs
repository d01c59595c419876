//! The ShapeTape serial protocols (`VENDOR.md` §4). Which one a tape speaks is its
//! [`Protocol`], from the `baud rate` of its settings file.
//!
//! **115200 baud** (the "new protocol"): the host sends [`POLL`], the tape answers with
//! one frame. Multi-byte integers are big-endian.
//!
//! | bytes | meaning |
//! | --- | --- |
//! | 1 | header: bits 0–2 LED groups (8 sensors each), bit 4 switch 0, bit 5 trigger, bit 6 switch 1 |
//! | 2 | serial number |
//! | 2 + 3 + 8 | frame counter, tape timer (u24), filler — only when serial > 4096 |
//! | 16 × groups | 8 channels per LED group, u16 each |
//! | 1 | checksum: sum mod 256 of the sensor bytes only |
//!
//! Bits 3 and 7 of the header mean nothing to the vendor's serial reader, which ignores
//! them, so a frame with either set is read like any other (a tape that sets them works
//! with the vendor's software, so it must work here). What tells garbage from a header is
//! still a group count of 1 to 6, then the checksum, and once the decoder has locked on to
//! a tape its serial number and group count.
//!
//! **57600 baud** (the older tapes, [`old`]): no header, serial number, counter or
//! checksum; one poll byte per LED group, 16 bytes back each.

pub mod old;

use crate::vendor::tape_settings::{BaudRate, TapeSettings};
pub use old::OldTape;

/// The byte the host sends to ask a 115200-baud tape for one frame.
pub const POLL: u8 = 0x20;
/// At most 6 LED groups (48 sensors, 24 regions) on one tape.
pub const MAX_LED_GROUPS: usize = 6;
/// Sensor channels per LED group.
pub const CHANNELS_PER_GROUP: usize = 8;
/// Most sensors a frame can carry.
pub const MAX_SENSORS: usize = MAX_LED_GROUPS * CHANNELS_PER_GROUP;
/// Serial numbers above this carry the counter, timer and filler fields.
pub const EXTENDED_SERIAL_THRESHOLD: u16 = 4096;
/// The longest frame: header, serial, extended fields, 6 groups, checksum.
pub const MAX_FRAME_LEN: usize = 1 + 2 + EXTENDED_LEN + 2 * MAX_SENSORS + 1;

const EXTENDED_LEN: usize = 2 + 3 + 8;
const HEADER_GROUPS_MASK: u8 = 0b0000_0111;
const HEADER_SWITCH0: u8 = 1 << 4;
const HEADER_TRIGGER: u8 = 1 << 5;
const HEADER_SWITCH1: u8 = 1 << 6;

/// How a tape talks on its serial line, and what the host must know beforehand to read it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Protocol {
    /// 115200 baud, a [`POLL`] per frame; each frame names its tape (serial number, LED
    /// groups) and carries a checksum (§4.1).
    #[default]
    New115200,
    /// 57600 baud, a poll per LED group and bare counts (§4.2): nothing in the frames says
    /// which tape sent them, so its serial number and sensor count come from its settings.
    Old57600(OldTape),
}

impl Protocol {
    /// The protocol the tape settings name (`baud rate`, and for the old protocol
    /// `number of sensors` and `serial number`).
    pub fn for_tape(settings: &TapeSettings) -> Result<Protocol, ProtocolError> {
        match settings.baud {
            BaudRate::New115200 => Ok(Protocol::New115200),
            BaudRate::Old57600 => Ok(Protocol::Old57600(OldTape::new(
                settings.sensors,
                settings.serial,
            )?)),
            BaudRate::Playback => Err(ProtocolError::Playback),
        }
    }

    /// The `baud rate` this protocol runs at.
    pub fn baud_rate(self) -> BaudRate {
        match self {
            Protocol::New115200 => BaudRate::New115200,
            Protocol::Old57600(_) => BaudRate::Old57600,
        }
    }

    /// The line's speed, bits per second.
    pub fn baud(self) -> u32 {
        self.baud_rate().setting().unsigned_abs()
    }
}

/// Why a tape's settings do not give a protocol its port can be read with.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    #[error(
        "a 57600-baud tape sends whole LED groups of 8 sensors, 8 to 48, \
         not {sensors} sensors"
    )]
    OldTapeSensors { sensors: usize },
    #[error(
        "baud rate 0: the tape's counts are played back from a raw data file, not read from a port"
    )]
    Playback,
}

/// The real inputs wired to the tape electronics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Inputs {
    pub switch0: bool,
    pub switch1: bool,
    /// The external trigger input.
    pub trigger: bool,
}

/// One decoded tape frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TapeFrame {
    pub serial: u16,
    pub inputs: Inputs,
    /// Frame counter and tape timer (u24), only sent by tapes with serial > 4096.
    pub counter: Option<u16>,
    pub timer: Option<u32>,
    led_groups: u8,
    counts: [u16; MAX_SENSORS],
}

impl TapeFrame {
    /// A frame for `serial` carrying `counts` (a multiple of 8 sensors, at most 48).
    /// Tapes with an extended serial get a counter and timer of zero until set.
    pub fn new(serial: u16, counts: &[u16]) -> Self {
        assert!(
            !counts.is_empty()
                && counts.len() <= MAX_SENSORS
                && counts.len().is_multiple_of(CHANNELS_PER_GROUP),
            "a tape carries 8 to 48 sensors in groups of 8, not {}",
            counts.len()
        );
        let mut all = [0; MAX_SENSORS];
        all[..counts.len()].copy_from_slice(counts);
        let extended = serial > EXTENDED_SERIAL_THRESHOLD;
        TapeFrame {
            serial,
            inputs: Inputs::default(),
            counter: extended.then_some(0),
            timer: extended.then_some(0),
            led_groups: (counts.len() / CHANNELS_PER_GROUP) as u8,
            counts: all,
        }
    }

    /// The raw sensor counts, two per region (top, bottom).
    pub fn counts(&self) -> &[u16] {
        &self.counts[..self.sensor_count()]
    }

    pub fn counts_mut(&mut self) -> &mut [u16] {
        let n = self.sensor_count();
        &mut self.counts[..n]
    }

    pub fn sensor_count(&self) -> usize {
        self.led_groups as usize * CHANNELS_PER_GROUP
    }

    pub fn led_groups(&self) -> u8 {
        self.led_groups
    }

    /// The frame's length on the wire.
    pub fn encoded_len(&self) -> usize {
        frame_len(self.serial, self.led_groups)
    }

    /// Appends the frame's bytes, exactly as a tape sends them.
    pub fn encode_into(&self, out: &mut Vec<u8>) {
        let mut header = self.led_groups & HEADER_GROUPS_MASK;
        if self.inputs.switch0 {
            header |= HEADER_SWITCH0;
        }
        if self.inputs.trigger {
            header |= HEADER_TRIGGER;
        }
        if self.inputs.switch1 {
            header |= HEADER_SWITCH1;
        }
        out.push(header);
        out.extend_from_slice(&self.serial.to_be_bytes());
        if self.serial > EXTENDED_SERIAL_THRESHOLD {
            out.extend_from_slice(&self.counter.unwrap_or(0).to_be_bytes());
            let timer = self.timer.unwrap_or(0) & 0x00FF_FFFF;
            out.extend_from_slice(&timer.to_be_bytes()[1..]);
            out.extend_from_slice(&[0; 8]);
        }
        let start = out.len();
        for count in self.counts() {
            out.extend_from_slice(&count.to_be_bytes());
        }
        let checksum = checksum(&out[start..]);
        out.push(checksum);
    }

    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.encoded_len());
        self.encode_into(&mut out);
        out
    }
}

/// The wire length of a frame from a tape with this serial number and LED group count.
pub fn frame_len(serial: u16, led_groups: u8) -> usize {
    let extended = if serial > EXTENDED_SERIAL_THRESHOLD {
        EXTENDED_LEN
    } else {
        0
    };
    1 + 2 + extended + 2 * CHANNELS_PER_GROUP * led_groups as usize + 1
}

fn checksum(sensor_bytes: &[u8]) -> u8 {
    sensor_bytes.iter().fold(0u8, |sum, b| sum.wrapping_add(*b))
}

/// The LED group count of a header byte, if it can start a frame. Bits 3 and 7 are not
/// looked at, as the vendor's reader does not look at them.
fn valid_header(byte: u8) -> Option<u8> {
    let groups = byte & HEADER_GROUPS_MASK;
    (groups >= 1 && groups as usize <= MAX_LED_GROUPS).then_some(groups)
}

/// What a decoder threw away, for the tape status.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Frames delivered.
    pub frames: u64,
    /// Frames of the decoder's tape rejected: a bad checksum, or cut short by the next
    /// frame (before a first good frame says which tape it reads, a bad candidate counts
    /// as skipped bytes only); at 57600 baud, an answer cut short or with bytes left over.
    pub dropped_frames: u64,
    /// Bytes skipped while looking for the start of a frame (at 57600 baud: the bytes of
    /// the dropped frames, and bytes nobody asked for).
    pub skipped_bytes: u64,
    /// Of the dropped frames, the 57600-baud ones whose answer stopped short of its 16
    /// bytes before the response timeout.
    pub cut_short: u64,
}

/// A streaming decoder: feed it whatever the port returned, take whole frames out.
///
/// It resynchronises after garbage, short reads and bad checksums by sliding one byte
/// at a time, so a damaged frame costs only itself. Once it has seen a good frame it
/// locks on to that tape's serial number and LED group count (after two agreeing
/// frames, so one lucky run of garbage cannot capture it), and garbage then has to match
/// three bytes and a checksum to pass for a frame. A lock that finds no frame in
/// [`UNLOCK_AFTER_BYTES`] is released: the port may now carry another tape.
#[derive(Debug, Default)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    start: usize,
    lock: Option<(u16, u8)>,
    candidate: Option<(u16, u8)>,
    skipped_since_frame: usize,
    stats: DecodeStats,
}

/// Bytes without a frame after which a locked decoder lets go of its tape.
pub const UNLOCK_AFTER_BYTES: usize = 8 * MAX_FRAME_LEN;

impl FrameDecoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// A decoder that only accepts frames of a known tape.
    pub fn expecting(serial: u16, led_groups: u8) -> Self {
        FrameDecoder {
            lock: Some((serial, led_groups)),
            ..Self::default()
        }
    }

    pub fn stats(&self) -> DecodeStats {
        self.stats
    }

    /// The tape this decoder has locked on to, if any.
    pub fn locked_to(&self) -> Option<(u16, u8)> {
        self.lock
    }

    /// Bytes held waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Forget buffered bytes and the lock (after a reconnect the tape may be another).
    pub fn reset(&mut self) {
        self.buf.clear();
        self.start = 0;
        self.lock = None;
        self.candidate = None;
        self.skipped_since_frame = 0;
    }

    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && self.start * 2 >= self.buf.len() {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// The next whole, checked frame, or `None` until more bytes arrive.
    pub fn next_frame(&mut self) -> Option<TapeFrame> {
        loop {
            let window = &self.buf[self.start..];
            let &first = window.first()?;
            let Some(groups) = valid_header(first) else {
                self.skip();
                continue;
            };
            if window.len() < 3 {
                return None;
            }
            let serial = u16::from_be_bytes([window[1], window[2]]);
            if self.lock.is_some_and(|lock| lock != (serial, groups)) {
                self.skip();
                continue;
            }
            let len = frame_len(serial, groups);
            if window.len() < len {
                // A locked decoder knows what a frame looks like well enough to look past
                // an unfinished candidate (a frame cut off by a reset) to a whole one.
                if self.lock.is_some() {
                    if let Some(offset) = self.whole_frame_after_start() {
                        self.stats.dropped_frames += self.locked_headers_in(offset) as u64;
                        self.stats.skipped_bytes += offset as u64;
                        self.start += offset;
                        continue;
                    }
                }
                return None;
            }
            let sensors_start = len - 1 - 2 * CHANNELS_PER_GROUP * groups as usize;
            let sensor_bytes = &window[sensors_start..len - 1];
            if checksum(sensor_bytes) != window[len - 1] {
                // a damaged frame of the tape it knows; before it knows one, a bad
                // candidate is no more a frame than any other garbage
                if self.knows((serial, groups)) {
                    self.stats.dropped_frames += 1;
                }
                self.skip();
                continue;
            }
            let frame = parse(window, serial, groups, sensors_start);
            self.start += len;
            self.stats.frames += 1;
            self.skipped_since_frame = 0;
            if self.lock.is_none() {
                if self.candidate == Some((serial, groups)) {
                    self.lock = self.candidate;
                } else {
                    self.candidate = Some((serial, groups));
                }
            }
            return Some(frame);
        }
    }

    /// Whether frames of this tape are what this decoder reads: its lock, or before it
    /// locks, the tape of its last good frame.
    fn knows(&self, tape: (u16, u8)) -> bool {
        self.lock.or(self.candidate) == Some(tape)
    }

    /// How many of the next `span` bytes start what looks like a frame of the locked tape.
    fn locked_headers_in(&self, span: usize) -> usize {
        let Some((serial, groups)) = self.lock else {
            return 0;
        };
        let serial_bytes = serial.to_be_bytes();
        self.buf[self.start..]
            .windows(3)
            .take(span)
            .filter(|w| valid_header(w[0]) == Some(groups) && w[1..3] == serial_bytes)
            .count()
    }

    /// The offset of the first whole, checked frame of the locked tape after the start.
    fn whole_frame_after_start(&self) -> Option<usize> {
        let (serial, groups) = self.lock?;
        let len = frame_len(serial, groups);
        let window = &self.buf[self.start..];
        let serial_bytes = serial.to_be_bytes();
        (1..window.len().saturating_sub(len - 1)).find(|&at| {
            let candidate = &window[at..at + len];
            valid_header(candidate[0]) == Some(groups)
                && candidate[1..3] == serial_bytes
                && checksum(&candidate[len - 1 - 2 * CHANNELS_PER_GROUP * groups as usize..len - 1])
                    == candidate[len - 1]
        })
    }

    fn skip(&mut self) {
        self.start += 1;
        self.stats.skipped_bytes += 1;
        self.skipped_since_frame += 1;
        if self.skipped_since_frame > UNLOCK_AFTER_BYTES {
            self.lock = None;
            self.candidate = None;
        }
    }
}

fn parse(bytes: &[u8], serial: u16, groups: u8, sensors_start: usize) -> TapeFrame {
    let header = bytes[0];
    let (counter, timer) = if serial > EXTENDED_SERIAL_THRESHOLD {
        (
            Some(u16::from_be_bytes([bytes[3], bytes[4]])),
            Some(u32::from_be_bytes([0, bytes[5], bytes[6], bytes[7]])),
        )
    } else {
        (None, None)
    };
    let mut counts = [0u16; MAX_SENSORS];
    let n = groups as usize * CHANNELS_PER_GROUP;
    for (i, count) in counts[..n].iter_mut().enumerate() {
        let at = sensors_start + 2 * i;
        *count = u16::from_be_bytes([bytes[at], bytes[at + 1]]);
    }
    TapeFrame {
        serial,
        inputs: Inputs {
            switch0: header & HEADER_SWITCH0 != 0,
            switch1: header & HEADER_SWITCH1 != 0,
            trigger: header & HEADER_TRIGGER != 0,
        },
        counter,
        timer,
        led_groups: groups,
        counts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A short-serial frame with one LED group, built by hand from the table.
    fn hand_built_short() -> Vec<u8> {
        let mut bytes = vec![0b0001_0001, 0x03, 0xE8]; // 1 group, switch 0; serial 1000
        let counts: [u16; 8] = [
            0x0102, 0x0304, 0x0506, 0x0708, 0x090A, 0x0B0C, 0x0D0E, 0xFFFF,
        ];
        for c in counts {
            bytes.extend_from_slice(&c.to_be_bytes());
        }
        let sum: u32 = bytes[3..].iter().map(|b| *b as u32).sum();
        bytes.push((sum % 256) as u8);
        bytes
    }

    #[test]
    fn decodes_a_hand_built_short_frame() {
        let bytes = hand_built_short();
        assert_eq!(bytes.len(), 20);
        let mut decoder = FrameDecoder::new();
        decoder.push(&bytes);
        let frame = decoder.next_frame().expect("one frame");
        assert_eq!(frame.serial, 1000);
        assert_eq!(frame.counter, None);
        assert_eq!(frame.timer, None);
        assert!(frame.inputs.switch0 && !frame.inputs.switch1 && !frame.inputs.trigger);
        assert_eq!(frame.counts()[0], 0x0102);
        assert_eq!(frame.counts()[7], 0xFFFF);
        assert_eq!(frame.encode(), bytes, "encoding is the exact inverse");
        assert_eq!(decoder.next_frame(), None);
    }

    #[test]
    fn decodes_a_hand_built_extended_frame() {
        // 4 groups, trigger + switch 1; serial 5001 = 0x1389; counter 0xABCD; timer 0x123456.
        let mut bytes = vec![0b0110_0100, 0x13, 0x89, 0xAB, 0xCD, 0x12, 0x34, 0x56];
        bytes.extend_from_slice(&[0; 8]);
        let mut sum = 0u32;
        for i in 0..32u16 {
            let count = 30_000 + i * 17;
            bytes.extend_from_slice(&count.to_be_bytes());
            sum += (count >> 8) as u32 + (count & 0xFF) as u32;
        }
        bytes.push((sum % 256) as u8);
        assert_eq!(bytes.len(), 81, "the manual's 81-byte frame");
        let mut decoder = FrameDecoder::new();
        decoder.push(&bytes);
        let frame = decoder.next_frame().expect("one frame");
        assert_eq!(frame.serial, 5001);
        assert_eq!(frame.counter, Some(0xABCD));
        assert_eq!(frame.timer, Some(0x12_3456));
        assert!(frame.inputs.trigger && frame.inputs.switch1 && !frame.inputs.switch0);
        assert_eq!(frame.sensor_count(), 32);
        assert_eq!(frame.counts()[31], 30_000 + 31 * 17);
        assert_eq!(frame.encode(), bytes);
    }

    /// The SDK reads only bits 0–2, 4, 5 and 6 of the header (§4.1): a tape that sets
    /// bit 3 or 7 sends frames like any other, and they are read like any other.
    #[test]
    fn header_bits_3_and_7_are_ignored_as_the_vendor_ignores_them() {
        let plain = hand_built_short();
        for extra in [1 << 3, 1 << 7, (1 << 3) | (1 << 7)] {
            let mut marked = plain.clone();
            marked[0] |= extra;
            let mut decoder = FrameDecoder::new();
            decoder.push(&marked);
            decoder.push(&marked);
            decoder.push(&marked);
            for _ in 0..3 {
                let frame = decoder.next_frame().expect("a frame, bits 3 and 7 ignored");
                assert_eq!(frame.serial, 1000);
                assert_eq!(frame.led_groups(), 1);
                assert!(frame.inputs.switch0 && !frame.inputs.switch1);
                assert_eq!(frame.encode(), plain, "the same frame as without them");
            }
            assert_eq!(decoder.stats().skipped_bytes, 0);
            assert_eq!(decoder.locked_to(), Some((1000, 1)));
        }
        // what still tells garbage from a header: no LED groups, or more than six
        for byte in [0x00u8, 0x08, 0x80, 0x88, 0x07, 0x0F, 0x8F, 0xFF] {
            assert_eq!(valid_header(byte), None, "{byte:#04x}");
        }
    }

    #[test]
    fn bad_checksum_is_dropped_and_the_next_frame_survives() {
        let good = hand_built_short();
        let mut bad = good.clone();
        bad[10] ^= 0x40;
        let mut decoder = FrameDecoder::expecting(1000, 1);
        decoder.push(&bad);
        decoder.push(&good);
        let frame = decoder.next_frame().expect("the good frame");
        assert_eq!(frame.encode(), good);
        assert_eq!(decoder.next_frame(), None);
        assert_eq!(decoder.stats().dropped_frames, 1);
        assert_eq!(decoder.stats().frames, 1);
    }

    /// A bad candidate is a dropped frame only once a good frame has said which tape
    /// the decoder reads: before that it is garbage, as the bytes around it.
    #[test]
    fn only_frames_of_a_known_tape_count_as_dropped() {
        // serial 0x0808 and counts of bytes with no LED groups: only the header can
        // start a frame
        let good = TapeFrame::new(0x0808, &[0xF8F0; 8]).encode();
        let mut bad = good.clone();
        bad[10] ^= 0x40;
        // bytes that start no frame (no LED groups), to end every candidate inside it
        let filler = [0xF8u8; MAX_FRAME_LEN];
        let mut decoder = FrameDecoder::new();
        decoder.push(&bad);
        decoder.push(&filler);
        assert_eq!(decoder.next_frame(), None);
        let stats = decoder.stats();
        assert_eq!(
            (stats.frames, stats.dropped_frames),
            (0, 0),
            "no tape known yet"
        );
        assert_eq!(stats.skipped_bytes, (bad.len() + filler.len()) as u64);
        // one good frame says which tape: its damaged frame is a dropped frame
        decoder.push(&good);
        decoder.push(&bad);
        decoder.push(&filler);
        while decoder.next_frame().is_some() {}
        let stats = decoder.stats();
        assert_eq!((stats.frames, stats.dropped_frames), (1, 1));
    }

    #[test]
    fn garbage_before_a_frame_is_skipped() {
        let good = hand_built_short();
        let mut decoder = FrameDecoder::expecting(1000, 1);
        decoder.push(&[0xFF, 0x88, 0x00, 0x12, 0x07]);
        decoder.push(&good);
        assert_eq!(decoder.next_frame().map(|f| f.serial), Some(1000));
        assert!(decoder.stats().skipped_bytes >= 5);
    }

    #[test]
    fn short_reads_wait_for_the_rest() {
        let good = hand_built_short();
        let mut decoder = FrameDecoder::new();
        for chunk in good.chunks(3) {
            assert_eq!(decoder.next_frame(), None);
            decoder.push(chunk);
        }
        assert_eq!(decoder.next_frame().map(|f| f.serial), Some(1000));
        assert_eq!(decoder.stats().skipped_bytes, 0);
    }

    #[test]
    fn a_truncated_frame_costs_only_itself() {
        let good = hand_built_short();
        let mut decoder = FrameDecoder::new();
        decoder.push(&good);
        decoder.push(&good);
        decoder.push(&good[..11]); // the tape was cut off mid-frame
        decoder.push(&good);
        decoder.push(&good);
        let mut n = 0;
        while let Some(frame) = decoder.next_frame() {
            assert_eq!(frame.encode(), good);
            n += 1;
        }
        assert_eq!(n, 4, "locked after two frames, it looks past the cut one");
    }

    #[test]
    fn an_unlocked_decoder_waits_until_a_long_candidate_is_ruled_out() {
        let good = hand_built_short();
        let mut bad = good.clone();
        bad[10] ^= 0x40;
        let mut decoder = FrameDecoder::new();
        decoder.push(&bad);
        decoder.push(&good);
        // Inside the damaged frame, 0x03 0xE8 0x01 reads as a 3-group extended header.
        while decoder.next_frame().is_some() {}
        decoder.push(&good);
        decoder.push(&good);
        decoder.push(&good);
        let mut last = Vec::new();
        while let Some(frame) = decoder.next_frame() {
            last.push(frame.encode());
        }
        assert!(last.len() >= 3);
        assert!(last[last.len() - 3..].iter().all(|f| *f == good));
        assert_eq!(decoder.locked_to(), Some((1000, 1)));
    }

    /// 10 % of the stream is random garbage, in bursts at random places: a frame with
    /// garbage inside is lost, every other frame comes through, in order.
    #[test]
    fn ten_percent_garbage_loses_only_the_damaged_frames() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        let frames: Vec<TapeFrame> = (0..3000u16)
            .map(|i| {
                let counts: Vec<u16> = (0..32).map(|_| rng.random()).collect();
                let mut frame = TapeFrame::new(5001, &counts);
                frame.counter = Some(i);
                frame.timer = Some(i as u32 * 10);
                frame
            })
            .collect();
        let clean: usize = frames.iter().map(|f| f.encoded_len()).sum();
        let garbage_target = clean / 9; // garbage / (clean + garbage) = 10 %
        let mut stream = Vec::new();
        let mut intact = Vec::new();
        let mut garbage = 0;
        let mut headless = 0; // damaged before the serial: nothing left to recognise
        for frame in &frames {
            let bytes = frame.encode();
            let burst = |rng: &mut rand::rngs::SmallRng, out: &mut Vec<u8>| {
                let n = rng.random_range(1..=60);
                out.extend((0..n).map(|_| rng.random::<u8>()));
                n
            };
            let p = garbage_target as f64 / (frames.len() as f64 * 61.0);
            // garbage between frames leaves them intact ...
            if rng.random_bool(p) {
                garbage += burst(&mut rng, &mut stream);
            }
            // ... garbage inside one damages it
            if rng.random_bool(p) {
                let cut = rng.random_range(1..bytes.len());
                headless += usize::from(cut < 3);
                stream.extend_from_slice(&bytes[..cut]);
                garbage += burst(&mut rng, &mut stream);
                stream.extend_from_slice(&bytes[cut..]);
            } else {
                stream.extend_from_slice(&bytes);
                intact.push(*frame);
            }
        }
        let share = garbage as f64 / stream.len() as f64;
        assert!((0.08..0.12).contains(&share), "garbage share {share}");

        let mut decoder = FrameDecoder::new();
        let mut decoded = Vec::new();
        for chunk in stream.chunks(57) {
            decoder.push(chunk);
            while let Some(frame) = decoder.next_frame() {
                decoded.push(frame);
            }
        }
        // An 8-bit checksum passes one damaged frame in 256: those are the only extras.
        let damaged = frames.len() - intact.len();
        let survivors: Vec<TapeFrame> = decoded
            .iter()
            .filter(|f| intact.contains(f))
            .copied()
            .collect();
        assert_eq!(survivors, intact, "every undamaged frame, in order");
        let extras = decoded.len() - survivors.len();
        assert!(
            extras <= damaged / 64,
            "{extras} damaged frames passed of {damaged}"
        );
        let stats = decoder.stats();
        assert_eq!(stats.frames as usize, decoded.len());
        assert!(damaged > 200, "the test damaged frames");
        assert!(
            stats.dropped_frames as usize + extras + headless == damaged,
            "dropped {} extras {extras} damaged {damaged} decoded {} intact {}",
            stats.dropped_frames,
            decoded.len(),
            intact.len()
        );
        assert!(stats.skipped_bytes as usize >= garbage);
    }

    #[test]
    fn random_bytes_never_panic() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
        let mut decoder = FrameDecoder::new();
        for _ in 0..2000 {
            let n = rng.random_range(0..200);
            let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
            decoder.push(&bytes);
            while decoder.next_frame().is_some() {}
        }
        assert!(decoder.pending() < MAX_FRAME_LEN);
    }
}
