//! Bounded reading of possibly gzip-compressed voxel payloads.
//!
//! A header may claim any size. Before allocating we compare the claim with the
//! most the input can produce: the remaining length of a plain file, or, for gzip,
//! the compressed length times deflate's maximum expansion (1032:1).

use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use flate2::read::{MultiGzDecoder, ZlibDecoder};

use crate::VolumeError;

/// Deflate can expand at most ~1032x; a bit of slack covers gzip framing.
const MAX_DEFLATE_RATIO: u64 = 1032;
const GZIP_SLACK: u64 = 1 << 16;

/// How the voxel bytes are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// gzip if the data starts with its magic bytes, else raw.
    Auto,
    Raw,
    Gzip,
    /// A zlib stream (MetaImage `.zraw`), read to its end whatever size a header claims.
    Zlib,
}

pub(crate) struct Payload<'a> {
    path: PathBuf,
    reader: Box<dyn Read + 'a>,
    /// The most bytes still obtainable from `reader`.
    bound: u64,
    /// Whether the bound is exact (plain data) or an upper limit (gzip).
    exact: bool,
}

fn is_gzip(head: &[u8]) -> bool {
    head.len() >= 2 && head[0] == 0x1f && head[1] == 0x8b
}

impl<'a> Payload<'a> {
    fn wrap<R: Read + 'a>(
        path: &Path,
        head: &[u8],
        reader: R,
        len: u64,
        encoding: Encoding,
    ) -> Self {
        let encoding = match encoding {
            Encoding::Auto if is_gzip(head) => Encoding::Gzip,
            Encoding::Auto => Encoding::Raw,
            e => e,
        };
        let compressed_bound = len.saturating_mul(MAX_DEFLATE_RATIO) + GZIP_SLACK;
        let (reader, bound, exact): (Box<dyn Read + 'a>, u64, bool) = match encoding {
            Encoding::Gzip => (
                Box::new(MultiGzDecoder::new(BufReader::new(reader))),
                compressed_bound,
                false,
            ),
            Encoding::Zlib => (
                Box::new(ZlibDecoder::new(BufReader::new(reader))),
                compressed_bound,
                false,
            ),
            _ => (Box::new(BufReader::new(reader)), len, true),
        };
        Self {
            path: path.to_owned(),
            reader,
            bound,
            exact,
        }
    }

    pub(crate) fn from_bytes(path: &Path, bytes: &'a [u8], encoding: Encoding) -> Self {
        Self::wrap(path, bytes, bytes, bytes.len() as u64, encoding)
    }

    /// Like [`Payload::from_bytes`] for bytes it owns.
    pub(crate) fn from_owned(path: &Path, bytes: Vec<u8>, encoding: Encoding) -> Payload<'static> {
        let len = bytes.len() as u64;
        let head: Vec<u8> = bytes.iter().take(2).copied().collect();
        Payload::wrap(path, &head, std::io::Cursor::new(bytes), len, encoding)
    }

    pub(crate) fn open(path: &Path) -> Result<Payload<'static>, VolumeError> {
        Payload::open_at(path, 0, Encoding::Auto)
    }

    /// Opens `path` with the voxel stream starting `offset` bytes in.
    pub(crate) fn open_at(
        path: &Path,
        offset: u64,
        encoding: Encoding,
    ) -> Result<Payload<'static>, VolumeError> {
        use std::io::{Seek, SeekFrom};
        let mut file = std::fs::File::open(path).map_err(|e| VolumeError::io(path, e))?;
        let len = file.metadata().map_err(|e| VolumeError::io(path, e))?.len();
        if offset > len {
            return Err(VolumeError::Truncated {
                path: path.to_owned(),
                expected: offset,
                found: len,
            });
        }
        file.seek(SeekFrom::Start(offset))
            .map_err(|e| VolumeError::io(path, e))?;
        let mut head = [0u8; 2];
        let n = read_up_to(&mut file, &mut head).map_err(|e| VolumeError::io(path, e))?;
        let counted_file = crate::progress::counted(file, offset + n as u64, len);
        let reader = std::io::Cursor::new(head[..n].to_vec()).chain(counted_file);
        Ok(Payload::wrap(
            path,
            &head[..n],
            reader,
            len - offset,
            encoding,
        ))
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Reads exactly `n` bytes, refusing claims the input cannot satisfy.
    pub(crate) fn read_vec(&mut self, n: u64) -> Result<Vec<u8>, VolumeError> {
        if n > self.bound {
            return Err(if self.exact {
                VolumeError::Truncated {
                    path: self.path.clone(),
                    expected: n,
                    found: self.bound,
                }
            } else {
                VolumeError::ImplausibleSize {
                    path: self.path.clone(),
                    claimed: n,
                    limit: self.bound,
                }
            });
        }
        let cap = usize::try_from(n).map_err(|_| VolumeError::ImplausibleSize {
            path: self.path.clone(),
            claimed: n,
            limit: usize::MAX as u64,
        })?;
        let mut out = Vec::new();
        out.try_reserve_exact(cap)
            .map_err(|_| VolumeError::ImplausibleSize {
                path: self.path.clone(),
                claimed: n,
                limit: self.bound,
            })?;
        let got = (&mut self.reader)
            .take(n)
            .read_to_end(&mut out)
            .map_err(|e| VolumeError::io(&self.path, e))?;
        if (got as u64) < n {
            return Err(VolumeError::Truncated {
                path: self.path.clone(),
                expected: n,
                found: got as u64,
            });
        }
        self.bound -= n;
        Ok(out)
    }

    /// Reads everything left, refusing to go past `limit` bytes.
    pub(crate) fn read_to_end_bounded(&mut self, limit: u64) -> Result<Vec<u8>, VolumeError> {
        let mut out = Vec::new();
        let got = (&mut self.reader)
            .take(limit.min(self.bound))
            .read_to_end(&mut out)
            .map_err(|e| VolumeError::io(&self.path, e))?;
        self.bound -= got as u64;
        Ok(out)
    }

    /// Discards `n` bytes (e.g. up to a header's data offset).
    pub(crate) fn skip(&mut self, n: u64) -> Result<(), VolumeError> {
        if n > self.bound {
            return Err(VolumeError::Truncated {
                path: self.path.clone(),
                expected: n,
                found: self.bound,
            });
        }
        let got = std::io::copy(&mut (&mut self.reader).take(n), &mut std::io::sink())
            .map_err(|e| VolumeError::io(&self.path, e))?;
        if got < n {
            return Err(VolumeError::Truncated {
                path: self.path.clone(),
                expected: n,
                found: got,
            });
        }
        self.bound -= n;
        Ok(())
    }
}

fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match r.read(&mut buf[filled..])? {
            0 => break,
            n => filled += n,
        }
    }
    Ok(filled)
}
