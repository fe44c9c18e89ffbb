//! Flat multiresolution blocking (Ljung et al. 2004): the volume is cut into blocks
//! of 16³ voxels, and each block is kept at every level l = 0 … 4, (16 / 2^l)³
//! voxels, level l + 1 the average of 2³ voxels of level l. Blocks at the volume's
//! far faces are padded by repeating the last voxel (they hold fewer voxels of the
//! volume, `count`).
//!
//! Values are normalised to [0, 1] over the value range the frame uses, the scalar
//! the TF reads, and stored as 16-bit fractions.
//!
//! **The histogram summary.** The error a level makes visible depends on which
//! value each fine voxel is shown with at that level. Per block, the fine values are
//! binned into [`BINS`] bins over the block's range; per bin the summary keeps the
//! voxel count h_b, the mean fine value, and per level the mean value of the level's
//! voxels that cover the bin's voxels. A TF change then estimates each level's error
//! from the BINS × LEVELS means, without the voxels ([`crate::lod`]).
//!
//! **Precomputed gradients** (optional; tutorial, "Light Interaction": a gradient
//! volume saves the six or 26 fetches of on-the-fly differences per lit sample).
//! At level 0 a voxel's gradient is that of the normalised value per voxel, by
//! central differences or the Sobel operator with neighbours clamped at the volume's
//! border, exactly as the plain gradient volume computes it
//! (`common/gradient_filter.wgsl`); level l + 1 averages 2³ gradients of level l,
//! which is the gradient of the averaged field (differentiation commutes with the
//! box filter). They are kept as half floats (∇ per voxel is at most ½ per axis).

use std::sync::atomic::{AtomicUsize, Ordering};

use lumivox_scene::{GradientFilter, VolumeGeometry};

pub use crate::blocks_source::BlockSource;
use lumivox_volume::{ValueRange, ValueSummary, Volume};
use rayon::prelude::*;

use crate::MultiresError;

/// Voxels on a block's edge at the finest level.
pub const BLOCK_EDGE: u32 = 16;
/// Levels per block: 16³, 8³, 4³, 2³, 1³.
pub const LEVELS: usize = 5;
/// Bins of the histogram summary.
pub const BINS: usize = 32;

/// Voxels on the edge of level `l`.
pub const fn level_edge(l: usize) -> u32 {
    BLOCK_EDGE >> l
}

/// Voxels of level `l`.
pub const fn level_voxels(l: usize) -> usize {
    let e = level_edge(l) as usize;
    e * e * e
}

/// Where level `l` starts in [`Block::values`].
pub const fn level_offset(l: usize) -> usize {
    let mut offset = 0;
    let mut k = 0;
    while k < l {
        offset += level_voxels(k);
        k += 1;
    }
    offset
}

/// Values of all levels of a block.
pub const BLOCK_VALUES: usize = level_offset(LEVELS);

/// One block at every level, with its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Normalised values × 65535, level after level (finest first), x fastest;
    /// empty for a block whose levels stay on disk (`crate::store`).
    pub values: Vec<u16>,
    /// Per sample of `values`, the gradient ∇s per voxel (half-float bits, xyz),
    /// when the blocks were built with gradients and are in memory; else empty.
    pub gradients: Vec<[u16; 3]>,
    /// Its 1³ level: the mean.
    pub mean: u16,
    /// The range of the normalised values inside the volume.
    pub min: f32,
    pub max: f32,
    /// Voxels of the volume in the block (4096 unless at a far face).
    pub count: u32,
    /// h_b: voxels per bin over [min, max].
    pub histogram: [u32; BINS],
    /// Per level and bin, the mean value its voxels are shown with: level 0 the mean
    /// fine value of the bin, level l the mean of the covering level-l values.
    pub shown: [[f32; BINS]; LEVELS],
}

impl Block {
    /// Level `l`'s value at (x, y, z) of its grid, normalised.
    pub fn value(&self, l: usize, x: u32, y: u32, z: u32) -> f32 {
        let e = level_edge(l);
        f32::from(self.values[level_offset(l) + (x + e * (y + e * z)) as usize]) / 65535.0
    }

    /// The bin of a normalised value.
    pub fn bin(&self, s: f32) -> usize {
        let width = (self.max - self.min).max(1e-12);
        (((s - self.min) / width * BINS as f32) as usize).min(BINS - 1)
    }
}

