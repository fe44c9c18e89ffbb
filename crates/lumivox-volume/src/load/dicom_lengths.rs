//! A walk over the element headers of a DICOM Part 10 file that checks every
//! declared length against the bytes present, before dicom-rs reads the file.
//!
//! dicom-rs reserves an element's declared length before it reads the value, so a
//! forged 32-bit length makes it ask for up to 4 GiB whatever the file's size. The
//! walk reads no values, only headers (PS3.5 §7.1):
//!
//! - tag (group, element), then in explicit VR a two-letter VR and a 16-bit length,
//!   or for OB, OD, OF, OL, OV, OW, SQ, SV, UC, UN, UR, UT, UV two reserved bytes
//!   and a 32-bit length; in implicit VR always a 32-bit length;
//! - items `(FFFE,E000)` and the item and sequence delimiters `(FFFE,E00D)`,
//!   `(FFFE,E0DD)` carry no VR in either encoding;
//! - the length `FFFFFFFF` is undefined: a sequence (or encapsulated pixel data)
//!   whose items run to a sequence delimiter, or an item that runs to an item
//!   delimiter.
//!
//! A defined length must fit in what remains of its container (the file, or the
//! enclosing item or sequence), so no value can claim more than the file holds; the
//! items of sequences are walked too, so the check reaches every nesting level. Nesting deeper than [`MAX_DEPTH`] is refused.
//! The file meta group is explicit VR little endian; its transfer syntax decides the
//! rest: implicit VR little endian, explicit VR big endian, or explicit VR little
//! endian (every other syntax, encapsulated ones included). Deflated data sets
//! cannot be walked without inflating them and are refused here.

use std::path::Path;

use crate::VolumeError;

/// Deeper nesting of sequences and items than any real file has.
pub const MAX_DEPTH: usize = 64;

const ITEM: (u16, u16) = (0xFFFE, 0xE000);
const ITEM_END: (u16, u16) = (0xFFFE, 0xE00D);
const SEQUENCE_END: (u16, u16) = (0xFFFE, 0xE0DD);
const PIXEL_DATA: (u16, u16) = (0x7FE0, 0x0010);
const UNDEFINED: u32 = 0xFFFF_FFFF;

/// What the items of a sequence hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Contents {
    /// Nested data sets, in this encoding.
    DataSets(Encoding),
    /// Encapsulated pixel data: offset table and compressed fragments.
    Fragments,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    ExplicitLittle,
    ImplicitLittle,
    ExplicitBig,
}

struct Walker<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
}

/// One element header.
struct Header {
    tag: (u16, u16),
    vr: Option<[u8; 2]>,
    length: u32,
}

type Fault = String;

