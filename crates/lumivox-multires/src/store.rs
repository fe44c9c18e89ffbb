//! The brick store: a multiresolution volume on disk, so that a renderer reads
//! only the block summaries up front and then only the levels it selects
//! (tutorial, "Out-of-Core Data Management": few large reads, precomputed levels).
//!
//! A store is a directory:
//!
//! - `store.json`: the header. It holds the format and version, the voxel dims, the
//!   value range the blocks are normalised over, `world_from_voxel`, the
//!   compression (`none`, `lz4` or `zstd`) and the value summary (data range and a
//!   4096-bin histogram) that value ranges resolve against.
//! - `summary.bin`: per block in index order (x fastest), its mean, voxel count,
//!   value range, 32-bin histogram and per level the values shown per bin; 782
//!   bytes per block, little-endian.
//! - `level0.bin` … `level4.bin`: per level, every block's samples (16-bit,
//!   x fastest) one after another in index order, so a row of blocks is one
//!   contiguous read. Each block is compressed on its own when asked: lz4 (fast
//!   to decode) or zstd (level 3; smaller).
//! - `level0.idx` … `level4.idx`: per level, the byte offset of every block in its
//!   `.bin` and the file's end (u64 each).
//! - with precomputed gradients (the header's `gradients` names their filter,
//!   `central` or `sobel`): `gradient0.bin` … `gradient4.bin` and their `.idx`,
//!   per sample of the level files its gradient ∇s per voxel as three half floats
//!   (`crate::blocks` has the definition), blocks compressed as the values are.
//!
//! Every size is checked against the header before anything is allocated. A store
//! whose files disagree is an error that names the file, never a panic.

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use glam::Mat4;
use lumivox_scene::{GradientFilter, VolumeGeometry};
use lumivox_volume::Histogram;
use lumivox_volume::ValueSummary;
use serde::{Deserialize, Serialize};

use crate::MultiresError;
use crate::blocks::BlockSource;
use crate::blocks::{BINS, BLOCK_EDGE, Block, LEVELS, MultiresVolume, level_voxels};

pub const FORMAT: &str = "lumivox-bricks";
pub const VERSION: u32 = 1;
/// zstd's compression level: its default, a balance of speed and size.
const ZSTD_LEVEL: i32 = 3;
/// Bytes of one block's record in `summary.bin`.
pub const SUMMARY_RECORD: usize = 2 + 4 + 4 + 4 + 4 * BINS + 4 * BINS * LEVELS;
/// Bins of the stored value histogram.
const HISTOGRAM_BINS: usize = ValueSummary::BINS;
/// The largest dims a store may declare per axis (about a million voxels).
const MAX_DIM: u32 = 1 << 20;
/// The most blocks a store may hold (block indices are u32).
const MAX_BLOCKS: u64 = u32::MAX as u64;

/// Blocks of a volume of `dims`, if it is a size a store may have.
fn block_count(dims: [u32; 3]) -> Option<u64> {
    if dims.iter().any(|&d| d == 0 || d > MAX_DIM) {
        return None;
    }
    let n = grid_of(dims).iter().map(|&g| u64::from(g)).product::<u64>();
    (n <= MAX_BLOCKS).then_some(n)
}

fn bad_dims(dims: [u32; 3]) -> String {
    format!("dims {dims:?}: each must be in 1..={MAX_DIM}, and the blocks at most {MAX_BLOCKS}")
}

fn valid_range(r: [f64; 2]) -> bool {
    r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn format_error(path: &Path, message: impl Into<String>) -> StoreError {
    StoreError::Format {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// How a store is written: its compression, and the filter of its precomputed
/// gradients (none by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StoreOptions {
    pub compression: Compression,
    pub gradients: Option<GradientFilter>,
}

impl From<Compression> for StoreOptions {
    fn from(compression: Compression) -> Self {
        Self {
            compression,
            gradients: None,
        }
    }
}

/// How each block's samples are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    #[default]
    None,
    Lz4,
    Zstd,
}

impl std::fmt::Display for Compression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::None => "none",
            Self::Lz4 => "lz4",
            Self::Zstd => "zstd",
        })
    }
}

impl std::str::FromStr for Compression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(Self::None),
            "lz4" => Ok(Self::Lz4),
            "zstd" => Ok(Self::Zstd),
            _ => Err(format!("unknown compression {s:?} (none, lz4, zstd)")),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    version: u32,
    dims: [u32; 3],
    value_range: [f64; 2],
    /// Column-major.
    world_from_voxel: [f32; 16],
    compression: Compression,
    default_range: [f64; 2],
    data_range: [f64; 2],
    histogram_range: [f64; 2],
    histogram: Vec<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gradients: Option<GradientFilter>,
}

fn grid_of(dims: [u32; 3]) -> [u32; 3] {
    dims.map(|n| n.div_ceil(BLOCK_EDGE))
}

#[cfg(test)]
fn level_path(dir: &Path, l: usize, ext: &str) -> PathBuf {
    Channel::Values.path(dir, l, ext)
}

