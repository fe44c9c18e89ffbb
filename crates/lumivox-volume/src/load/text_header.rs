//! Shared reading of the text headers of NRRD and MetaImage files.

use std::io::Read;
use std::path::Path;

use crate::VolumeError;

/// Headers longer than this are refused (real ones are a few hundred bytes).
pub(crate) const MAX_HEADER_BYTES: usize = 1 << 20;

/// The first bytes of a file, up to [`MAX_HEADER_BYTES`].
pub(crate) fn read_head(path: &Path) -> Result<Vec<u8>, VolumeError> {
    let file = std::fs::File::open(path).map_err(|e| VolumeError::io(path, e))?;
    let mut head = Vec::new();
    file.take(MAX_HEADER_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|e| VolumeError::io(path, e))?;
    Ok(head)
}

/// A header line split at its first `separator`, both sides trimmed.
pub(crate) fn key_value<'a>(line: &'a str, separator: &str) -> Option<(&'a str, &'a str)> {
    let (k, v) = line.split_once(separator)?;
    Some((k.trim(), v.trim()))
}

/// Parses whitespace-separated numbers, naming the field in errors.
pub(crate) fn numbers<T: std::str::FromStr>(
    path: &Path,
    field: &str,
    text: &str,
) -> Result<Vec<T>, VolumeError> {
    text.split_whitespace()
        .map(|t| {
            t.parse::<T>()
                .map_err(|_| VolumeError::header(path, format!("{field}: {t:?} is not a number")))
        })
        .collect()
}

/// Exactly `n` numbers.
pub(crate) fn exactly<T: std::str::FromStr + Copy, const N: usize>(
    path: &Path,
    field: &str,
    text: &str,
) -> Result<[T; N], VolumeError> {
    let v = numbers::<T>(path, field, text)?;
    <[T; N]>::try_from(v.as_slice()).map_err(|_| {
        VolumeError::header(
            path,
            format!("{field}: expected {N} values, found {}", v.len()),
        )
    })
}