/// A volume cut into multiresolution blocks.
#[derive(Debug, Clone)]
pub struct MultiresVolume {
    /// The volume's voxels.
    pub dims: [u32; 3],
    /// Blocks along x, y, z.
    pub grid: [u32; 3],
    /// The data values normalised to 0 and 1.
    pub value_range: [f64; 2],
    /// Block (i, j, k) at i + grid_x (j + grid_y k).
    pub blocks: Vec<Block>,
    /// Where the volume sits in the scene, and what its value ranges resolve
    /// against, as a renderer needs them without the voxels.
    pub geometry: VolumeGeometry,
    pub world_from_voxel: glam::Mat4,
    pub summary: ValueSummary,
    /// The filter of the gradients its blocks carry (in memory, or in its brick
    /// store), if they carry any. An atlas packed or streamed from it then holds
    /// them too ([`crate::Atlas::gradients`]); set it to `None` to leave them out.
    pub gradients: Option<GradientFilter>,
}

fn quantise(s: f64) -> u16 {
    (s.clamp(0.0, 1.0) * 65535.0).round() as u16
}

impl MultiresVolume {
    /// Blocks `volume` with values normalised over `range`, in parallel;
    /// `progress(done, total)` is called as blocks are finished (from any thread).
    pub fn build(
        volume: &Volume,
        range: ValueRange,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, MultiresError> {
        Self::build_with_gradients(volume, range, None, progress)
    }

    /// [`MultiresVolume::build`], with every level's precomputed gradients by
    /// `gradients` (if given).
    pub fn build_with_gradients(
        volume: &Volume,
        range: ValueRange,
        gradients: Option<GradientFilter>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, MultiresError> {
        if volume.components() != 1 {
            return Err(MultiresError::NotScalar(volume.components()));
        }
        let dims = volume.dims();
        let grid = dims.map(|n| n.div_ceil(BLOCK_EDGE));
        let value_range = volume.normalization_range(range);
        let total = (grid[0] * grid[1] * grid[2]) as usize;
        let done = AtomicUsize::new(0);
        let blocks = (0..total)
            .into_par_iter()
            .map(|index| {
                let i = index as u32;
                let b = [
                    i % grid[0],
                    (i / grid[0]) % grid[1],
                    i / (grid[0] * grid[1]),
                ];
                let block = build_block(dims, b, gradients, &|x, y, z| {
                    let [lo, hi] = value_range;
                    let scale = if hi > lo { 1.0 / (hi - lo) } else { 0.0 };
                    ((volume.get(x, y, z) - lo) * scale).clamp(0.0, 1.0)
                });
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n, total);
                block
            })
            .collect();
        Ok(Self {
            dims,
            grid,
            value_range,
            blocks,
            geometry: VolumeGeometry::of(volume),
            world_from_voxel: volume.world_from_voxel(),
            summary: ValueSummary::of(volume),
            gradients,
        })
    }

    /// Atlas bytes per texel: the 16-bit value, and with gradients their
    /// `Rgba16Float` texel (∇) in the gradient atlas.
    pub fn atlas_texel_bytes(&self) -> u64 {
        crate::plan::texel_bytes(self.gradients.is_some())
    }

    /// Per block, the range of normalised values a sample inside it can take: the
    /// union over the block and its 26 neighbours, since interblock interpolation
    /// mixes them in (every level's values lie inside the fine range of their
    /// block). Empty-space skipping classifies blocks by these.
    pub fn sample_ranges(&self) -> Vec<[f32; 2]> {
        let g = self.grid.map(i64::from);
        (0..self.blocks.len())
            .map(|i| {
                let i = i as i64;
                let b = [i % g[0], (i / g[0]) % g[1], i / (g[0] * g[1])];
                let mut range = [f32::INFINITY, f32::NEG_INFINITY];
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let n = [b[0] + dx, b[1] + dy, b[2] + dz];
                            if (0..3).any(|a| n[a] < 0 || n[a] >= g[a]) {
                                continue;
                            }
                            let block = &self.blocks[(n[0] + g[0] * (n[1] + g[1] * n[2])) as usize];
                            range = [range[0].min(block.min), range[1].max(block.max)];
                        }
                    }
                }
                range
            })
            .collect()
    }

    pub fn block_index(&self, b: [u32; 3]) -> usize {
        (b[0] + self.grid[0] * (b[1] + self.grid[1] * b[2])) as usize
    }
}

