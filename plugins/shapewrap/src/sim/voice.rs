//! What a simulated tape says to each byte it hears: at 115200 baud a frame to each
//! [`POLL`]; at 57600 baud (§4.2) each LED group's block to that group's poll byte. The
//! tape's counts (with their noise), its counter and timer, and the garbage a noisy line
//! adds are made here; what the tape measures is asked for, a sample at a time.

use super::motion::Motion;
use super::performer::SimPerformer;
use crate::protocol::old::{encode_block, poll_byte, OldTape};
use crate::protocol::{Inputs, TapeFrame, POLL};
use crate::skeleton::BodyPart;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::time::Instant;

/// The 57600-baud protocol's line speed.
pub(super) const OLD_BAUD: u32 = 57_600;

/// A simulated 57600-baud tape: its counts as a tape of its sensor count and serial.
pub(super) fn old_tape(performer: &SimPerformer, part: BodyPart) -> OldTape {
    let sensors = performer.counts(part, Motion::Homing, 0.0).len();
    let serial = performer.calibration(part).serial;
    OldTape::new(sensors, serial).expect("the simulated tapes have whole LED groups")
}

/// What a tape measures at one sample.
pub(super) struct Reading {
    pub counts: Vec<u16>,
    /// The external trigger input (only the 115200-baud frames carry it).
    pub trigger: bool,
}

/// What the tape said to a byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Said {
    /// Nothing: the byte asked for nothing this tape answers.
    Nothing,
    /// A 57600-baud group's block, not the frame's last.
    Part,
    /// A frame, or a 57600-baud frame's last block.
    Frame,
}

/// One tape's voice.
pub(super) struct Voice {
    serial: u16,
    /// A 57600-baud tape, and its frame under way with the next group to send.
    old: Option<(OldTape, Option<(TapeFrame, usize)>)>,
    rng: rand::rngs::SmallRng,
    noise: Option<Normal<f32>>,
    /// Probability that an answer is garbled.
    garbage: f64,
    /// The next sample: one a frame.
    sample: u64,
    started: Instant,
}

impl Voice {
    pub(super) fn new(
        serial: u16,
        old: Option<OldTape>,
        seed: u64,
        noise_counts: f32,
        garbage: f64,
    ) -> Voice {
        Voice {
            serial,
            old: old.map(|tape| (tape, None)),
            rng: rand::rngs::SmallRng::seed_from_u64(seed),
            noise: count_noise(noise_counts),
            garbage,
            sample: 0,
            started: Instant::now(),
        }
    }

    /// Puts the answer to `byte` in `out`; `measure` gives sample n's reading.
    pub(super) fn answer(
        &mut self,
        byte: u8,
        out: &mut Vec<u8>,
        measure: &mut dyn FnMut(u64) -> Reading,
    ) -> Said {
        let Some((tape, mut under_way)) = self.old.take() else {
            if byte != POLL {
                return Said::Nothing;
            }
            self.new_frame(out, measure);
            return Said::Frame;
        };
        // A poll byte is a group's only when it is the one the vendor's reader sends for
        // it, in turn (its bytes repeat, so the turn says which group): the first group's
        // starts a new frame at any time, which is how a reader starts over. What a real
        // old tape does with other bytes is not known; the vendor's are the ones it is
        // known to answer.
        let groups = tape.led_groups() as usize;
        let group = if byte == poll_byte(0) {
            under_way = Some((self.next_frame(measure, true), 0));
            Some(0)
        } else {
            under_way
                .as_ref()
                .map(|(_, next)| *next)
                .filter(|next| *next < groups && byte == poll_byte(*next))
        };
        let mut said = Said::Nothing;
        if let (Some(group), Some((frame, next))) = (group, under_way.as_mut()) {
            encode_block(frame, group, out);
            *next = group + 1;
            said = if *next == groups {
                Said::Frame
            } else {
                Said::Part
            };
            self.garble_block(out);
        }
        self.old = Some((tape, under_way));
        said
    }

    /// The frame of the next sample, with its noise; a 115200-baud one (not `old`) with
    /// its inputs, and its counter and timer if its serial has them.
    fn next_frame(&mut self, measure: &mut dyn FnMut(u64) -> Reading, old: bool) -> TapeFrame {
        let sample = self.sample;
        self.sample += 1;
        let Reading {
            mut counts,
            trigger,
        } = measure(sample);
        if let Some(noise) = &self.noise {
            add_noise(&mut counts, noise, &mut self.rng);
        }
        let mut frame = TapeFrame::new(self.serial, &counts);
        if old {
            // nothing but the counts goes on the line
            frame.counter = None;
            frame.timer = None;
            return frame;
        }
        if frame.counter.is_some() {
            frame.counter = Some(sample as u16);
            frame.timer = Some(self.started.elapsed().as_millis() as u32 & 0x00FF_FFFF);
        }
        frame.inputs = Inputs {
            trigger,
            ..Inputs::default()
        };
        frame
    }

