//! Decompression of one Blosc (version 1 format) frame, as NanoVDB writes them.
//!
//! Frame: a 16-byte header `[version, versionlz, flags, typesize, nbytes: u32,
//! blocksize: u32, cbytes: u32]`, then (unless the data is stored as-is, flag 0x02)
//! one u32 start offset per block. A block of `bsize` bytes is split into
//! `typesize` streams when splitting is allowed (flag 0x10 clear, typesize ≤ 16,
//! `bsize / typesize ≥ 128`, not the leftover block); each stream is an i32 size
//! and an LZ4 block (or the raw bytes when the size equals the stream's length).
//! Byte-shuffled blocks (flag 0x01) are un-shuffled afterwards. LZ4 itself is the
//! lz4_flex crate's. Every size is checked against the frame before it is used.

const HEADER: usize = 16;
const FLAG_SHUFFLE: u8 = 0x01;
const FLAG_MEMCPYED: u8 = 0x02;
const FLAG_BITSHUFFLE: u8 = 0x04;
const FLAG_DONT_SPLIT: u8 = 0x10;
const LZ4: u8 = 1;

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes(s.try_into().expect("4")))
        .ok_or_else(|| format!("frame truncated at byte {at}"))
}

/// Decompresses a whole frame; `limit` bounds the announced size.
pub(crate) fn decompress(frame: &[u8], limit: usize) -> Result<Vec<u8>, String> {
    if frame.len() < HEADER {
        return Err("frame shorter than its header".into());
    }
    let (flags, typesize) = (frame[2], frame[3].max(1) as usize);
    let nbytes = u32_at(frame, 4)? as usize;
    let blocksize = u32_at(frame, 8)? as usize;
    let cbytes = u32_at(frame, 12)? as usize;
    if nbytes > limit {
        return Err(format!(
            "announces {nbytes} bytes, more than the {limit} expected"
        ));
    }
    if cbytes > frame.len() {
        return Err(format!(
            "announces {cbytes} compressed bytes, the frame has {}",
            frame.len()
        ));
    }
    if flags & FLAG_MEMCPYED != 0 {
        return frame
            .get(HEADER..HEADER + nbytes)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| "stored frame truncated".into());
    }
    if flags & FLAG_BITSHUFFLE != 0 {
        return Err("bit-shuffled Blosc frames are not supported".into());
    }
    if (flags >> 5) != LZ4 {
        return Err(format!(
            "Blosc codec {} is not supported (LZ4 only)",
            flags >> 5
        ));
    }
    if blocksize == 0 || nbytes == 0 {
        return Ok(Vec::new());
    }
    let nblocks = nbytes.div_ceil(blocksize);
    if HEADER + 4 * nblocks > frame.len() {
        return Err(format!("{nblocks} block offsets do not fit in the frame"));
    }
    let mut out = vec![0u8; nbytes];
    // A block never holds more than the whole output (nbytes is already bounded).
    let mut scratch = vec![0u8; blocksize.min(nbytes)];
    for b in 0..nblocks {
        let start = u32_at(frame, HEADER + 4 * b)? as usize;
        let bsize = blocksize.min(nbytes - b * blocksize);
        let leftover = bsize < blocksize;
        let split =
            flags & FLAG_DONT_SPLIT == 0 && typesize <= 16 && bsize / typesize >= 128 && !leftover;
        let nstreams = if split { typesize } else { 1 };
        let stream_len = bsize / nstreams;
        let mut pos = start;
        let dest = &mut scratch[..bsize];
        for s in 0..nstreams {
            let csize = i32::from_le_bytes(
                frame
                    .get(pos..pos + 4)
                    .ok_or("block truncated")?
                    .try_into()
                    .expect("4"),
            );
            pos += 4;
            let csize = usize::try_from(csize).map_err(|_| "negative stream size")?;
            let src = frame.get(pos..pos + csize).ok_or("stream truncated")?;
            let dst = &mut dest[s * stream_len..(s + 1) * stream_len];
            if csize == stream_len {
                dst.copy_from_slice(src);
            } else {
                let n =
                    lz4_flex::block::decompress_into(src, dst).map_err(|e| format!("LZ4: {e}"))?;
                if n != stream_len {
                    return Err(format!("LZ4 stream gave {n} bytes, {stream_len} expected"));
                }
            }
            pos += csize;
        }
        let target = &mut out[b * blocksize..b * blocksize + bsize];
        if flags & FLAG_SHUFFLE != 0 && typesize > 1 {
            unshuffle(dest, target, typesize);
        } else {
            target.copy_from_slice(dest);
        }
    }
    Ok(out)
}

/// Byte un-shuffle: `src` holds every element's byte 0, then every byte 1, ...
fn unshuffle(src: &[u8], dst: &mut [u8], typesize: usize) {
    let n = src.len() / typesize;
    for i in 0..n {
        for j in 0..typesize {
            dst[i * typesize + j] = src[j * n + i];
        }
    }
    let done = n * typesize;
    dst[done..].copy_from_slice(&src[done..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_frames_and_shuffle() {
        let mut f = vec![2, 1, FLAG_MEMCPYED, 1];
        f.extend_from_slice(&4u32.to_le_bytes());
        f.extend_from_slice(&4u32.to_le_bytes());
        f.extend_from_slice(&20u32.to_le_bytes());
        f.extend_from_slice(&[9, 8, 7, 6]);
        assert_eq!(decompress(&f, 100).unwrap(), [9, 8, 7, 6]);
        assert!(decompress(&f, 3).is_err(), "the limit is enforced");
        let mut out = [0u8; 8];
        unshuffle(&[1, 3, 2, 4, 10, 30, 20, 40], &mut out, 4);
        assert_eq!(out, [1, 2, 10, 20, 3, 4, 30, 40]);
    }

    #[test]
    fn lz4_block_round_trip_through_a_frame() {
        let payload: Vec<u8> = (0..1000u32).flat_map(|i| (i % 17).to_le_bytes()).collect();
        // One block, not split (flag 0x10), not shuffled, LZ4 (codec 1 in bits 5..7).
        let compressed = lz4_flex::block::compress(&payload);
        let mut f = vec![2, 1, FLAG_DONT_SPLIT | (LZ4 << 5), 4];
        f.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        f.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        let total = 16 + 4 + 4 + compressed.len();
        f.extend_from_slice(&(total as u32).to_le_bytes());
        f.extend_from_slice(&20u32.to_le_bytes());
        f.extend_from_slice(&(compressed.len() as i32).to_le_bytes());
        f.extend_from_slice(&compressed);
        assert_eq!(decompress(&f, 1 << 20).unwrap(), payload);
        assert!(decompress(&f[..f.len() - 5], 1 << 20).is_err());
    }
}