/// Level l + 1 from level l: each sample the mean of the 2³ it covers.
fn downsample<const N: usize>(fine: &[[f64; N]], l: usize) -> Vec<[f64; N]> {
    let (edge, fe) = (level_edge(l + 1), level_edge(l));
    let mut coarse = vec![[0f64; N]; level_voxels(l + 1)];
    for z in 0..edge {
        for y in 0..edge {
            for x in 0..edge {
                let out = &mut coarse[(x + edge * (y + edge * z)) as usize];
                for k in 0..8u32 {
                    let (dx, dy, dz) = (k & 1, (k >> 1) & 1, k >> 2);
                    let f = fine[(2 * x + dx + fe * (2 * y + dy + fe * (2 * z + dz))) as usize];
                    for (o, v) in out.iter_mut().zip(f) {
                        *o += v / 8.0;
                    }
                }
            }
        }
    }
    coarse
}

/// The gradient of the normalised value per voxel at voxel c (inside the volume),
/// neighbours clamped at the border: the twin of `gradient_texel` in
/// common/gradient_filter.wgsl.
pub fn voxel_gradient(
    dims: [u32; 3],
    c: [u32; 3],
    filter: GradientFilter,
    value: &(dyn Fn(u32, u32, u32) -> f64 + Sync),
) -> [f64; 3] {
    let at = |d: [i64; 3]| {
        let v = [0, 1, 2].map(|a| (i64::from(c[a]) + d[a]).clamp(0, i64::from(dims[a]) - 1) as u32);
        value(v[0], v[1], v[2])
    };
    match filter {
        GradientFilter::Central => [
            0.5 * (at([1, 0, 0]) - at([-1, 0, 0])),
            0.5 * (at([0, 1, 0]) - at([0, -1, 0])),
            0.5 * (at([0, 0, 1]) - at([0, 0, -1])),
        ],
        GradientFilter::Sobel => {
            let w = |o: i64| if o == 0 { 2.0 } else { 1.0 };
            let mut g = [0.0; 3];
            for k in -1..=1i64 {
                for j in -1..=1i64 {
                    for i in -1..=1i64 {
                        let s = at([i, j, k]);
                        g[0] += s * i as f64 * w(j) * w(k);
                        g[1] += s * j as f64 * w(i) * w(k);
                        g[2] += s * k as f64 * w(i) * w(j);
                    }
                }
            }
            g.map(|v| v / 32.0)
        }
    }
}

