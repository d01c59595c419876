//! Lines of numbers for the text formats: fixed decimals (a micrometre for lengths, a
//! ten-thousandth of a degree for angles: far below what the suit resolves), a space or
//! comma between them, a newline at the end. Fixed-point digits are written by hand:
//! formatting floats is what an hour-long export spends its time on. The benchmark that
//! justifies it is `cargo bench -p shapestudio-export --bench hand_tuned` (`TextLine`
//! against `write!("{:.N}")`), and `--bench hour` for a whole export.

/// What separates the numbers on a line (the Output Settings' "Comma delimited").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Delimiter {
    #[default]
    Space,
    Comma,
}

impl Delimiter {
    pub fn byte(self) -> u8 {
        match self {
            Delimiter::Space => b' ',
            Delimiter::Comma => b',',
        }
    }
}

/// Decimals for millimetres (a micrometre).
pub const MM: usize = 3;
/// Decimals for centimetres (a micrometre).
pub const CM: usize = 4;
/// Decimals for degrees.
pub const DEGREES: usize = 4;
/// Decimals for quaternion components.
pub const UNIT: usize = 6;

const POWERS_U64: [u64; 20] = {
    let mut p = [1u64; 20];
    let mut i = 1;
    while i < 20 {
        p[i] = p[i - 1] * 10;
        i += 1;
    }
    p
};

/// `n` (below 10^8) as 8 ASCII digits, leading zeros included, the first in the lowest
/// byte: all digits at once in one register, so that a number is written with whole-word
/// stores (digits stored a byte or two at a time and then copied stall the copy).
#[inline]
fn ascii_8_digits(n: u32) -> u64 {
    // four digits in each 32-bit lane, then two in each 16-bit lane, then one per byte;
    // the multiply-shifts divide by 100 and 10 exactly over each lane's range
    let x = u64::from(n / 10_000) | (u64::from(n % 10_000) << 32);
    let hundreds = ((x * 5243) >> 19) & 0x0000_007f_0000_007f;
    let x = hundreds | ((x - hundreds * 100) << 16);
    let tens = ((x * 103) >> 10) & 0x000f_000f_000f_000f;
    let x = tens | ((x - tens * 10) << 8);
    x | ZEROS
}

/// Numbers whose digits (the decimals included) fit 8 are written by the fast path:
/// 100 m in mm, any angle in degrees, any quaternion component. Larger ones, time
/// stamps past 100 s for instance, by [`TextLine::push_long`].
const FAST_DIGITS: u64 = 100_000_000;
/// `value` with `D` decimals (at most 7) at the start of `out`, if its digits, the
/// decimals included, fit 8 (the words stored may run past its end); its length.
#[inline(always)]
fn write_short<const D: usize>(out: &mut [u8; SHORT], value: f64) -> Option<usize> {
    const { assert!(D <= 7, "a point and D digits must fit a word") };
    // rounding half away from zero, without a call into libm
    let scaled = value * POWERS_U64[D] as f64 + 0.5f64.copysign(value);
    // not-a-number fails this too
    let short = scaled.abs() < FAST_DIGITS as f64;
    if !short {
        return None;
    }
    let scaled = scaled as i32;
    let digits = ascii_8_digits(scaled.unsigned_abs());
    // how many of the 8 are the number's (the first digit is in the lowest byte, and a
    // zero digit is 0 after the xor), at least one before the point
    let leading_zeros = (digits ^ ZEROS).trailing_zeros() as usize / 8;
    let used = (8 - leading_zeros).max(D + 1);
    // each part is stored as a whole word; later stores overwrite the excess bytes
    out[0] = b'-';
    let mut at = usize::from(scaled < 0);
    let whole = digits >> (8 * (8 - used));
    out[at..at + 8].copy_from_slice(&whole.to_le_bytes());
    at += used - D;
    if D > 0 {
        // the decimals are the last D of the 8 digits
        let point_and_fraction = u64::from(b'.') | (digits >> (8 * (8 - D)) << 8);
        out[at..at + 8].copy_from_slice(&point_and_fraction.to_le_bytes());
        at += D + 1;
    }
    Some(at)
}

/// Eight '0' digits.
const ZEROS: u64 = 0x3030_3030_3030_3030;
/// The most a short number can take, with the words stored past its end: a minus, 8
/// digits, and a point and D digits stored as a word.
const SHORT: usize = 1 + 8 + 8;
/// Room kept free at the end of the line: three short numbers and their delimiters,
/// or one long one.
const ROOM: usize = 64;