impl Walker<'_> {
    fn take<const N: usize>(&mut self, end: usize) -> Result<[u8; N], Fault> {
        if self.pos + N > end {
            return Err(format!("element header cut off at byte {}", self.pos));
        }
        let out = self.bytes[self.pos..self.pos + N]
            .try_into()
            .expect("N bytes");
        self.pos += N;
        Ok(out)
    }

    fn u16(&mut self, end: usize) -> Result<u16, Fault> {
        let b = self.take::<2>(end)?;
        Ok(match self.encoding {
            Encoding::ExplicitBig => u16::from_be_bytes(b),
            _ => u16::from_le_bytes(b),
        })
    }

    fn u32(&mut self, end: usize) -> Result<u32, Fault> {
        let b = self.take::<4>(end)?;
        Ok(match self.encoding {
            Encoding::ExplicitBig => u32::from_be_bytes(b),
            _ => u32::from_le_bytes(b),
        })
    }

    fn header(&mut self, end: usize) -> Result<Header, Fault> {
        let tag = (self.u16(end)?, self.u16(end)?);
        if tag.0 == 0xFFFE {
            return Ok(Header {
                tag,
                vr: None,
                length: self.u32(end)?,
            });
        }
        if self.encoding == Encoding::ImplicitLittle {
            return Ok(Header {
                tag,
                vr: None,
                length: self.u32(end)?,
            });
        }
        let vr = self.take::<2>(end)?;
        let long = matches!(
            &vr,
            b"OB"
                | b"OD"
                | b"OF"
                | b"OL"
                | b"OV"
                | b"OW"
                | b"SQ"
                | b"SV"
                | b"UC"
                | b"UN"
                | b"UR"
                | b"UT"
                | b"UV"
        );
        let length = if long {
            self.take::<2>(end)?;
            self.u32(end)?
        } else {
            u32::from(self.u16(end)?)
        };
        Ok(Header {
            tag,
            vr: Some(vr),
            length,
        })
    }

    /// The end of a defined-length value starting here, if it fits before `end`.
    fn value_end(&self, header: &Header, end: usize) -> Result<usize, Fault> {
        let value_end = self.pos as u64 + u64::from(header.length);
        if value_end > end as u64 {
            return Err(format!(
                "element ({:04X},{:04X}) at byte {} declares {} bytes, {} remain",
                header.tag.0,
                header.tag.1,
                self.pos,
                header.length,
                end - self.pos
            ));
        }
        Ok(value_end as usize)
    }

    /// Elements until `end` or, with `until`, until that delimiter.
    fn elements(
        &mut self,
        end: usize,
        until: Option<(u16, u16)>,
        depth: usize,
    ) -> Result<(), Fault> {
        if depth > MAX_DEPTH {
            return Err(format!("sequences nested deeper than {MAX_DEPTH}"));
        }
        while self.pos < end {
            let header = self.header(end)?;
            if Some(header.tag) == until {
                return Ok(());
            }
            if header.tag == ITEM_END || header.tag == SEQUENCE_END {
                return Err(format!(
                    "unexpected delimiter ({:04X},{:04X}) at byte {}",
                    header.tag.0,
                    header.tag.1,
                    self.pos - 8
                ));
            }
            if header.length == UNDEFINED {
                let contents = match header.vr {
                    Some(vr) if &vr == b"SQ" => Contents::DataSets(self.encoding),
                    // Undefined-length UN: a sequence encoded in implicit VR (PS3.5 §6.2.2).
                    Some(vr) if &vr == b"UN" => Contents::DataSets(Encoding::ImplicitLittle),
                    None if header.tag != PIXEL_DATA => Contents::DataSets(self.encoding),
                    _ => Contents::Fragments,
                };
                self.items(end, None, contents, depth + 1)?;
                continue;
            }
            let value_end = self.value_end(&header, end)?;
            // Explicit VR names a defined-length sequence; in implicit VR it is bounded
            // by its length, which is all the check needs.
            if header.vr.is_some_and(|vr| &vr == b"SQ") {
                let contents = Contents::DataSets(self.encoding);
                self.items(value_end, Some(value_end), contents, depth + 1)?;
            }
            self.pos = value_end;
        }
        match until {
            Some(tag) => Err(format!(
                "no delimiter ({:04X},{:04X}) before the end of its container",
                tag.0, tag.1
            )),
            None => Ok(()),
        }
    }

    /// Items of a sequence, to `defined_end` or to the sequence delimiter.
    fn items(
        &mut self,
        end: usize,
        defined_end: Option<usize>,
        contents: Contents,
        depth: usize,
    ) -> Result<(), Fault> {
        if depth > MAX_DEPTH {
            return Err(format!("sequences nested deeper than {MAX_DEPTH}"));
        }
        let outer = self.encoding;
        let result = self.items_in(end, defined_end, contents, depth);
        self.encoding = outer;
        result
    }

    fn items_in(
        &mut self,
        end: usize,
        defined_end: Option<usize>,
        contents: Contents,
        depth: usize,
    ) -> Result<(), Fault> {
        loop {
            if defined_end == Some(self.pos) {
                return Ok(());
            }
            let header = self.header(end)?;
            match header.tag {
                SEQUENCE_END if defined_end.is_none() => return Ok(()),
                ITEM if header.length == UNDEFINED => match contents {
                    Contents::DataSets(encoding) => {
                        self.encoding = encoding;
                        self.elements(end, Some(ITEM_END), depth + 1)?;
                    }
                    Contents::Fragments => {
                        return Err(format!(
                            "pixel data fragment of undefined length at byte {}",
                            self.pos - 8
                        ));
                    }
                },
                ITEM => {
                    let item_end = self.value_end(&header, end)?;
                    if let Contents::DataSets(encoding) = contents {
                        self.encoding = encoding;
                        self.elements(item_end, None, depth + 1)?;
                    }
                    self.pos = item_end;
                }
                tag => {
                    return Err(format!(
                        "({:04X},{:04X}) where a sequence item was expected, at byte {}",
                        tag.0,
                        tag.1,
                        self.pos - 8
                    ));
                }
            }
        }
    }
}