/// The two kinds of per-level files: values and gradients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channel {
    Values,
    Gradients,
}

impl Channel {
    fn path(self, dir: &Path, l: usize, ext: &str) -> PathBuf {
        match self {
            Self::Values => dir.join(format!("level{l}.{ext}")),
            Self::Gradients => dir.join(format!("gradient{l}.{ext}")),
        }
    }

    /// Bytes of one sample, uncompressed.
    fn sample_bytes(self) -> usize {
        match self {
            Self::Values => 2,
            Self::Gradients => 6,
        }
    }
}

/// One channel's level files while they are written.
#[derive(Debug)]
struct LevelWriters {
    channel: Channel,
    files: Vec<BufWriter<File>>,
    offsets: [Vec<u64>; LEVELS],
}

impl LevelWriters {
    fn create(dir: &Path, channel: Channel) -> Result<Self, StoreError> {
        let files = (0..LEVELS)
            .map(|l| {
                let path = channel.path(dir, l, "bin");
                File::create(&path)
                    .map(BufWriter::new)
                    .map_err(|e| StoreError::Io { path, source: e })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            channel,
            files,
            offsets: std::array::from_fn(|_| vec![0]),
        })
    }

    /// Appends one block's level `l` (raw little-endian bytes); returns the bytes
    /// written.
    fn append(
        &mut self,
        dir: &Path,
        l: usize,
        raw: Vec<u8>,
        compression: Compression,
    ) -> Result<u64, StoreError> {
        let path = self.channel.path(dir, l, "bin");
        let bytes = match compression {
            Compression::None => raw,
            Compression::Lz4 => lz4_flex::block::compress(&raw),
            Compression::Zstd => zstd::bulk::compress(&raw, ZSTD_LEVEL).map_err(io(&path))?,
        };
        self.files[l].write_all(&bytes).map_err(io(&path))?;
        let end = self.offsets[l].last().copied().unwrap_or(0) + bytes.len() as u64;
        self.offsets[l].push(end);
        Ok(bytes.len() as u64)
    }

    /// Writes the offsets and flushes the level files.
    fn finish(mut self, dir: &Path) -> Result<(), StoreError> {
        for (l, offsets) in self.offsets.iter().enumerate() {
            let path = self.channel.path(dir, l, "idx");
            let bytes: Vec<u8> = offsets.iter().flat_map(|o| o.to_le_bytes()).collect();
            std::fs::write(&path, bytes).map_err(io(&path))?;
            self.files[l]
                .flush()
                .map_err(io(&self.channel.path(dir, l, "bin")))?;
        }
        Ok(())
    }
}

/// Whether `path` is a brick store (a directory with a `store.json`).
pub fn is_store(path: &Path) -> bool {
    path.is_dir() && path.join("store.json").is_file()
}

/// Writes a store block by block, in index order, never holding the volume.
#[derive(Debug)]
pub struct StoreWriter {
    dir: PathBuf,
    dims: [u32; 3],
    value_range: [f64; 2],
    world_from_voxel: Mat4,
    compression: Compression,
    gradient_filter: Option<GradientFilter>,
    values: LevelWriters,
    gradients: Option<LevelWriters>,
    summary: BufWriter<File>,
    next_block: usize,
    histogram: Vec<u64>,
    data_range: [f64; 2],
    /// Bytes written to the level files.
    pub bytes_written: u64,
}