/// Block `b` of a volume of `dims` voxels whose normalised value at voxel (x, y, z)
/// is `value(x, y, z)` ∈ [0, 1]: its levels and summary, and with a `gradients`
/// filter every level's gradients (`value` is then also read one voxel, or for
/// Sobel one voxel diagonally, around the block).
pub fn build_block(
    dims: [u32; 3],
    b: [u32; 3],
    gradients: Option<GradientFilter>,
    value: &(dyn Fn(u32, u32, u32) -> f64 + Sync),
) -> Block {
    let e = BLOCK_EDGE;
    let mut values = vec![0u16; BLOCK_VALUES];
    // Level 0: the voxels, padded by repeating the last one.
    let mut level = vec![0f64; level_voxels(0)];
    let mut inside = vec![false; level_voxels(0)];
    for z in 0..e {
        for y in 0..e {
            for x in 0..e {
                let v = [b[0] * e + x, b[1] * e + y, b[2] * e + z];
                let c = [0, 1, 2].map(|a| v[a].min(dims[a] - 1));
                let s = value(c[0], c[1], c[2]);
                let at = (x + e * (y + e * z)) as usize;
                level[at] = s;
                inside[at] = (0..3).all(|a| v[a] < dims[a]);
            }
        }
    }
    let mut levels = vec![level.iter().map(|&s| [s]).collect::<Vec<_>>()];
    for l in 1..LEVELS {
        levels.push(downsample(&levels[l - 1], l - 1));
    }
    for (l, level) in levels.iter().enumerate() {
        let offset = level_offset(l);
        for (out, s) in values[offset..offset + level.len()].iter_mut().zip(level) {
            *out = quantise(s[0]);
        }
    }
    let block_gradients = gradients.map(|filter| {
        // Level 0: each voxel's gradient, padding voxels repeating the last one's.
        let mut fine = vec![[0f64; 3]; level_voxels(0)];
        for z in 0..e {
            for y in 0..e {
                for x in 0..e {
                    let v = [b[0] * e + x, b[1] * e + y, b[2] * e + z];
                    let c = [0, 1, 2].map(|a| v[a].min(dims[a] - 1));
                    fine[(x + e * (y + e * z)) as usize] = voxel_gradient(dims, c, filter, value);
                }
            }
        }
        let mut levels = vec![fine];
        for l in 1..LEVELS {
            levels.push(downsample(&levels[l - 1], l - 1));
        }
        levels
            .iter()
            .flatten()
            .map(|g| g.map(|v| half::f16::from_f64(v).to_bits()))
            .collect::<Vec<_>>()
    });
    // The summary, over the voxels inside the volume, from the stored (quantised)
    // values, the ones a renderer would show.
    let stored = |l: usize, i: usize| f64::from(values[level_offset(l) + i]) / 65535.0;
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, _) in inside.iter().enumerate().filter(|(_, v)| **v) {
        let s = stored(0, i);
        min = min.min(s);
        max = max.max(s);
    }
    let mut block = Block {
        values: Vec::new(),
        gradients: block_gradients.unwrap_or_default(),
        mean: values[level_offset(LEVELS - 1)],
        min: min as f32,
        max: max as f32,
        count: 0,
        histogram: [0; BINS],
        shown: [[0.0; BINS]; LEVELS],
    };
    let mut sums = [[0f64; BINS]; LEVELS];
    for z in 0..e {
        for y in 0..e {
            for x in 0..e {
                let i = (x + e * (y + e * z)) as usize;
                if !inside[i] {
                    continue;
                }
                let bin = block.bin(stored(0, i) as f32);
                block.histogram[bin] += 1;
                block.count += 1;
                for (l, sum) in sums.iter_mut().enumerate() {
                    let edge = level_edge(l);
                    let (cx, cy, cz) = (x >> l, y >> l, z >> l);
                    sum[bin] += stored(l, (cx + edge * (cy + edge * cz)) as usize);
                }
            }
        }
    }
    for (shown, sum) in block.shown.iter_mut().zip(&sums) {
        for ((out, s), h) in shown.iter_mut().zip(sum).zip(&block.histogram) {
            *out = if *h > 0 {
                (s / f64::from(*h)) as f32
            } else {
                0.0
            };
        }
    }
    block.values = values;
    block
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivox_volume::VoxelData;

    fn noise_volume(dims: [u32; 3]) -> Volume {
        let mut state = 7u32;
        let data = (0..dims[0] * dims[1] * dims[2])
            .map(|_| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (state >> 24) as u8
            })
            .collect();
        Volume::new(dims, VoxelData::U8(data)).unwrap()
    }

    #[test]
    fn levels_are_averages_and_the_summary_counts_every_voxel() {
        let volume = noise_volume([40, 33, 20]);
        let calls = AtomicUsize::new(0);
        let m = MultiresVolume::build(&volume, ValueRange::Default, &|_, _| {
            calls.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(m.grid, [3, 3, 2]);
        assert_eq!(calls.load(Ordering::Relaxed), 18);
        let total: u32 = m.blocks.iter().map(|b| b.count).sum();
        assert_eq!(total, 40 * 33 * 20);
        for block in &m.blocks {
            assert_eq!(block.histogram.iter().sum::<u32>(), block.count);
            for l in 1..LEVELS {
                let edge = level_edge(l);
                for z in 0..edge {
                    for y in 0..edge {
                        for x in 0..edge {
                            let mut mean = 0.0;
                            for k in 0..8u32 {
                                let (dx, dy, dz) = (k & 1, (k >> 1) & 1, k >> 2);
                                mean +=
                                    block.value(l - 1, 2 * x + dx, 2 * y + dy, 2 * z + dz) / 8.0;
                            }
                            // Each level is rounded to 16 bits once, from exact means.
                            assert!((block.value(l, x, y, z) - mean).abs() < 2e-4 * l as f32);
                        }
                    }
                }
            }
        }
        // The first block's voxel (1, 2, 3) is the volume's, normalised over u8.
        let b = &m.blocks[0];
        assert!((b.value(0, 1, 2, 3) - volume.get(1, 2, 3) as f32 / 255.0).abs() < 1e-4);
    }

    fn gradient(block: &Block, l: usize, x: u32, y: u32, z: u32) -> [f32; 3] {
        let e = level_edge(l);
        block.gradients[level_offset(l) + (x + e * (y + e * z)) as usize]
            .map(|h| half::f16::from_bits(h).to_f32())
    }

    #[test]
    fn gradients_are_the_voxels_and_each_level_averages_the_finer() {
        let volume = noise_volume([40, 33, 20]);
        for filter in [GradientFilter::Central, GradientFilter::Sobel] {
            let m = MultiresVolume::build_with_gradients(
                &volume,
                ValueRange::Data,
                Some(filter),
                &|_, _| {},
            )
            .unwrap();
            assert_eq!(m.gradients, Some(filter));
            assert_eq!(m.atlas_texel_bytes(), 10);
            let [lo, hi] = m.value_range;
            let normalised = |x: u32, y: u32, z: u32| (volume.get(x, y, z) - lo) / (hi - lo);
            // Level 0 at voxels inside, at the border and in the padding of the
            // far-face block (which repeats the last voxel's).
            let b = m.block_index([2, 2, 1]);
            for (x, y, z) in [(0, 0, 0), (5, 7, 3), (7, 0, 3), (15, 15, 15)] {
                let v = [32 + x, 32 + y, 16 + z];
                let c = [0, 1, 2].map(|a| v[a].min(volume.dims()[a] - 1));
                let want = voxel_gradient(volume.dims(), c, filter, &normalised);
                let got = gradient(&m.blocks[b], 0, x, y, z);
                for a in 0..3 {
                    // Half floats: 11 bits.
                    assert!((f64::from(got[a]) - want[a]).abs() < 1e-3 * want[a].abs() + 1e-6);
                }
            }
            for block in &m.blocks {
                assert_eq!(block.gradients.len(), BLOCK_VALUES);
                for l in 1..LEVELS {
                    let edge = level_edge(l);
                    for (x, y, z) in [(0, 0, 0), (edge - 1, edge / 2, 0)] {
                        let mut mean = [0.0f32; 3];
                        for k in 0..8u32 {
                            let (dx, dy, dz) = (k & 1, (k >> 1) & 1, k >> 2);
                            let g = gradient(block, l - 1, 2 * x + dx, 2 * y + dy, 2 * z + dz);
                            for a in 0..3 {
                                mean[a] += g[a] / 8.0;
                            }
                        }
                        let got = gradient(block, l, x, y, z);
                        for a in 0..3 {
                            assert!((got[a] - mean[a]).abs() < 2e-3 * mean[a].abs() + 1e-4);
                        }
                    }
                }
            }
        }
        // The ramp x + 2y + 3z: inside, central differences give (1, 2, 3) per voxel.
        let ramp = crate::atlas::tests::ramp_volume([40, 24, 20]);
        let m = MultiresVolume::build_with_gradients(
            &ramp,
            ValueRange::Data,
            Some(GradientFilter::Central),
            &|_, _| {},
        )
        .unwrap();
        let width = (m.value_range[1] - m.value_range[0]) as f32;
        let g = gradient(&m.blocks[m.block_index([1, 0, 0])], 2, 1, 1, 1);
        for (a, slope) in [1.0, 2.0, 3.0].into_iter().enumerate() {
            assert!((g[a] * width - slope).abs() < 1e-2, "{g:?}");
        }
    }

    #[test]
    fn a_constant_block_has_one_bin_and_every_level_shows_it() {
        let volume = Volume::new([16, 16, 16], VoxelData::U8(vec![100; 4096])).unwrap();
        let m = MultiresVolume::build(&volume, ValueRange::Default, &|_, _| {}).unwrap();
        let b = &m.blocks[0];
        assert_eq!(b.histogram.iter().filter(|h| **h > 0).count(), 1);
        let bin = b.bin(b.min);
        for l in 0..LEVELS {
            assert!((b.shown[l][bin] - 100.0 / 255.0).abs() < 1e-4);
        }
    }
}
