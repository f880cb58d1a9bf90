//! A check of an MCAP record body's length prefixes before `mcap::parse_record` sees it: the
//! parser allocates a string's or a byte field's declared length before reading it, so a
//! damaged or hostile length of 2.6 GB in a chunk's compression name was a 2.6 GB allocation
//! (found by the `log_reader` fuzz target). Field layouts are the MCAP specification's.

/// One field of a record body.
#[derive(Clone, Copy)]
enum F {
    /// Fixed-size fields, this many bytes.
    Fixed(usize),
    /// A string: u32 length, bytes.
    Str,
    /// Bytes with a u32 length.
    Bytes32,
    /// Bytes with a u64 length.
    Bytes64,
    /// A map of strings: u32 byte length, then string pairs.
    StrMap,
    /// A map or array of fixed-size entries: u32 byte length, then the entries.
    Array32,
    /// Everything left.
    Rest,
}

fn layout(op: u8) -> &'static [F] {
    use F::*;
    match op {
        0x01 => &[Str, Str],
        0x02 => &[Fixed(20)],
        0x03 => &[Fixed(2), Str, Str, Bytes32],
        0x04 => &[Fixed(4), Str, Str, StrMap],
        0x05 => &[Fixed(22), Rest],
        0x06 => &[Fixed(28), Str, Bytes64],
        0x07 => &[Fixed(2), Array32],
        0x08 => &[Fixed(32), Array32, Fixed(8), Str, Fixed(16)],
        0x09 => &[Fixed(16), Str, Str, Bytes64, Fixed(4)],
        0x0A => &[Fixed(40), Str, Str],
        0x0B => &[Fixed(42), Array32],
        0x0C => &[Str, StrMap],
        0x0D => &[Fixed(16), Str],
        0x0E => &[Fixed(17)],
        0x0F => &[Fixed(4)],
        _ => &[Rest],
    }
}

fn take_len(b: &[u8], at: &mut usize, width: usize) -> Option<usize> {
    let raw = b.get(*at..*at + width)?;
    *at += width;
    let n = if width == 4 {
        u32::from_le_bytes(raw.try_into().ok()?) as u64
    } else {
        u64::from_le_bytes(raw.try_into().ok()?)
    };
    let n = usize::try_from(n).ok()?;
    (n <= b.len() - *at).then_some(n)
}

/// True when every length prefix in `body` (a record of opcode `op`) fits inside it.
pub(crate) fn lengths_fit(op: u8, body: &[u8]) -> bool {
    let mut at = 0usize;
    for f in layout(op) {
        let ok = match *f {
            F::Fixed(n) => {
                at += n;
                at <= body.len()
            }
            F::Str | F::Bytes32 | F::Array32 => match take_len(body, &mut at, 4) {
                Some(n) => {
                    at += n;
                    true
                }
                None => false,
            },
            F::Bytes64 => match take_len(body, &mut at, 8) {
                Some(n) => {
                    at += n;
                    true
                }
                None => false,
            },
            F::StrMap => match take_len(body, &mut at, 4) {
                Some(n) => {
                    let end = at + n;
                    while at < end {
                        for _ in 0..2 {
                            match take_len(&body[..end], &mut at, 4) {
                                Some(k) => at += k,
                                None => return false,
                            }
                        }
                    }
                    true
                }
                None => false,
            },
            F::Rest => {
                at = body.len();
                true
            }
        };
        if !ok {
            return false;
        }
    }
    true
}

/// `mcap::parse_record`, for a body whose length prefixes fit.
pub(crate) fn parse_record(op: u8, body: &[u8]) -> Option<mcap::records::Record<'_>> {
    if !lengths_fit(op, body) {
        return None;
    }
    mcap::parse_record(op, body).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_length_past_the_body_is_refused_before_parsing() {
        // A chunk: 28 fixed bytes, then the compression name's length.
        let mut body = vec![0u8; 28];
        body.extend_from_slice(&0x9D73_1E53u32.to_le_bytes());
        body.extend_from_slice(&[0; 12]);
        assert!(!lengths_fit(0x06, &body));
        assert!(parse_record(0x06, &body).is_none());
        // The same with an empty name and no records is a valid chunk body.
        let mut ok = vec![0u8; 28];
        ok.extend_from_slice(&0u32.to_le_bytes());
        ok.extend_from_slice(&0u64.to_le_bytes());
        assert!(lengths_fit(0x06, &ok));
        assert!(parse_record(0x06, &ok).is_some());
        // A channel whose metadata map hides a long string.
        let mut ch = vec![1, 0, 1, 0];
        for s in ["/t", "protobuf"] {
            ch.extend_from_slice(&(s.len() as u32).to_le_bytes());
            ch.extend_from_slice(s.as_bytes());
        }
        ch.extend_from_slice(&8u32.to_le_bytes());
        ch.extend_from_slice(&u32::MAX.to_le_bytes());
        ch.extend_from_slice(&[0; 4]);
        assert!(!lengths_fit(0x04, &ch));
    }
}