impl StoreWriter {
    /// Creates `dir` (if needed) and the store's files for a volume of `dims` voxels
    /// whose blocks hold values normalised over `value_range`; with
    /// `options.gradients`, every block added must carry its gradients.
    pub fn create(
        dir: &Path,
        dims: [u32; 3],
        value_range: [f64; 2],
        world_from_voxel: Mat4,
        options: impl Into<StoreOptions>,
    ) -> Result<Self, StoreError> {
        let options = options.into();
        if block_count(dims).is_none() {
            return Err(format_error(dir, bad_dims(dims)));
        }
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let summary_path = dir.join("summary.bin");
        let summary = File::create(&summary_path)
            .map(BufWriter::new)
            .map_err(io(&summary_path))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            dims,
            value_range,
            world_from_voxel,
            compression: options.compression,
            gradient_filter: options.gradients,
            values: LevelWriters::create(dir, Channel::Values)?,
            gradients: options
                .gradients
                .map(|_| LevelWriters::create(dir, Channel::Gradients))
                .transpose()?,
            summary,
            next_block: 0,
            histogram: vec![0; HISTOGRAM_BINS],
            data_range: [f64::INFINITY, f64::NEG_INFINITY],
            bytes_written: 0,
        })
    }

    /// Appends the next block (index order) with all its levels.
    pub fn add(&mut self, block: &Block) -> Result<(), StoreError> {
        let grid = grid_of(self.dims);
        let i = self.next_block as u32;
        if self.gradients.is_some() && block.gradients.len() != block.values.len() {
            return Err(format_error(
                &self.dir,
                format!(
                    "block {i} has no gradients, and the store is written with them \
                     (build its blocks with gradients)"
                ),
            ));
        }
        let b = [
            i % grid[0],
            (i / grid[0]) % grid[1],
            i / (grid[0] * grid[1]),
        ];
        // The value histogram over the voxels inside the volume.
        let e = BLOCK_EDGE;
        for z in 0..e {
            for y in 0..e {
                for x in 0..e {
                    let v = [b[0] * e + x, b[1] * e + y, b[2] * e + z];
                    if (0..3).all(|a| v[a] < self.dims[a]) {
                        let s = f64::from(block.values[(x + e * (y + e * z)) as usize]) / 65535.0;
                        let bin = ((s * HISTOGRAM_BINS as f64) as usize).min(HISTOGRAM_BINS - 1);
                        self.histogram[bin] += 1;
                    }
                }
            }
        }
        let [lo, hi] = self.value_range;
        for s in [block.min, block.max] {
            let data = lo + f64::from(s) * (hi - lo);
            self.data_range = [self.data_range[0].min(data), self.data_range[1].max(data)];
        }
        for l in 0..LEVELS {
            let range = crate::blocks::level_offset(l)..crate::blocks::level_offset(l + 1);
            let raw = block.values[range.clone()]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            self.bytes_written += self.values.append(&self.dir, l, raw, self.compression)?;
            if let Some(gradients) = &mut self.gradients {
                let raw = block.gradients[range]
                    .iter()
                    .flatten()
                    .flat_map(|v| v.to_le_bytes())
                    .collect();
                self.bytes_written += gradients.append(&self.dir, l, raw, self.compression)?;
            }
        }
        let mut record = Vec::with_capacity(SUMMARY_RECORD);
        record.extend(block.mean.to_le_bytes());
        record.extend(block.count.to_le_bytes());
        record.extend(block.min.to_le_bytes());
        record.extend(block.max.to_le_bytes());
        for h in block.histogram {
            record.extend(h.to_le_bytes());
        }
        for level in &block.shown {
            for s in level {
                record.extend(s.to_le_bytes());
            }
        }
        let path = self.dir.join("summary.bin");
        self.summary.write_all(&record).map_err(io(&path))?;
        self.next_block += 1;
        Ok(())
    }

    /// Builds (in parallel) and appends the next z-slab of blocks, `bz`, of a
    /// volume whose normalised value at voxel (x, y, z) is `value(x, y, z)`.
    pub fn add_slab(
        &mut self,
        bz: u32,
        value: &(dyn Fn(u32, u32, u32) -> f64 + Sync),
    ) -> Result<(), StoreError> {
        use rayon::prelude::*;
        let grid = grid_of(self.dims);
        let blocks: Vec<Block> = (0..grid[0] * grid[1])
            .into_par_iter()
            .map(|i| {
                let b = [i % grid[0], i / grid[0], bz];
                crate::blocks::build_block(self.dims, b, self.gradient_filter, value)
            })
            .collect();
        for block in &blocks {
            self.add(block)?;
        }
        Ok(())
    }

    /// Writes the offsets and the header once every block was added.
    pub fn finish(mut self) -> Result<(), StoreError> {
        let grid = grid_of(self.dims);
        let count = (grid[0] * grid[1] * grid[2]) as usize;
        if self.next_block != count {
            return Err(format_error(
                &self.dir,
                format!("{} of {count} blocks were written", self.next_block),
            ));
        }
        self.values.finish(&self.dir)?;
        if let Some(gradients) = self.gradients {
            gradients.finish(&self.dir)?;
        }
        let summary_path = self.dir.join("summary.bin");
        self.summary.flush().map_err(io(&summary_path))?;
        let header = Header {
            format: FORMAT.into(),
            version: VERSION,
            dims: self.dims,
            value_range: self.value_range,
            world_from_voxel: self.world_from_voxel.to_cols_array(),
            compression: self.compression,
            default_range: self.value_range,
            data_range: self.data_range,
            histogram_range: [0.0, 1.0],
            histogram: self.histogram,
            gradients: self.gradient_filter,
        };
        let path = self.dir.join("store.json");
        let text = serde_json::to_string_pretty(&header).expect("a header serialises");
        std::fs::write(&path, text).map_err(io(&path))
    }
}

/// Writes `volume` (with its levels in memory, and its gradients if it has them)
/// as a store in `dir`.
pub fn write(
    dir: &Path,
    volume: &MultiresVolume,
    compression: Compression,
) -> Result<u64, StoreError> {
    let options = StoreOptions {
        compression,
        gradients: volume.gradients,
    };
    let mut w = StoreWriter::create(
        dir,
        volume.dims,
        volume.value_range,
        volume.world_from_voxel,
        options,
    )?;
    for block in &volume.blocks {
        w.add(block)?;
    }
    let bytes = w.bytes_written;
    w.finish()?;
    Ok(bytes)
}