/// One line being built, reused from sample to sample. `bytes` is always initialised
/// up to its length and only `len` of it is the line, so writing a number never
/// zero-fills or checks capacity.
pub struct TextLine {
    bytes: Vec<u8>,
    len: usize,
    delimiter: u8,
}

impl TextLine {
    pub fn new(delimiter: Delimiter) -> Self {
        TextLine {
            bytes: vec![0; 4096],
            len: 0,
            delimiter: delimiter.byte(),
        }
    }

    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The bytes from the end of the line on, with at least [`ROOM`] of them.
    #[inline]
    fn room(&mut self) -> &mut [u8] {
        if self.bytes.len() < self.len + ROOM {
            self.grow();
        }
        &mut self.bytes[self.len..]
    }

    #[cold]
    #[inline(never)]
    fn grow(&mut self) {
        self.bytes.resize(2 * self.bytes.len() + ROOM, 0);
    }

    /// A number with `D` digits after the point (at most 7). Not-a-number and
    /// infinities (never expected) are written as 0; so is anything that rounds to 0,
    /// without a minus sign.
    #[inline(always)]
    pub fn push<const D: usize>(&mut self, value: f64) {
        let delimited = usize::from(self.len > 0);
        let delimiter = self.delimiter;
        let room = self.room();
        room[0] = delimiter;
        let out = (&mut room[delimited..delimited + SHORT])
            .try_into()
            .unwrap();
        match write_short::<D>(out, value) {
            Some(length) => self.len += delimited + length,
            None => self.push_long::<D>(value),
        }
    }

    /// Three numbers, with one check for room.
    pub fn push_vec3<const D: usize>(&mut self, values: [f32; 3]) {
        let delimited = usize::from(self.len > 0);
        let delimiter = self.delimiter;
        let room: &mut [u8; ROOM] = (&mut self.room()[..ROOM]).try_into().unwrap();
        let mut at = 0;
        for (k, &value) in values.iter().enumerate() {
            room[at] = delimiter;
            let start = at + if k == 0 { delimited } else { 1 };
            let out = (&mut room[start..start + SHORT]).try_into().unwrap();
            let Some(length) = write_short::<D>(out, value as f64) else {
                self.len += at;
                return values[k..].iter().for_each(|&v| self.push::<D>(v as f64));
            };
            at = start + length;
        }
        self.len += at;
    }

    /// Numbers with more than 8 digits (up to 16), in two words of digits; beyond that,
    /// through `format!`; not-a-number as 0.
    #[cold]
    #[inline(never)]
    fn push_long<const D: usize>(&mut self, value: f64) {
        let scaled = value * POWERS_U64[D] as f64 + 0.5f64.copysign(value);
        if !scaled.is_finite() {
            return self.push::<D>(0.0);
        }
        if scaled.abs() >= (FAST_DIGITS * FAST_DIGITS) as f64 {
            return self.push_formatted::<D>(scaled);
        }
        let scaled = scaled as i64;
        let rest = scaled.unsigned_abs();
        let (high, low) = ((rest / FAST_DIGITS) as u32, (rest % FAST_DIGITS) as u32);
        let high_digits = 1 + POWERS_U64[1..8]
            .iter()
            .map(|&p| usize::from(u64::from(high) >= p))
            .sum::<usize>();
        let low = ascii_8_digits(low);
        let delimited = usize::from(self.len > 0);
        let delimiter = self.delimiter;
        let out = self.room();
        out[0] = delimiter;
        let mut at = delimited;
        out[at] = b'-';
        at += usize::from(scaled < 0);
        let high = ascii_8_digits(high) >> (8 * (8 - high_digits));
        out[at..at + 8].copy_from_slice(&high.to_le_bytes());
        at += high_digits;
        out[at..at + 8].copy_from_slice(&low.to_le_bytes());
        at += 8 - D;
        if D > 0 {
            let point_and_fraction = u64::from(b'.') | (low >> (8 * (8 - D)) << 8);
            out[at..at + 8].copy_from_slice(&point_and_fraction.to_le_bytes());
            at += D + 1;
        }
        self.len += at;
    }

