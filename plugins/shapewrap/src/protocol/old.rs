//! The 57600-baud protocol of the older tapes (`VENDOR.md` §4.2): no header, serial
//! number, counter or checksum. A frame is one 16-byte block per LED group, 8 channels of
//! u16 each, big-endian (channel index = 8·group + i, as at 115200 baud), and the host
//! asks for each block with its own poll byte ([`poll_byte`]) before reading it.
//!
//! With nothing in the bytes to say where a frame starts or which tape sent it, the
//! reader knows both beforehand: where a frame starts is its first poll, and the tape is
//! the [`OldTape`] its settings describe. The only faults it can see are an answer that
//! stops short of its 16 bytes and bytes that nobody asked for; a damaged byte passes
//! unseen, as it does in the vendor's reader.

use super::{ProtocolError, TapeFrame, CHANNELS_PER_GROUP, MAX_LED_GROUPS, POLL};

/// The bytes of one LED group's block.
pub const BLOCK_LEN: usize = 2 * CHANNELS_PER_GROUP;

/// The byte the host sends before reading LED group `group` (0-based) of a frame: what
/// the vendor's reader actually sends, `0x21, 0x23, 0x23, 0x27, 0x27, 0x27` for groups
/// 0 to 5. It means to send 0x20 plus the group's number (1-based), but ORs each number
/// into a running value instead of adding it to 0x20 (`serial.cpp:readBuffer`), so the
/// bytes accumulate bits. These are the bytes the old tapes were driven with, so they are
/// the ones sent here. Groups past the sixth do not exist.
pub const fn poll_byte(group: usize) -> u8 {
    assert!(group < MAX_LED_GROUPS, "a tape has at most six LED groups");
    let mut byte = POLL;
    let mut number = 1;
    while number <= group + 1 {
        byte |= number as u8;
        number += 1;
    }
    byte
}

/// A 57600-baud tape, as its settings describe it (its frames cannot).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OldTape {
    serial: u16,
    led_groups: u8,
}

impl OldTape {
    /// A tape of `sensors` sensors (whole LED groups: 8 to 48, a multiple of 8) and this
    /// serial number. The vendor's reader reads `sensors / 8` blocks and then copies
    /// `sensors` channels, so any other count reads channels no block filled: refused.
    pub fn new(sensors: usize, serial: u16) -> Result<OldTape, ProtocolError> {
        let groups = sensors / CHANNELS_PER_GROUP;
        if !sensors.is_multiple_of(CHANNELS_PER_GROUP) || !(1..=MAX_LED_GROUPS).contains(&groups) {
            return Err(ProtocolError::OldTapeSensors { sensors });
        }
        Ok(OldTape {
            serial,
            led_groups: groups as u8,
        })
    }

    pub fn serial(&self) -> u16 {
        self.serial
    }

    pub fn led_groups(&self) -> u8 {
        self.led_groups
    }

    pub fn sensors(&self) -> usize {
        self.led_groups as usize * CHANNELS_PER_GROUP
    }

    /// The bytes of one whole frame: a block per LED group.
    pub fn frame_len(&self) -> usize {
        self.led_groups as usize * BLOCK_LEN
    }

    /// The frame in these blocks (exactly [`OldTape::frame_len`] bytes), with the tape's
    /// configured serial number; no inputs, counter or timer, which the old protocol does
    /// not carry.
    pub fn frame(&self, blocks: &[u8]) -> TapeFrame {
        assert_eq!(blocks.len(), self.frame_len(), "a frame's blocks");
        let counts: Vec<u16> = blocks
            .chunks_exact(2)
            .map(|pair| u16::from_be_bytes([pair[0], pair[1]]))
            .collect();
        let mut frame = TapeFrame::new(self.serial, &counts);
        frame.counter = None;
        frame.timer = None;
        frame
    }
}

/// Appends LED group `group`'s block of `frame`, as an old tape answers that group's poll.
pub fn encode_block(frame: &TapeFrame, group: usize, out: &mut Vec<u8>) {
    let channels = &frame.counts()[group * CHANNELS_PER_GROUP..(group + 1) * CHANNELS_PER_GROUP];
    for count in channels {
        out.extend_from_slice(&count.to_be_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_poll_bytes_are_the_ones_the_vendor_sends() {
        let sent: Vec<u8> = (0..MAX_LED_GROUPS).map(poll_byte).collect();
        assert_eq!(sent, [0x21, 0x23, 0x23, 0x27, 0x27, 0x27]);
    }

    #[test]
    fn only_whole_led_groups_make_an_old_tape() {
        for sensors in [8, 16, 24, 32, 40, 48] {
            let tape = OldTape::new(sensors, 77).unwrap();
            assert_eq!((tape.sensors(), tape.serial()), (sensors, 77));
            assert_eq!(tape.frame_len(), 2 * sensors);
        }
        for sensors in [0, 1, 7, 12, 47, 56, 64] {
            assert_eq!(
                OldTape::new(sensors, 77),
                Err(ProtocolError::OldTapeSensors { sensors })
            );
        }
    }

    /// Two blocks built by hand: channel 8·group + i, big-endian.
    #[test]
    fn blocks_read_as_channels_in_group_order() {
        let tape = OldTape::new(16, 2107).unwrap();
        let mut bytes = Vec::new();
        for channel in 0..16u16 {
            bytes.extend_from_slice(&[0x10 + channel as u8, 0x80 | channel as u8]);
        }
        let frame = tape.frame(&bytes);
        assert_eq!(frame.serial, 2107);
        assert_eq!(frame.led_groups(), 2);
        assert_eq!((frame.counter, frame.timer), (None, None));
        assert_eq!(frame.counts()[0], 0x1080);
        assert_eq!(frame.counts()[9], 0x1989);
        assert_eq!(frame.counts()[15], 0x1F8F);
        let mut again = Vec::new();
        encode_block(&frame, 0, &mut again);
        encode_block(&frame, 1, &mut again);
        assert_eq!(again, bytes, "the blocks are the exact inverse");
    }

    #[test]
    fn an_extended_serial_gets_no_counter_on_an_old_tape() {
        let tape = OldTape::new(8, 5101).unwrap();
        let frame = tape.frame(&[0; 16]);
        assert_eq!(
            (frame.serial, frame.counter, frame.timer),
            (5101, None, None)
        );
    }
}