/// Writes a store for the procedural volume of `dims` voxels whose normalised value
/// at voxel (x, y, z) is `value(x, y, z)` ∈ [0, 1], without ever holding it: one
/// slab of blocks at a time, built in parallel. `progress(done, total)` counts
/// blocks. Returns the bytes of the level files.
pub fn write_procedural(
    dir: &Path,
    dims: [u32; 3],
    value: &(dyn Fn(u32, u32, u32) -> f64 + Sync),
    options: impl Into<StoreOptions>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<u64, StoreError> {
    let mut w = StoreWriter::create(dir, dims, [0.0, 1.0], Mat4::IDENTITY, options)?;
    let grid = grid_of(dims);
    let per_slab = (grid[0] * grid[1]) as usize;
    for z in 0..grid[2] {
        w.add_slab(z, value)?;
        progress(per_slab * (z as usize + 1), per_slab * grid[2] as usize);
    }
    let bytes = w.bytes_written;
    w.finish()?;
    Ok(bytes)
}

/// Writes a store for a volume of `dims` voxels that is read one slab of blocks
/// at a time and never held whole: `read_slab(z0, z1)` gives the voxels
/// [0, nx) × [0, ny) × [z0, z1) (16 slices, fewer at the far face; with gradients
/// one more slice on each side inside the volume, for their differences), which
/// are normalised over `value_range` (data units). `world_from_voxel` places the
/// whole volume. Returns the bytes of the level files.
pub fn write_slabs<E: From<StoreError>>(
    dir: &Path,
    dims: [u32; 3],
    value_range: [f64; 2],
    world_from_voxel: Mat4,
    options: impl Into<StoreOptions>,
    read_slab: &mut dyn FnMut(u32, u32) -> Result<lumivox_volume::Volume, E>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<u64, E> {
    let options = options.into();
    let mut w = StoreWriter::create(dir, dims, value_range, world_from_voxel, options)?;
    let grid = grid_of(dims);
    let per_slab = (grid[0] * grid[1]) as usize;
    let [lo, hi] = value_range;
    let scale = if hi > lo { 1.0 / (hi - lo) } else { 0.0 };
    let apron = u32::from(options.gradients.is_some());
    for bz in 0..grid[2] {
        let z0 = (bz * BLOCK_EDGE).saturating_sub(apron);
        let z1 = ((bz + 1) * BLOCK_EDGE + apron).min(dims[2]);
        let slab = read_slab(z0, z1)?;
        if slab.dims() != [dims[0], dims[1], z1 - z0] || slab.components() != 1 {
            return Err(format_error(
                dir,
                format!(
                    "slab z {z0}..{z1} came with {:?} voxels of {} components, not {:?} of 1",
                    slab.dims(),
                    slab.components(),
                    [dims[0], dims[1], z1 - z0]
                ),
            )
            .into());
        }
        w.add_slab(bz, &|x, y, z| {
            ((slab.get(x, y, z - z0) - lo) * scale).clamp(0.0, 1.0)
        })?;
        progress(per_slab * (bz as usize + 1), per_slab * grid[2] as usize);
    }
    let bytes = w.bytes_written;
    w.finish()?;
    Ok(bytes)
}

/// An open store: reads the levels the atlas asks for.
#[derive(Debug)]
pub struct BrickStore {
    dir: PathBuf,
    compression: Compression,
    values: LevelFiles,
    gradients: Option<LevelFiles>,
    bytes_read: std::sync::atomic::AtomicU64,
}

/// One channel's level files, open for reading, and every block's offsets.
#[derive(Debug)]
struct LevelFiles {
    channel: Channel,
    files: Vec<Mutex<File>>,
    offsets: Vec<Vec<u64>>,
}

impl LevelFiles {
    /// Opens and checks the `.idx` and `.bin` files of every level.
    fn open(
        dir: &Path,
        channel: Channel,
        count: u64,
        compression: Compression,
    ) -> Result<Self, StoreError> {
        let file_len = |path: &Path| std::fs::metadata(path).map(|m| m.len()).map_err(io(path));
        let mut offsets = Vec::new();
        let mut files = Vec::new();
        for l in 0..LEVELS {
            let idx_path = channel.path(dir, l, "idx");
            let bin_path = channel.path(dir, l, "bin");
            if file_len(&idx_path)? != (count + 1) * 8 {
                return Err(format_error(
                    &idx_path,
                    format!("expected {} offsets", count + 1),
                ));
            }
            let bytes = std::fs::read(&idx_path).map_err(io(&idx_path))?;
            let o: Vec<u64> = bytes
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect();
            let raw = (level_voxels(l) * channel.sample_bytes()) as u64;
            let bin_len = file_len(&bin_path)?;
            let consistent = o[0] == 0
                && o.windows(2).all(|w| {
                    w[1] >= w[0]
                        && (compression != Compression::None || w[1] - w[0] == raw)
                        && w[1] - w[0] <= 2 * raw + 64
                })
                && *o.last().expect("count + 1 offsets") == bin_len;
            if !consistent {
                return Err(format_error(
                    &idx_path,
                    format!(
                        "the offsets do not describe {} ({bin_len} bytes)",
                        bin_path.display()
                    ),
                ));
            }
            offsets.push(o);
            files.push(Mutex::new(File::open(&bin_path).map_err(io(&bin_path))?));
        }
        Ok(Self {
            channel,
            files,
            offsets,
        })
    }
}

impl BrickStore {
    /// Opens the store in `dir`: the header and the block summaries are read into
    /// a [`MultiresVolume`] without samples; the samples stay on disk.
    pub fn open(dir: &Path) -> Result<(MultiresVolume, Self), StoreError> {
        let header_path = dir.join("store.json");
        let text = std::fs::read_to_string(&header_path).map_err(io(&header_path))?;
        let h: Header = serde_json::from_str(&text)
            .map_err(|e| format_error(&header_path, format!("not a brick store header: {e}")))?;
        if h.format != FORMAT || h.version != VERSION {
            return Err(format_error(
                &header_path,
                format!(
                    "format {:?} version {} (this build reads {FORMAT:?} version {VERSION})",
                    h.format, h.version
                ),
            ));
        }
        let Some(count) = block_count(h.dims) else {
            return Err(format_error(&header_path, bad_dims(h.dims)));
        };
        if h.histogram.is_empty() || h.histogram.len() > 1 << 20 {
            return Err(format_error(
                &header_path,
                "the value histogram has no or too many bins",
            ));
        }
        let voxels = h.dims.iter().map(|&d| u64::from(d)).product::<u64>();
        let binned = h
            .histogram
            .iter()
            .try_fold(0u64, |sum, &c| sum.checked_add(c));
        if binned != Some(voxels) {
            return Err(format_error(
                &header_path,
                format!("the value histogram does not count the {voxels} voxels"),
            ));
        }
        let ranges = [
            h.value_range,
            h.default_range,
            h.data_range,
            h.histogram_range,
        ];
        if !ranges.iter().all(|r| valid_range(*r)) {
            return Err(format_error(
                &header_path,
                "a value range is not finite or has lo above hi",
            ));
        }
        let grid = grid_of(h.dims);
        let file_len = |path: &Path| std::fs::metadata(path).map(|m| m.len()).map_err(io(path));
        let summary_path = dir.join("summary.bin");
        let expected = count * SUMMARY_RECORD as u64;
        if file_len(&summary_path)? != expected {
            return Err(format_error(
                &summary_path,
                format!(
                    "{} bytes, the header's {count} blocks need {expected}",
                    file_len(&summary_path)?
                ),
            ));
        }
        let values = LevelFiles::open(dir, Channel::Values, count, h.compression)?;
        let gradients = h
            .gradients
            .map(|_| LevelFiles::open(dir, Channel::Gradients, count, h.compression))
            .transpose()?;
        let mut summary = Vec::new();
        File::open(&summary_path)
            .and_then(|mut f| f.read_to_end(&mut summary))
            .map_err(io(&summary_path))?;
        let blocks = summary
            .chunks_exact(SUMMARY_RECORD)
            .map(|r| {
                parse_record(r)
                    .ok_or_else(|| format_error(&summary_path, "a block summary is out of range"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if blocks.len() as u64 != count {
            return Err(format_error(
                &summary_path,
                "the file changed while it was read",
            ));
        }
        let world_from_voxel = Mat4::from_cols_array(&h.world_from_voxel);
        if !world_from_voxel.is_finite() || world_from_voxel.determinant() == 0.0 {
            return Err(format_error(
                &header_path,
                "world_from_voxel is not an invertible finite matrix",
            ));
        }
        let volume = MultiresVolume {
            dims: h.dims,
            grid,
            value_range: h.value_range,
            blocks,
            geometry: VolumeGeometry::new(h.dims, world_from_voxel),
            world_from_voxel,
            summary: ValueSummary {
                default_range: h.default_range,
                data_range: h.data_range,
                histogram: Histogram {
                    lo: h.histogram_range[0] * (h.value_range[1] - h.value_range[0])
                        + h.value_range[0],
                    hi: h.histogram_range[1] * (h.value_range[1] - h.value_range[0])
                        + h.value_range[0],
                    counts: h.histogram,
                },
            },
            gradients: h.gradients,
        };
        Ok((
            volume,
            Self {
                dir: dir.to_path_buf(),
                compression: h.compression,
                values,
                gradients,
                bytes_read: Default::default(),
            },
        ))
    }

    /// Bytes read from the level files so far.
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read.load(std::sync::atomic::Ordering::Relaxed)
    }
}

fn parse_record(r: &[u8]) -> Option<Block> {
    let u32_at = |i: usize| u32::from_le_bytes(r[i..i + 4].try_into().expect("4 bytes"));
    let f32_at = |i: usize| f32::from_le_bytes(r[i..i + 4].try_into().expect("4 bytes"));
    let mut block = Block {
        values: Vec::new(),
        gradients: Vec::new(),
        mean: u16::from_le_bytes([r[0], r[1]]),
        count: u32_at(2),
        min: f32_at(6),
        max: f32_at(10),
        histogram: [0; BINS],
        shown: [[0.0; BINS]; LEVELS],
    };
    let mut at = 14;
    for h in &mut block.histogram {
        *h = u32_at(at);
        at += 4;
    }
    for level in &mut block.shown {
        for s in level.iter_mut() {
            *s = f32_at(at);
            at += 4;
        }
    }
    let unit = |s: f32| (0.0..=1.0).contains(&s);
    // Every block holds at least one voxel of the volume.
    let ok = (1..=BLOCK_EDGE.pow(3)).contains(&block.count)
        && block.histogram.iter().map(|&h| u64::from(h)).sum::<u64>() == u64::from(block.count)
        && unit(block.min)
        && unit(block.max)
        && block.min <= block.max
        && block.shown.iter().flatten().all(|s| unit(*s));
    ok.then_some(block)
}

impl BrickStore {
    /// Block `block`'s level `level` of `files`, decompressed and its size checked.
    fn read(&self, files: &LevelFiles, block: usize, level: usize) -> Result<Vec<u8>, StoreError> {
        let path = files.channel.path(&self.dir, level, "bin");
        let offsets = &files.offsets[level];
        let (start, end) = (offsets[block], offsets[block + 1]);
        let mut bytes = vec![0u8; (end - start) as usize];
        {
            let mut file = files.files[level].lock().unwrap_or_else(|e| e.into_inner());
            file.seek(SeekFrom::Start(start))
                .and_then(|_| file.read_exact(&mut bytes))
                .map_err(io(&path))?;
        }
        self.bytes_read
            .fetch_add(bytes.len() as u64, std::sync::atomic::Ordering::Relaxed);
        let raw_len = level_voxels(level) * files.channel.sample_bytes();
        let raw = match self.compression {
            Compression::None => bytes,
            Compression::Lz4 => lz4_flex::block::decompress(&bytes, raw_len)
                .map_err(|e| format_error(&path, format!("block {block}: {e}")))?,
            Compression::Zstd => zstd::bulk::decompress(&bytes, raw_len)
                .map_err(|e| format_error(&path, format!("block {block}: {e}")))?,
        };
        if raw.len() != raw_len {
            return Err(format_error(
                &path,
                format!("block {block} holds {} bytes, not {raw_len}", raw.len()),
            ));
        }
        Ok(raw)
    }
}

fn u16s(raw: &[u8]) -> impl Iterator<Item = u16> + '_ {
    raw.chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
}

impl BlockSource for BrickStore {
    fn level_values(&self, block: usize, level: usize) -> Result<Cow<'_, [u16]>, MultiresError> {
        let raw = self.read(&self.values, block, level)?;
        Ok(Cow::Owned(u16s(&raw).collect()))
    }

    fn level_gradients(
        &self,
        block: usize,
        level: usize,
    ) -> Result<Cow<'_, [[u16; 3]]>, MultiresError> {
        let files = self.gradients.as_ref().ok_or(MultiresError::NoGradients)?;
        let raw = self.read(files, block, level)?;
        let words: Vec<u16> = u16s(&raw).collect();
        Ok(Cow::Owned(
            words.chunks_exact(3).map(|g| [g[0], g[1], g[2]]).collect(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Atlas;
    use crate::lod::Selection;
    use lumivox_volume::{ValueRange, Volume, VoxelData};

    fn volume() -> MultiresVolume {
        volume_with(None)
    }

    fn volume_with(gradients: Option<GradientFilter>) -> MultiresVolume {
        let dims = [40, 24, 20];
        let data = (0..dims[0] * dims[1] * dims[2])
            .map(|i| ((i * 37) % 251) as u8)
            .collect();
        let v = Volume::new(dims, VoxelData::U8(data)).unwrap();
        MultiresVolume::build_with_gradients(&v, ValueRange::Data, gradients, &|_, _| {}).unwrap()
    }

    fn mixed(m: &MultiresVolume) -> Selection {
        Selection {
            levels: (0..m.blocks.len())
                .map(|i| (i % 3 != 1).then_some((i % LEVELS) as u8))
                .collect(),
            bytes: 0,
            total_error: 0.0,
            mean_error: 0.0,
            full_bytes: 0,
        }
    }

    #[test]
    fn a_store_round_trips_and_packs_like_memory() {
        let m = volume();
        for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
            let dir = std::env::temp_dir().join(format!(
                "lumivox-store-test-{compression:?}-{}",
                std::process::id()
            ));
            write(&dir, &m, compression).unwrap();
            let (opened, store) = BrickStore::open(&dir).unwrap();
            assert_eq!(opened.dims, m.dims);
            assert_eq!(opened.summary.data_range, m.summary.data_range);
            for (a, b) in opened.blocks.iter().zip(&m.blocks) {
                assert_eq!(
                    (a.mean, a.count, a.min, a.max, a.histogram, a.shown),
                    (b.mean, b.count, b.min, b.max, b.histogram, b.shown)
                );
            }
            let s = mixed(&m);
            let from_disk = Atlas::pack_from(&opened, &store, &s, 2048).unwrap();
            let from_memory = Atlas::pack(&m, &s, 2048).unwrap();
            assert_eq!(from_disk.texels, from_memory.texels);
            assert_eq!(from_disk.index, from_memory.index);
            assert!(store.bytes_read() > 0);
            // A store opened from disk has no samples in memory.
            assert!(matches!(
                Atlas::pack_from(&opened, &opened, &s, 2048),
                Err(MultiresError::NotInMemory)
            ));
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    /// A 16-bit volume of 40×24×37 voxels: three slabs of blocks, the last short.
    const SLAB_DIMS: [u32; 3] = [40, 24, 37];

    fn slab_data() -> Vec<u16> {
        let [x, y, z] = SLAB_DIMS;
        (0..x * y * z)
            .map(|i| ((i * 7919) % 4001) as u16 + 300)
            .collect()
    }

    /// Writes `data` (of SLAB_DIMS) slab by slab as `m` normalised it; returns
    /// the slabs read.
    fn write_in_slabs(
        dir: &Path,
        data: &[u16],
        m: &MultiresVolume,
        options: StoreOptions,
    ) -> Vec<(u32, u32)> {
        let dims = SLAB_DIMS;
        let slice = (dims[0] * dims[1]) as usize;
        let mut reads = Vec::new();
        write_slabs::<StoreError>(
            dir,
            dims,
            m.value_range,
            m.world_from_voxel,
            options,
            &mut |z0, z1| {
                reads.push((z0, z1));
                let part = data[z0 as usize * slice..z1 as usize * slice].to_vec();
                Ok(Volume::new([dims[0], dims[1], z1 - z0], VoxelData::U16(part)).unwrap())
            },
            &|_, _| {},
        )
        .unwrap();
        reads
    }

    #[test]
    fn a_store_written_slab_by_slab_equals_one_written_from_memory() {
        let (dims, data) = (SLAB_DIMS, slab_data());
        let volume = Volume::new(dims, VoxelData::U16(data.clone())).unwrap();
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        let base = std::env::temp_dir().join(format!("lumivox-slab-store-{}", std::process::id()));
        let (whole, slabs) = (base.join("whole"), base.join("slabs"));
        write(&whole, &m, Compression::Zstd).unwrap();
        let reads = write_in_slabs(&slabs, &data, &m, Compression::Zstd.into());
        assert_eq!(reads, [(0, 16), (16, 32), (32, 37)]);
        for dir in [&whole, &slabs] {
            let (opened, store) = BrickStore::open(dir).unwrap();
            assert_eq!(opened.summary.data_range, m.summary.data_range);
            for (i, (a, b)) in opened.blocks.iter().zip(&m.blocks).enumerate() {
                assert_eq!(
                    (a.mean, a.histogram, a.shown),
                    (b.mean, b.histogram, b.shown)
                );
                for l in 0..LEVELS {
                    assert_eq!(
                        store.level_values(i, l).unwrap(),
                        m.level_values(i, l).unwrap()
                    );
                }
            }
        }
        // A reader that returns the wrong slab is an error, not a wrong store.
        let e = write_slabs::<StoreError>(
            &base.join("bad"),
            dims,
            m.value_range,
            m.world_from_voxel,
            Compression::None,
            &mut |_, _| Ok(Volume::new([2, 2, 2], VoxelData::U8(vec![0; 8])).unwrap()),
            &|_, _| {},
        )
        .unwrap_err();
        assert!(e.to_string().contains("slab z 0..16"), "{e}");
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn gradients_round_trip_slab_by_slab_and_pack_like_memory() {
        let (dims, data) = (SLAB_DIMS, slab_data());
        let volume = Volume::new(dims, VoxelData::U16(data.clone())).unwrap();
        let base = std::env::temp_dir().join(format!("lumivox-grad-store-{}", std::process::id()));
        for filter in [GradientFilter::Central, GradientFilter::Sobel] {
            let m = MultiresVolume::build_with_gradients(
                &volume,
                ValueRange::Data,
                Some(filter),
                &|_, _| {},
            )
            .unwrap();
            let (whole, slabs) = (base.join("whole"), base.join("slabs"));
            write(&whole, &m, Compression::Lz4).unwrap();
            let options = StoreOptions {
                compression: Compression::Zstd,
                gradients: Some(filter),
            };
            let reads = write_in_slabs(&slabs, &data, &m, options);
            // One slice more on each side, for the differences.
            assert_eq!(reads, [(0, 17), (15, 33), (31, 37)]);
            let s = mixed(&m);
            let from_memory = Atlas::pack(&m, &s, 2048).unwrap();
            for dir in [&whole, &slabs] {
                let (opened, store) = BrickStore::open(dir).unwrap();
                assert_eq!(opened.gradients, Some(filter));
                for i in 0..m.blocks.len() {
                    for l in 0..LEVELS {
                        assert_eq!(
                            store.level_gradients(i, l).unwrap(),
                            m.level_gradients(i, l).unwrap()
                        );
                    }
                }
                let from_disk = Atlas::pack_from(&opened, &store, &s, 2048).unwrap();
                assert_eq!(from_disk.gradients, from_memory.gradients);
                assert_eq!(from_disk.bytes(), from_disk.texels.len() as u64 * 10);
                // Left out, the atlas holds no gradients and reads none.
                let mut values_only = opened.clone();
                values_only.gradients = None;
                let atlas = Atlas::pack_from(&values_only, &store, &s, 2048).unwrap();
                assert!(atlas.gradients.is_none());
                assert_eq!(atlas.texels, from_memory.texels);
            }
            std::fs::remove_dir_all(&base).unwrap();
        }
        // A store without gradients says how to get them.
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        write(&base, &m, Compression::None).unwrap();
        let (_, store) = BrickStore::open(&base).unwrap();
        let e = store.level_gradients(0, 0).unwrap_err().to_string();
        assert!(e.contains("--gradients"), "{e}");
        // A store written with gradients needs blocks that carry them.
        let mut w = StoreWriter::create(
            &base,
            dims,
            m.value_range,
            m.world_from_voxel,
            StoreOptions {
                compression: Compression::None,
                gradients: Some(GradientFilter::Central),
            },
        )
        .unwrap();
        let e = w.add(&m.blocks[0]).unwrap_err().to_string();
        assert!(e.contains("no gradients"), "{e}");
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_damaged_store_is_a_clear_error() {
        let m = volume();
        let dir =
            std::env::temp_dir().join(format!("lumivox-store-damaged-{}", std::process::id()));
        write(&dir, &m, Compression::None).unwrap();
        // A truncated level file.
        let bin = level_path(&dir, 2, "bin");
        let len = std::fs::metadata(&bin).unwrap().len();
        let f = std::fs::OpenOptions::new().write(true).open(&bin).unwrap();
        f.set_len(len - 10).unwrap();
        let e = BrickStore::open(&dir).unwrap_err().to_string();
        assert!(e.contains("level2.idx") && e.contains("offsets"), "{e}");
        f.set_len(len).unwrap();
        // A header whose dims disagree with the summaries.
        let header = dir.join("store.json");
        let text = std::fs::read_to_string(&header).unwrap();
        std::fs::write(&header, text.replacen("40", "4000", 1)).unwrap();
        let e = BrickStore::open(&dir).unwrap_err().to_string();
        assert!(e.contains("does not count"), "{e}");
        std::fs::write(&header, "{").unwrap();
        let e = BrickStore::open(&dir).unwrap_err().to_string();
        assert!(e.contains("not a brick store header"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Damage the store at random (a byte changed, or a file cut short) many times:
    /// opening and packing every block either works or is an error, never a panic.
    #[test]
    fn randomly_damaged_stores_never_panic() {
        for compression in [Compression::Lz4, Compression::Zstd] {
            damage_at_random(compression);
        }
    }

    fn damage_at_random(compression: Compression) {
        // With gradients, so that their files are damaged too.
        let m = volume_with(Some(GradientFilter::Central));
        let pristine = std::env::temp_dir().join(format!(
            "lumivox-store-fuzz-{compression}-{}",
            std::process::id()
        ));
        write(&pristine, &m, compression).unwrap();
        let mut names: Vec<String> = vec!["store.json".into(), "summary.bin".into()];
        for l in 0..LEVELS {
            names.push(format!("level{l}.bin"));
            names.push(format!("level{l}.idx"));
            names.push(format!("gradient{l}.bin"));
            names.push(format!("gradient{l}.idx"));
        }
        let originals: Vec<Vec<u8>> = names
            .iter()
            .map(|n| std::fs::read(pristine.join(n)).unwrap())
            .collect();
        let mut state = 12345u64;
        let mut next = |n: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) as usize) % n.max(1)
        };
        let (mut opened, mut failed) = (0, 0);
        for _ in 0..300 {
            let f = next(names.len());
            let mut bytes = originals[f].clone();
            if next(4) == 0 {
                bytes.truncate(next(bytes.len()));
            } else {
                for _ in 0..1 + next(4) {
                    let at = next(bytes.len());
                    if let Some(b) = bytes.get_mut(at) {
                        *b ^= 1 << next(8);
                    }
                }
            }
            std::fs::write(pristine.join(&names[f]), &bytes).unwrap();
            match BrickStore::open(&pristine) {
                Ok((v, store)) => {
                    opened += 1;
                    for level in 0..LEVELS as u8 {
                        let s = Selection {
                            levels: vec![Some(level); v.blocks.len()],
                            bytes: 0,
                            total_error: 0.0,
                            mean_error: 0.0,
                            full_bytes: 0,
                        };
                        let _ = Atlas::pack_from(&v, &store, &s, 2048);
                    }
                }
                Err(_) => failed += 1,
            }
            std::fs::write(pristine.join(&names[f]), &originals[f]).unwrap();
        }
        assert!(
            opened > 0 && failed > 0,
            "opened {opened}, refused {failed}"
        );
        std::fs::remove_dir_all(&pristine).unwrap();
    }
}
