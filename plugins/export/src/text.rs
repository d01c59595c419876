//! Lines of numbers for the text formats: fixed decimals (a micrometre for lengths, a
//! ten-thousandth of a degree for angles: far below what the suit resolves), a space or
//! comma between them, a newline at the end. Fixed-point digits are written by hand:
//! formatting floats is what an hour-long export spends its time on.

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

/// "00" to "99", for writing two digits at a time.
const PAIRS: [u8; 200] = {
    let mut pairs = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        pairs[2 * i] = b'0' + (i / 10) as u8;
        pairs[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    pairs
};

const POWERS_U64: [u64; 20] = {
    let mut p = [1u64; 20];
    let mut i = 1;
    while i < 20 {
        p[i] = p[i - 1] * 10;
        i += 1;
    }
    p
};

/// One line being built, reused from sample to sample.
pub struct TextLine {
    bytes: Vec<u8>,
    delimiter: u8,
}

impl TextLine {
    pub fn new(delimiter: Delimiter) -> Self {
        TextLine {
            bytes: Vec::with_capacity(4096),
            delimiter: delimiter.byte(),
        }
    }

    pub fn clear(&mut self) {
        self.bytes.clear();
    }

    /// A number with `D` digits after the point (at most 9). Not-a-number and
    /// infinities (never expected) are written as 0; so is anything that rounds to 0,
    /// without a minus sign. `D` is a constant so that the divisions below become
    /// multiplications.
    #[inline]
    pub fn push<const D: usize>(&mut self, value: f64) {
        if !self.bytes.is_empty() {
            self.bytes.push(self.delimiter);
        }
        let unit = POWERS_U64[D];
        // rounding half away from zero, without a call into libm
        let scaled = value * unit as f64 + 0.5f64.copysign(value);
        let scaled = if scaled.is_finite() && scaled.abs() < 9e18 {
            scaled as i64
        } else {
            0
        };
        let negative = scaled < 0;
        let rest = scaled.unsigned_abs();
        let (mut whole, mut fraction) = (rest / unit, rest % unit);
        let mut whole_digits = 1;
        while whole_digits < 19 && whole >= POWERS_U64[whole_digits] {
            whole_digits += 1;
        }
        let len = usize::from(negative) + whole_digits + if D > 0 { D + 1 } else { 0 };
        // written in place, right to left, two digits at a time
        let start = self.bytes.len();
        self.bytes.resize(start + len, b'0');
        let out = &mut self.bytes[start..];
        let mut at = len;
        let mut left = D;
        while left >= 2 {
            let pair = (fraction % 100) as usize * 2;
            out[at - 2..at].copy_from_slice(&PAIRS[pair..pair + 2]);
            fraction /= 100;
            at -= 2;
            left -= 2;
        }
        if left == 1 {
            out[at - 1] = b'0' + fraction as u8;
            at -= 1;
        }
        if D > 0 {
            out[at - 1] = b'.';
            at -= 1;
        }
        while whole >= 100 {
            let pair = (whole % 100) as usize * 2;
            out[at - 2..at].copy_from_slice(&PAIRS[pair..pair + 2]);
            whole /= 100;
            at -= 2;
        }
        if whole >= 10 {
            let pair = whole as usize * 2;
            out[at - 2..at].copy_from_slice(&PAIRS[pair..pair + 2]);
        } else {
            out[at - 1] = b'0' + whole as u8;
        }
        if negative {
            out[0] = b'-';
        }
    }

    pub fn push_vec3<const D: usize>(&mut self, values: [f32; 3]) {
        for v in values {
            self.push::<D>(v as f64);
        }
    }

    /// A time stamp in ms, to the microsecond.
    pub fn push_time(&mut self, ms: f64) {
        self.push::<3>(ms);
    }

    /// The finished line, newline included.
    pub fn finish(&mut self) -> &[u8] {
        self.bytes.push(b'\n');
        &self.bytes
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
        assert_eq!(line.finish(), b"1.000 2.500 -3.000\n");
    }

    #[test]
    fn values_read_back_within_half_a_step() {
        let mut seed = 3u64;
        for _ in 0..10_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4000.0;
            let mut line = TextLine::new(Delimiter::Space);
            line.push::<MM>(v);
            let text = String::from_utf8(line.finish().to_vec()).unwrap();
            let back: f64 = text.trim_end().parse().unwrap();
            assert!((back - v).abs() <= 0.0005 + 1e-9, "{v} → {text}");
        }
    }
}