    /// A 115200-baud frame, now and then with a burst of garbage inside.
    fn new_frame(&mut self, out: &mut Vec<u8>, measure: &mut dyn FnMut(u64) -> Reading) {
        self.next_frame(measure, false).encode_into(out);
        if self.garbled() {
            let at = self.rng.random_range(0..=out.len());
            self.splice_burst(out, at);
        }
    }

    /// A 57600-baud group's answer, now and then cut short (by 1 to 16 bytes) or with a
    /// burst of garbage inside.
    fn garble_block(&mut self, out: &mut Vec<u8>) {
        if !self.garbled() {
            return;
        }
        if self.rng.random_bool(0.5) {
            let keep = self.rng.random_range(0..out.len());
            out.truncate(keep);
        } else {
            let at = self.rng.random_range(0..=out.len());
            self.splice_burst(out, at);
        }
    }

    fn garbled(&mut self) -> bool {
        self.garbage > 0.0 && self.rng.random_bool(self.garbage.min(1.0))
    }

    fn splice_burst(&mut self, out: &mut Vec<u8>, at: usize) {
        let n = self.rng.random_range(1..=24);
        let burst: Vec<u8> = (0..n).map(|_| self.rng.random()).collect();
        out.splice(at..at, burst);
    }
}

/// Zero-mean Gaussian noise of this standard deviation (counts); `None` for none (0, or
/// not a usable deviation).
fn count_noise(std_dev: f32) -> Option<Normal<f32>> {
    Normal::new(0.0, std_dev).ok().filter(|_| std_dev > 0.0)
}

/// Every count plus a sample of `noise`, rounded and kept within a u16.
fn add_noise(counts: &mut [u16], noise: &Normal<f32>, rng: &mut impl Rng) {
    for c in counts {
        let noisy = *c as f32 + noise.sample(rng);
        *c = noisy.round().clamp(0.0, 65535.0) as u16;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_noise_has_the_asked_deviation_and_no_bias() {
        assert!(count_noise(0.0).is_none() && count_noise(f32::NAN).is_none());
        let noise = count_noise(3.0).unwrap();
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        let mut counts = vec![30_000u16; 100_000];
        add_noise(&mut counts, &noise, &mut rng);
        let n = counts.len() as f64;
        let mean = counts.iter().map(|c| *c as f64).sum::<f64>() / n;
        let var = counts
            .iter()
            .map(|c| (*c as f64 - mean).powi(2))
            .sum::<f64>()
            / n;
        // rounding to whole counts adds 1/12 to the variance
        assert!((mean - 30_000.0).abs() < 0.05, "mean {mean}");
        assert!((var - (9.0 + 1.0 / 12.0)).abs() < 0.15, "variance {var}");
    }

    /// Counts that say which sample they are.
    fn numbered(sample: u64) -> Reading {
        Reading {
            counts: vec![sample as u16; 16],
            trigger: false,
        }
    }

    #[test]
    fn an_old_tape_answers_the_vendors_poll_bytes_in_turn() {
        let tape = OldTape::new(16, 2107).unwrap();
        let mut voice = Voice::new(2107, Some(tape), 1, 0.0, 0.0);
        let mut out = Vec::new();
        let ask = |voice: &mut Voice, byte: u8, out: &mut Vec<u8>| {
            out.clear();
            voice.answer(byte, out, &mut numbered)
        };
        // another protocol's poll, or a group out of turn: nothing
        assert_eq!(ask(&mut voice, POLL, &mut out), Said::Nothing);
        assert_eq!(ask(&mut voice, 0x23, &mut out), Said::Nothing);
        assert_eq!(ask(&mut voice, 0x21, &mut out), Said::Part);
        assert_eq!(out, 0u16.to_be_bytes().repeat(8), "sample 0's first block");
        assert_eq!(
            ask(&mut voice, 0x22, &mut out),
            Said::Nothing,
            "not the vendor's byte"
        );
        assert_eq!(ask(&mut voice, 0x23, &mut out), Said::Frame);
        assert_eq!(out.len(), 16);
        assert_eq!(
            ask(&mut voice, 0x23, &mut out),
            Said::Nothing,
            "no third group"
        );
        // a first poll starts the next sample, even in the middle of a frame
        assert_eq!(ask(&mut voice, 0x21, &mut out), Said::Part);
        assert_eq!(ask(&mut voice, 0x21, &mut out), Said::Part);
        assert_eq!(out, 2u16.to_be_bytes().repeat(8));
    }

    #[test]
    fn a_new_tape_answers_each_poll_with_a_whole_frame() {
        let mut voice = Voice::new(5101, None, 1, 0.0, 0.0);
        let mut out = Vec::new();
        assert_eq!(voice.answer(0x21, &mut out, &mut numbered), Said::Nothing);
        assert_eq!(voice.answer(POLL, &mut out, &mut numbered), Said::Frame);
        let mut decoder = crate::protocol::FrameDecoder::new();
        decoder.push(&out);
        let frame = decoder.next_frame().expect("a whole frame");
        assert_eq!((frame.serial, frame.counter), (5101, Some(0)));
        assert_eq!(frame.counts(), [0; 16]);
    }
}
