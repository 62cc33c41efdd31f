//! An independent CDR decoder, from the rules of OMG CDR as ROS 2 writes it, for the tests that
//! check what the tool publishes or exports (tests/it/export_mcap.rs, tests/it/monitor.rs) without
//! the tool's own decoder.

/// A CDR little-endian body: every primitive aligned to its size from the start of the body
/// (after the 4-byte encapsulation header); a string is a u32 length (with its NUL), the bytes
/// and a NUL; a sequence a u32 count and its elements.
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        assert!(data.len() >= 4, "no encapsulation header");
        assert_eq!(&data[..4], &[0, 1, 0, 0], "CDR little endian, no options");
        Self { body: &data[4..], pos: 0 }
    }

    pub fn take(&mut self, n: usize, align: usize) -> &'a [u8] {
        self.pos = self.pos.div_ceil(align) * align;
        let out = self.body.get(self.pos..self.pos + n).unwrap_or_else(|| panic!("CDR cut at {}", self.pos));
        self.pos += n;
        out
    }

    pub fn u8(&mut self) -> u8 {
        self.take(1, 1)[0]
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4, 4).try_into().unwrap())
    }

    pub fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take(4, 4).try_into().unwrap())
    }

    pub fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8, 8).try_into().unwrap())
    }

    pub fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let bytes = self.take(n, 1);
        assert_eq!(bytes.last(), Some(&0), "a CDR string ends in NUL");
        String::from_utf8(bytes[..n - 1].to_vec()).expect("UTF-8")
    }

    /// Asserts that every byte was read.
    pub fn end(self) {
        assert_eq!(self.pos, self.body.len(), "bytes left after the message");
    }
}

/// A `std_msgs/msg/Float64` payload's value, every byte read.
/// A `std_msgs/msg/Bool`: one octet, 0 or 1.
pub fn decode_bool(data: &[u8]) -> bool {
    let mut r = CdrReader::new(data);
    let v = r.u8();
    r.end();
    assert!(v <= 1, "a Bool is 0 or 1, not {v}");
    v == 1
}

pub fn decode_float64(data: &[u8]) -> f64 {
    let mut r = CdrReader::new(data);
    let v = r.f64();
    r.end();
    v
}

/// A decoded `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug)]
pub struct DiagnosticStatus {
    /// OK 0, WARN 1, ERROR 2, STALE 3.
    pub level: u8,
    /// Its name.
    pub name: String,
    /// Its message.
    pub message: String,
    /// Its hardware id.
    pub hardware_id: String,
    /// Its key-value pairs, in order.
    pub values: Vec<(String, String)>,
}

/// Reads one `DiagnosticStatus` at the reader's position.
pub fn decode_status(r: &mut CdrReader) -> DiagnosticStatus {
    let level = r.u8();
    let name = r.string();
    let message = r.string();
    let hardware_id = r.string();
    let n = r.u32();
    let values = (0..n).map(|_| (r.string(), r.string())).collect();
    DiagnosticStatus { level, name, message, hardware_id, values }
}
