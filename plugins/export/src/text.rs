//! Lines of numbers for the text formats: shortest round-trip decimals (`ryu`), a
//! space or comma between them, a newline at the end.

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

/// One line being built, reused from sample to sample.
pub struct TextLine {
    bytes: Vec<u8>,
    delimiter: u8,
    numbers: ryu::Buffer,
}

impl TextLine {
    pub fn new(delimiter: Delimiter) -> Self {
        TextLine {
            bytes: Vec::with_capacity(4096),
            delimiter: delimiter.byte(),
            numbers: ryu::Buffer::new(),
        }
    }

    pub fn clear(&mut self) {
        self.bytes.clear();
    }

    fn separate(&mut self) {
        if !self.bytes.is_empty() {
            self.bytes.push(self.delimiter);
        }
    }

    /// A number; not-a-number and infinities (never expected) are written as 0.
    pub fn push(&mut self, value: f32) {
        self.separate();
        let value = if value.is_finite() { value } else { 0.0 };
        // -0 reads oddly in a column of numbers
        let value = if value == 0.0 { 0.0 } else { value };
        self.bytes
            .extend_from_slice(self.numbers.format_finite(value).as_bytes());
    }

    pub fn push_vec3(&mut self, values: [f32; 3]) {
        for v in values {
            self.push(v);
        }
    }

    /// A time stamp in ms, to the microsecond.
    pub fn push_time(&mut self, ms: f64) {
        self.separate();
        let rounded = (ms * 1000.0).round() / 1000.0;
        self.bytes
            .extend_from_slice(self.numbers.format_finite(rounded).as_bytes());
    }

    /// The finished line, newline included.
    pub fn finish(&mut self) -> &[u8] {
        self.bytes.push(b'\n');
        &self.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact() {
        let mut line = TextLine::new(Delimiter::Comma);
        line.push(930.25);
        line.push(-0.0);
        line.push(0.1);
        line.push(f32::NAN);
        line.push_time(10.0);
        assert_eq!(line.finish(), b"930.25,0.0,0.1,0.0,10.0\n");
        let mut line = TextLine::new(Delimiter::Space);
        line.push_vec3([1.0, 2.5, -3.0]);
        assert_eq!(line.finish(), b"1.0 2.5 -3.0\n");
    }
}
