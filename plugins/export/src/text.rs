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
pub const MM: u32 = 3;
/// Decimals for centimetres (a micrometre).
pub const CM: u32 = 4;
/// Decimals for degrees.
pub const DEGREES: u32 = 4;
/// Decimals for quaternion components.
pub const UNIT: u32 = 6;

const POWERS: [f64; 10] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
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

    /// A number with `decimals` digits after the point (at most 9). Not-a-number and
    /// infinities (never expected) are written as 0; so is anything that rounds to 0,
    /// without a minus sign.
    #[inline]
    pub fn push(&mut self, value: f64, decimals: u32) {
        if !self.bytes.is_empty() {
            self.bytes.push(self.delimiter);
        }
        let decimals = decimals.min(9) as usize;
        let scale = POWERS[decimals];
        // rounding half away from zero, without a call into libm
        let scaled = value * scale + 0.5f64.copysign(value);
        let scaled = if scaled.is_finite() && scaled.abs() < 9e18 {
            scaled as i64
        } else {
            0
        };
        let negative = scaled < 0;
        let mut rest = scaled.unsigned_abs();
        // digits, point and sign are laid out left to right in a fixed buffer that is
        // copied whole (a fixed-size copy is a few moves) and then cut to length
        let mut digits = decimals + 1;
        while digits < 19 && rest >= POWERS_U64[digits] {
            digits += 1;
        }
        let len = usize::from(negative) + digits + usize::from(decimals > 0);
        let mut buf = [b'0'; 24];
        let mut at = len;
        for d in 0..digits {
            if d == decimals && decimals > 0 {
                at -= 1;
                buf[at] = b'.';
            }
            at -= 1;
            buf[at] = b'0' + (rest % 10) as u8;
            rest /= 10;
        }
        if negative {
            buf[0] = b'-';
        }
        let start = self.bytes.len();
        self.bytes.extend_from_slice(&buf);
        self.bytes.truncate(start + len);
    }

    pub fn push_vec3(&mut self, values: [f32; 3], decimals: u32) {
        for v in values {
            self.push(v as f64, decimals);
        }
    }

    /// A time stamp in ms, to the microsecond.
    pub fn push_time(&mut self, ms: f64) {
        self.push(ms, 3);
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
        line.push(930.25, MM);
        line.push(-0.0001, MM);
        line.push(-12.5, DEGREES);
        line.push(f64::NAN, MM);
        line.push(0.1234567, UNIT);
        line.push(1e6, 0);
        line.push_time(10.0);
        assert_eq!(
            line.finish(),
            b"930.250,0.000,-12.5000,0.000,0.123457,1000000,10.000\n"
        );
        let mut line = TextLine::new(Delimiter::Space);
        line.push_vec3([1.0, 2.5, -3.0], MM);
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
            line.push(v, MM);
            let text = String::from_utf8(line.finish().to_vec()).unwrap();
            let back: f64 = text.trim_end().parse().unwrap();
            assert!((back - v).abs() <= 0.0005 + 1e-9, "{v} → {text}");
        }
    }
}