    /// Numbers of 16 digits and more, which no measurement has.
    fn push_formatted<const D: usize>(&mut self, scaled: f64) {
        let number = format!("{:.D$}", scaled.trunc() / POWERS_U64[D] as f64);
        while self.bytes.len() < self.len + number.len() + ROOM {
            self.grow();
        }
        let delimited = usize::from(self.len > 0);
        let delimiter = self.delimiter;
        let out = self.room();
        out[0] = delimiter;
        out[delimited..delimited + number.len()].copy_from_slice(number.as_bytes());
        self.len += delimited + number.len();
    }

    /// A time stamp in ms, to the microsecond.
    pub fn push_time(&mut self, ms: f64) {
        self.push::<3>(ms);
    }

    /// The finished line, newline included.
    pub fn finish(&mut self) -> &[u8] {
        self.room()[0] = b'\n';
        self.len += 1;
        &self.bytes[..self.len]
    }
}

/// A text file of lines of numbers: the output and the line being built.
pub struct TextFile<W: std::io::Write> {
    out: W,
    line: TextLine,
}

impl<W: std::io::Write> TextFile<W> {
    pub fn new(out: W, delimiter: Delimiter) -> Self {
        TextFile {
            out,
            line: TextLine::new(delimiter),
        }
    }

    /// A fresh line to fill.
    pub fn line(&mut self) -> &mut TextLine {
        self.line.clear();
        &mut self.line
    }

    /// Ends the line with its time stamp (ms) and writes it.
    pub fn end_line(&mut self, time_ms: f64) -> std::io::Result<()> {
        self.line.push_time(time_ms);
        self.out.write_all(self.line.finish())
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    pub fn into_inner(self) -> W {
        self.out
    }

    /// The output, for taking what was written (a line for a datagram).
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_fixed_decimals() {
        let mut line = TextLine::new(Delimiter::Comma);
        line.push::<MM>(930.25);
        line.push::<MM>(-0.0001);
        line.push::<DEGREES>(-12.5);
        line.push::<MM>(f64::NAN);
        line.push::<UNIT>(0.1234567);
        line.push::<0>(1e6);
        line.push_time(10.0);
        assert_eq!(
            line.finish(),
            b"930.250,0.000,-12.5000,0.000,0.123457,1000000,10.000\n"
        );
        let mut line = TextLine::new(Delimiter::Space);
        line.push_vec3::<MM>([1.0, 2.5, -3.0]);
        // a long number among three takes the long path from there on
        line.push_vec3::<DEGREES>([-1e-5, 1e7, 0.25]);
        assert_eq!(
            line.finish(),
            b"1.000 2.500 -3.000 0.0000 10000000.0000 0.2500\n"
        );
    }

    #[test]
    fn values_read_back_within_half_a_step() {
        let mut seed = 3u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        // every digit count and all three paths (8 digits, 16, and beyond)
        for _ in 0..20_000 {
            let v = (next() - 0.5) * 2.0 * 10f64.powf(next() * 18.0 - 3.0);
            let mut line = TextLine::new(Delimiter::Space);
            line.push::<MM>(v);
            line.push::<0>(v);
            let text = String::from_utf8(line.finish().to_vec()).unwrap();
            let (fixed, whole) = text.trim_end().split_once(' ').unwrap();
            let back: f64 = fixed.parse().unwrap();
            assert!(
                (back - v).abs() <= 0.0005 * (1.0 + 1e-9 * v.abs()),
                "{v} → {text}"
            );
            // the canonical form: no leading zeros, no minus on zero
            let digits = fixed.trim_start_matches('-');
            let (before, after) = digits.split_once('.').unwrap();
            assert!(
                before.len() == 1 || !before.starts_with('0'),
                "{v} → {text}"
            );
            assert!(after.len() == 3 && fixed != "-0.000", "{v} → {text}");
            let whole: f64 = whole.parse().unwrap();
            assert!(
                (whole - v).abs() <= 0.5 * (1.0 + 1e-9 * v.abs()),
                "{v} → {text}"
            );
        }
    }

    #[test]
    fn long_lines_grow() {
        let mut line = TextLine::new(Delimiter::Comma);
        for k in 0..2000 {
            line.push::<UNIT>(-(k as f64) - 0.5);
        }
        let text = String::from_utf8(line.finish().to_vec()).unwrap();
        let values: Vec<f64> = text
            .trim_end()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(values.len(), 2000);
        assert_eq!(values[1999], -1999.5);
    }
}