/// Checks every element length of the Part 10 file in `bytes` (preamble included).
pub fn check(path: &Path, bytes: &[u8]) -> Result<(), VolumeError> {
    let fail = |reason: String| VolumeError::header(path, format!("DICOM: {reason}"));
    if bytes.len() < 132 || &bytes[128..132] != b"DICM" {
        return Err(fail("no DICM marker after the 128-byte preamble".into()));
    }
    let mut walker = Walker {
        bytes,
        pos: 132,
        encoding: Encoding::ExplicitLittle,
    };
    let end = bytes.len();
    let mut transfer_syntax = String::new();
    while walker.pos + 4 <= end
        && u16::from_le_bytes([bytes[walker.pos], bytes[walker.pos + 1]]) == 2
    {
        let header = walker.header(end).map_err(&fail)?;
        let value_end = walker.value_end(&header, end).map_err(&fail)?;
        if header.tag == (0x0002, 0x0010) {
            transfer_syntax = String::from_utf8_lossy(&bytes[walker.pos..value_end])
                .trim_end_matches(['\0', ' '])
                .to_owned();
        }
        walker.pos = value_end;
    }
    walker.encoding = match transfer_syntax.as_str() {
        "1.2.840.10008.1.2" => Encoding::ImplicitLittle,
        "1.2.840.10008.1.2.2" => Encoding::ExplicitBig,
        "1.2.840.10008.1.2.1.99" => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: "DICOM deflated transfer syntax".into(),
            });
        }
        _ => Encoding::ExplicitLittle,
    };
    walker.elements(end, None, 0).map_err(fail)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Part 10 file: preamble, meta group with `syntax`, then `body`.
    fn part10(syntax: &str, body: &[u8]) -> Vec<u8> {
        let mut uid = syntax.as_bytes().to_vec();
        if uid.len() % 2 == 1 {
            uid.push(0);
        }
        let mut out = vec![0u8; 128];
        out.extend_from_slice(b"DICM");
        out.extend_from_slice(&[0x02, 0x00, 0x10, 0x00, b'U', b'I']);
        out.extend_from_slice(&(uid.len() as u16).to_le_bytes());
        out.extend_from_slice(&uid);
        out.extend_from_slice(body);
        out
    }

    fn explicit(tag: (u16, u16), vr: &[u8; 2], value: &[u8]) -> Vec<u8> {
        let mut out = [tag.0.to_le_bytes(), tag.1.to_le_bytes()].concat();
        out.extend_from_slice(vr);
        out.extend_from_slice(&(value.len() as u16).to_le_bytes());
        out.extend_from_slice(value);
        out
    }

    fn long(tag: (u16, u16), vr: &[u8; 2], length: u32) -> Vec<u8> {
        let mut out = [tag.0.to_le_bytes(), tag.1.to_le_bytes()].concat();
        out.extend_from_slice(vr);
        out.extend_from_slice(&[0, 0]);
        out.extend_from_slice(&length.to_le_bytes());
        out
    }

    fn delimiter(tag: (u16, u16), length: u32) -> Vec<u8> {
        [
            tag.0.to_le_bytes().as_slice(),
            &tag.1.to_le_bytes(),
            &length.to_le_bytes(),
        ]
        .concat()
    }

    const EXPLICIT: &str = "1.2.840.10008.1.2.1";

    #[test]
    fn well_formed_nested_sequences_pass() {
        // (0008,1115) SQ undefined { item undefined { (0008,1150) UI "1.2" } } then
        // (0028,0010) US 2, then 4 bytes of OW pixel data.
        let mut body = long((0x0008, 0x1115), b"SQ", UNDEFINED);
        body.extend(delimiter(ITEM, UNDEFINED));
        body.extend(explicit((0x0008, 0x1150), b"UI", b"1.2\0"));
        body.extend(delimiter(ITEM_END, 0));
        body.extend(delimiter(SEQUENCE_END, 0));
        body.extend(explicit((0x0028, 0x0010), b"US", &2u16.to_le_bytes()));
        body.extend(long((0x7FE0, 0x0010), b"OW", 4));
        body.extend([1, 2, 3, 4]);
        check(Path::new("ok.dcm"), &part10(EXPLICIT, &body)).unwrap();
    }

    #[test]
    fn a_forged_length_is_refused_before_allocation() {
        let mut body = long((0x7FE0, 0x0010), b"OW", 0xFFFF_FF00);
        body.extend([0; 16]);
        let e = check(Path::new("forged.dcm"), &part10(EXPLICIT, &body)).unwrap_err();
        assert!(e.to_string().contains("(7FE0,0010)"), "{e}");
        assert!(e.to_string().contains("forged.dcm"), "{e}");
    }

    #[test]
    fn a_forged_length_inside_an_item_is_refused() {
        // The item's length fits the file, its element's does not fit the item.
        let inner = explicit((0x0008, 0x1150), b"UI", b"1.2\0");
        let mut forged = inner.clone();
        forged[6..8].copy_from_slice(&200u16.to_le_bytes());
        let mut body = long((0x0008, 0x1115), b"SQ", UNDEFINED);
        body.extend(delimiter(ITEM, forged.len() as u32));
        body.extend(&forged);
        body.extend(delimiter(SEQUENCE_END, 0));
        body.extend([0; 256]);
        let e = check(Path::new("item.dcm"), &part10(EXPLICIT, &body)).unwrap_err();
        assert!(e.to_string().contains("(0008,1150)"), "{e}");
    }

    #[test]
    fn implicit_vr_and_unterminated_sequences() {
        // Implicit VR: (0010,0010) with a 32-bit length, no VR.
        let mut body = [0x10u16.to_le_bytes(), 0x10u16.to_le_bytes()].concat();
        body.extend(4u32.to_le_bytes());
        body.extend(b"AB^C");
        check(Path::new("i.dcm"), &part10("1.2.840.10008.1.2", &body)).unwrap();
        body.extend(delimiter((0x0008, 0x1115), UNDEFINED));
        body.extend(delimiter(ITEM, 0));
        let e = check(Path::new("i.dcm"), &part10("1.2.840.10008.1.2", &body)).unwrap_err();
        assert!(e.to_string().contains("cut off"), "{e}");
    }

    #[test]
    fn deep_nesting_is_refused() {
        let mut body = Vec::new();
        for _ in 0..100 {
            body.extend(long((0x0008, 0x1115), b"SQ", UNDEFINED));
            body.extend(delimiter(ITEM, UNDEFINED));
        }
        let e = check(Path::new("deep.dcm"), &part10(EXPLICIT, &body)).unwrap_err();
        assert!(e.to_string().contains("nested"), "{e}");
    }
}
