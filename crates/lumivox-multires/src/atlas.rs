//! The packed atlas and its index (Ljung et al. 2004, "packed volume texture"): the
//! selected blocks, each at its level, packed into one 3D texture of 16³ pages,
//! and per block an index entry with its level and where its samples start.
//!
//! A page holds one block at level 0 (16³), or 8 at level 1 (8³), 64 at level 2,
//! 512 at level 3 or 4096 at level 4 (1³); pages are filled level by level, so
//! the atlas has n₀ + ⌈n₁/8⌉ + ⌈n₂/64⌉ + ⌈n₃/512⌉ + ⌈n₄/4096⌉ pages, laid out on a
//! near-cubic grid that stays inside the texture limit.
//!
//! **Intrablock sampling.** Level l of a block holds e = 16/2^l samples per axis, at
//! block-local positions (i + ½)/e of the block's [0, 1]³. A sample is taken
//! trilinearly from the block's own samples only, its local position clamped to
//! [δ, 1 − δ] with δ(e) = 1/(2e) (the tutorial's δ(l) = 1/2^(1+l) for e = 2^l): no
//! sample is replicated, and at block faces the value is that of the block's border
//! samples, so neighbours at different levels meet with a seam that interblock
//! interpolation (Ljung et al. 2006) removes.
//!
//! **Gradients.** When the blocks carry precomputed gradients, a second atlas of
//! the same layout holds per texel ∇s as half floats; it is sampled exactly as
//! the values are ([`Atlas::sample_gradient`]). A block shown by its mean, empty or
//! at 1³, gives ∇ = 0: its field is constant, and a streamed block at 1³ is shown
//! by the index alone ([`crate::stream`]), which has no room for a gradient.

use crate::MultiresError;
use crate::blocks::BlockSource;
use crate::blocks::{BLOCK_EDGE, LEVELS, MultiresVolume, level_edge};
use crate::lod::Selection;
use lumivox_scene::multires::BlockInterpolation;

/// Where a block's samples are: texel offset in the atlas and level (`None`: empty).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IndexEntry {
    pub offset: [u32; 3],
    pub level: Option<u8>,
    /// The block's mean (its 1³ level), what an empty block samples as.
    pub mean: u16,
}

impl IndexEntry {
    /// The entry as an index texel (`Rgba16Uint`): the atlas offset and the
    /// level, or for an empty block its mean in x and [`EMPTY_LEVEL`].
    pub fn gpu_texel(&self) -> [u16; 4] {
        match self.level {
            Some(l) => [
                self.offset[0] as u16,
                self.offset[1] as u16,
                self.offset[2] as u16,
                l.into(),
            ],
            None => [self.mean, 0, 0, EMPTY_LEVEL],
        }
    }
}

/// `level` of a GPU index texel for an empty block (its x then holds the mean).
pub const EMPTY_LEVEL: u16 = 7;

/// The atlas layout and its texels (16-bit normalised values, x fastest).
#[derive(Debug, Clone)]
pub struct Atlas {
    /// Texels per axis (a multiple of 16 on each).
    pub dims: [u32; 3],
    pub texels: Vec<u16>,
    /// The gradient atlas, texel for texel (`Rgba16Float` bits: ∇s per voxel, 0),
    /// when the volume's blocks carry gradients (`MultiresVolume::gradients`).
    pub gradients: Option<Vec<[u16; 4]>>,
    /// One entry per block of the volume.
    pub index: Vec<IndexEntry>,
    /// The volume's block grid and voxel dims.
    pub grid: [u32; 3],
    pub volume_dims: [u32; 3],
    /// Each block's slot holds a layer of its neighbours' samples on every side
    /// ([`Atlas::replicated`]); it is then sampled with one fetch, whatever the
    /// interpolation asked for.
    pub replicated: bool,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AtlasError {
    #[error(
        "the atlas needs {pages} pages of 16³ texels, more than a {max}³ texture holds; \
         lower the memory budget"
    )]
    TooLarge { pages: u64, max: u32 },
}

/// What a block sample fetches: an atlas texel, or an empty block's mean.
#[derive(Clone, Copy)]
enum TexelOrMean {
    Texel([u32; 3]),
    Mean(u16),
}

fn add_scaled(sum: &mut [f32; 4], w: f32, x: [f32; 4]) {
    for (s, x) in sum.iter_mut().zip(x) {
        *s += w * x;
    }
}

/// Blocks of level `l` one 16³ page holds.
pub const fn blocks_per_page(l: usize) -> u64 {
    let per_axis = (BLOCK_EDGE / level_edge(l)) as u64;
    per_axis * per_axis * per_axis
}

/// Texels of one page (16³).
pub const PAGE_TEXELS: u64 = (BLOCK_EDGE as u64).pow(3);

/// The page grid (pages per axis) for `pages` pages within `max_dim` texels per axis:
/// x and y as even as possible, z what is left.
fn page_grid(pages: u64, max_dim: u32) -> Result<[u32; 3], AtlasError> {
    let per_axis = u64::from((max_dim / BLOCK_EDGE).max(1));
    let too_large = AtlasError::TooLarge {
        pages,
        max: max_dim,
    };
    if pages > per_axis * per_axis * per_axis {
        return Err(too_large);
    }
    let side = ((pages as f64).cbrt().ceil() as u64).clamp(1, per_axis);
    let layer = side * side;
    let z = pages.div_ceil(layer).max(1);
    if z > per_axis {
        return Err(too_large);
    }
    Ok([side as u32, side as u32, z as u32])
}

impl Atlas {
    /// Pages of 16³ texels `selection` packs into (at least one).
    pub fn pages_for(selection: &Selection) -> u64 {
        let mut per_level = [0u64; LEVELS];
        for l in selection.levels.iter().flatten() {
            per_level[*l as usize] += 1;
        }
        (0..LEVELS)
            .map(|l| per_level[l].div_ceil(blocks_per_page(l)))
            .sum::<u64>()
            .max(1)
    }

    /// The atlas's page grid for `selection`, without reading any block.
    fn page_grid_of(selection: &Selection, max_dim: u32) -> Result<[u32; 3], AtlasError> {
        page_grid(Self::pages_for(selection), max_dim)
    }

    /// The bytes of the atlas textures `selection` packs into at `texel_bytes`
    /// per texel (`MultiresVolume::atlas_texel_bytes`: what [`Atlas::bytes`] of
    /// its packing gives), without reading any block.
    pub fn bytes_for(
        selection: &Selection,
        max_dim: u32,
        texel_bytes: u64,
    ) -> Result<u64, AtlasError> {
        let g = Self::page_grid_of(selection, max_dim)?;
        Ok(g.iter()
            .map(|&p| u64::from(p * BLOCK_EDGE))
            .product::<u64>()
            * texel_bytes)
    }

    /// Packs `volume`'s blocks (in memory) at the `selection`'s levels; `max_dim`
    /// is the 3D texture limit per axis.
    pub fn pack(
        volume: &MultiresVolume,
        selection: &Selection,
        max_dim: u32,
    ) -> Result<Self, AtlasError> {
        Self::pack_from(volume, volume, selection, max_dim).map_err(|e| match e {
            MultiresError::Atlas(e) => e,
            e => unreachable!("blocks in memory cannot fail to read: {e}"),
        })
    }

    /// [`Atlas::pack`] reading the selected levels from `source` (memory, or a
    /// brick store on disk), with their gradients if the volume's blocks carry
    /// them.
    pub fn pack_from(
        volume: &MultiresVolume,
        source: &dyn BlockSource,
        selection: &Selection,
        max_dim: u32,
    ) -> Result<Self, MultiresError> {
        Self::pack_with(
            volume,
            source,
            selection,
            max_dim,
            volume.gradients.is_some(),
        )
    }

    /// [`Atlas::pack_from`], with the gradient atlas only if `with_gradients`.
    pub(crate) fn pack_with(
        volume: &MultiresVolume,
        source: &dyn BlockSource,
        selection: &Selection,
        max_dim: u32,
        with_gradients: bool,
    ) -> Result<Self, MultiresError> {
        let mut by_level: [Vec<usize>; LEVELS] = Default::default();
        for (i, l) in selection.levels.iter().enumerate() {
            if let Some(l) = l {
                by_level[*l as usize].push(i);
            }
        }
        let page_grid = Self::page_grid_of(selection, max_dim)?;
        let dims = page_grid.map(|p| p * BLOCK_EDGE);
        // Sizes and texel indices in usize: an atlas may exceed 2³² texels.
        let texel_at = |t: [u32; 3]| {
            t[0] as usize + dims[0] as usize * (t[1] as usize + dims[1] as usize * t[2] as usize)
        };
        let texel_count = dims.iter().map(|&d| d as usize).product();
        let mut texels = vec![0u16; texel_count];
        let mut gradients = vec![[0u16; 4]; if with_gradients { texel_count } else { 0 }];
        let mut index = vec![
            IndexEntry {
                offset: [0; 3],
                level: None,
                mean: 0,
            };
            volume.blocks.len()
        ];
        for (entry, block) in index.iter_mut().zip(&volume.blocks) {
            entry.mean = block.mean;
        }
        let mut page = 0u64;
        for (l, blocks) in by_level.iter().enumerate() {
            let e = level_edge(l);
            let slots = BLOCK_EDGE / e;
            for chunk in blocks.chunks(blocks_per_page(l) as usize) {
                let p = [
                    (page % u64::from(page_grid[0])) as u32,
                    ((page / u64::from(page_grid[0])) % u64::from(page_grid[1])) as u32,
                    (page / u64::from(page_grid[0] * page_grid[1])) as u32,
                ];
                for (slot, &b) in chunk.iter().enumerate() {
                    let s = slot as u32;
                    let cell = [s % slots, (s / slots) % slots, s / (slots * slots)];
                    let offset = [0, 1, 2].map(|a| p[a] * BLOCK_EDGE + cell[a] * e);
                    index[b].offset = offset;
                    index[b].level = Some(l as u8);
                    let mut samples = source.level_samples(b, l, with_gradients)?;
                    if l == LEVELS - 1 {
                        // Shown by its mean: ∇ = 0, as a streamed 1³ block.
                        for g in &mut samples.gradients {
                            g[..3].fill(0);
                        }
                    }
                    for z in 0..e {
                        for y in 0..e {
                            for x in 0..e {
                                let t = [offset[0] + x, offset[1] + y, offset[2] + z];
                                let i = (x + e * (y + e * z)) as usize;
                                texels[texel_at(t)] = samples.values[i];
                                if with_gradients {
                                    gradients[texel_at(t)] = samples.gradients[i];
                                }
                            }
                        }
                    }
                }
                page += 1;
            }
        }
        Ok(Self {
            dims,
            texels,
            gradients: with_gradients.then_some(gradients),
            index,
            grid: volume.grid,
            volume_dims: volume.dims,
            replicated: false,
        })
    }

    /// Bytes of the atlas textures (2 per texel, and 8 in the gradient atlas).
    pub fn bytes(&self) -> u64 {
        self.texels.len() as u64 * crate::plan::ATLAS_BYTES_PER_TEXEL
            + self.gradients.as_ref().map_or(0, |g| {
                g.len() as u64 * crate::plan::GRADIENT_BYTES_PER_TEXEL
            })
    }

    fn texel_index(&self, t: [u32; 3]) -> usize {
        let d = self.dims.map(|d| d as usize);
        t[0] as usize + d[0] * (t[1] as usize + d[1] * t[2] as usize)
    }

    pub(crate) fn texel(&self, t: [u32; 3]) -> f32 {
        f32::from(self.texels[self.texel_index(t)]) / 65535.0
    }

    /// The value atlas's texel in the first channel (what an empty block's mean
    /// fills), or the gradient atlas's ∇ (an empty block: 0).
    fn channels(&self, gradient: bool) -> impl Fn(TexelOrMean) -> [f32; 4] + '_ {
        move |at| match (at, gradient) {
            (TexelOrMean::Texel(t), false) => [self.texel(t), 0.0, 0.0, 0.0],
            (TexelOrMean::Texel(t), true) => {
                let g = self.gradients.as_ref().expect("the atlas holds gradients");
                g[self.texel_index(t)].map(|h| half::f16::from_bits(h).to_f32())
            }
            (TexelOrMean::Mean(m), false) => [f32::from(m) / 65535.0, 0.0, 0.0, 0.0],
            (TexelOrMean::Mean(_), true) => [0.0; 4],
        }
    }

    /// The index texture's texels (`Rgba16Uint`, one per block, x fastest): the
    /// atlas offset and the level, or for an empty block its mean in x and
    /// [`EMPTY_LEVEL`].
    pub fn gpu_index(&self) -> Vec<[u16; 4]> {
        self.index.iter().map(IndexEntry::gpu_texel).collect()
    }

    /// Samples per axis of a block's level (an empty block is one value).
    fn samples_per_axis(entry: &IndexEntry) -> f32 {
        entry.level.map_or(1.0, |l| level_edge(l as usize) as f32)
    }

    /// Block b's sample at voxel position v, clamped to its sample boundary (twin of
    /// `block_sample` in common/multires.wgsl): trilinear in the block's own samples.
    fn block_sample(
        &self,
        b: [u32; 3],
        v: [f32; 3],
        fetch: &impl Fn(TexelOrMean) -> [f32; 4],
    ) -> [f32; 4] {
        let entry = &self.index[(b[0] + self.grid[0] * (b[1] + self.grid[1] * b[2])) as usize];
        if entry.level.is_none() {
            return fetch(TexelOrMean::Mean(entry.mean));
        }
        let e = Self::samples_per_axis(entry);
        let delta = 0.5 / e;
        // Block-local position in [δ, 1 − δ], then in the level's samples.
        let local = [0, 1, 2].map(|a| {
            let q = (v[a] - (b[a] * BLOCK_EDGE) as f32) / BLOCK_EDGE as f32;
            q.clamp(delta, 1.0 - delta) * e - 0.5
        });
        let base = local.map(|q| q.floor());
        let f = [0, 1, 2].map(|a| local[a] - base[a]);
        let last = e as u32 - 1;
        let mut value = [0.0; 4];
        for k in 0..8u32 {
            let o = [k & 1, (k >> 1) & 1, k >> 2];
            let mut w = 1.0;
            let mut t = [0u32; 3];
            for a in 0..3 {
                w *= if o[a] == 1 { f[a] } else { 1.0 - f[a] };
                t[a] = entry.offset[a] + ((base[a] as u32) + o[a]).min(last);
            }
            add_scaled(&mut value, w, fetch(TexelOrMean::Texel(t)));
        }
        value
    }

    /// Sampling at volume texture coordinate p ∈ [0, 1]³ (voxel centres at
    /// (i + ½)/N, as the ray caster samples), the twin of `multires_texel` in
    /// common/multires.wgsl: intrablock, or the normalised sum of the eight blocks
    /// around the nearest block corner with the mode's edge weights
    /// (`lumivox_scene::multires` has the formulas).
    pub fn sample(&self, p: [f32; 3], mode: BlockInterpolation) -> f32 {
        if self.replicated {
            return self.sample_replicated(p);
        }
        self.sample_channels(p, mode, &self.channels(false))[0]
    }

    /// The gradient atlas sampled as [`Atlas::sample`] samples the values (the
    /// twin of `multires_fetch(gradient_tex, …)` in common/multires.wgsl): ∇s per
    /// voxel of the raw, normalised texel value (xyz; w zero). Panics if the atlas
    /// holds no gradients (the renderer then lights with on-the-fly ones).
    pub fn sample_gradient(&self, p: [f32; 3], mode: BlockInterpolation) -> [f32; 4] {
        self.sample_channels(p, mode, &self.channels(true))
    }

    fn sample_channels(
        &self,
        p: [f32; 3],
        mode: BlockInterpolation,
        fetch: &impl Fn(TexelOrMean) -> [f32; 4],
    ) -> [f32; 4] {
        let v = [0, 1, 2].map(|a| p[a].clamp(0.0, 1.0) * self.volume_dims[a] as f32);
        let edge = BLOCK_EDGE as f32;
        let clamp_block = |a: usize, b: i64| b.clamp(0, i64::from(self.grid[a]) - 1) as u32;
        if mode == BlockInterpolation::Intrablock {
            let b = [0, 1, 2].map(|a| clamp_block(a, (v[a] / edge).floor() as i64));
            return self.block_sample(b, v, fetch);
        }
        // The nearest block corner c (between blocks c − 1 and c on each axis) and
        // p's signed distance from it, in voxels.
        let c = [0, 1, 2].map(|a| (v[a] / edge).round_ties_even() as i64);
        let rho = [0, 1, 2].map(|a| v[a] - c[a] as f32 * edge);
        let mut blocks = [[0u32; 3]; 8];
        let mut delta = [0f32; 8];
        for (k, (b, d)) in blocks.iter_mut().zip(&mut delta).enumerate() {
            let o = [k & 1, (k >> 1) & 1, k >> 2];
            *b = [0, 1, 2].map(|a| clamp_block(a, c[a] - 1 + o[a] as i64));
            let entry = &self.index[(b[0] + self.grid[0] * (b[1] + self.grid[1] * b[2])) as usize];
            *d = 0.5 * edge / Self::samples_per_axis(entry);
        }
        let (mut sum, mut weights) = ([0.0; 4], 0.0);
        for k in 0..8 {
            let mut w = 1.0;
            for (a, r) in rho.iter().enumerate() {
                let bit = 1 << a;
                let e = mode.edge_weight(*r, delta[k & !bit], delta[k | bit]);
                w *= if k & bit != 0 { e } else { 1.0 - e };
            }
            if w > 0.0 {
                add_scaled(&mut sum, w, self.block_sample(blocks[k], v, fetch));
            }
            weights += w;
        }
        sum.map(|s| s / weights.max(1e-6))
    }

    /// The level of the block holding p (4 for an empty one), as adaptive sampling
    /// reads it (`block_level` in common/multires.wgsl).
    pub fn block_level(&self, p: [f32; 3]) -> u32 {
        let b = [0, 1, 2].map(|a| {
            let v = p[a].clamp(0.0, 1.0) * self.volume_dims[a] as f32;
            ((v / BLOCK_EDGE as f32).floor() as u32).min(self.grid[a] - 1)
        });
        let entry = &self.index[(b[0] + self.grid[0] * (b[1] + self.grid[1] * b[2])) as usize];
        entry.level.map_or(LEVELS as u32 - 1, u32::from)
    }

    /// Intrablock sampling: [`Atlas::sample`] with the nearest block only.
    pub fn sample_intrablock(&self, p: [f32; 3]) -> f32 {
        self.sample(p, BlockInterpolation::Intrablock)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use lumivox_volume::{ValueRange, Volume, VoxelData};

    /// The largest change between samples 1/64 voxel apart along x, over voxels
    /// 2 … 62 of a volume 64 wide, at the middle of y and z.
    pub(crate) fn largest_jump(atlas: &Atlas, mode: BlockInterpolation) -> f32 {
        let (mut worst, mut last) = (0.0f32, None::<f32>);
        for i in 0..(60 * 64) {
            let x = (2.0 + i as f32 / 64.0) / 64.0;
            let v = atlas.sample([x, 0.5, 0.5], mode);
            if let Some(l) = last {
                worst = worst.max((v - l).abs());
            }
            last = Some(v);
        }
        worst
    }

    /// The ramp x + 2y + 3z.
    pub(crate) fn ramp_volume(dims: [u32; 3]) -> Volume {
        let data = (0..dims[2])
            .flat_map(|z| {
                (0..dims[1])
                    .flat_map(move |y| (0..dims[0]).map(move |x| (x + 2 * y + 3 * z) as f32))
            })
            .collect();
        Volume::new(dims, VoxelData::F32(data)).unwrap()
    }

    fn all_at(volume: &MultiresVolume, level: u8) -> Selection {
        Selection {
            levels: vec![Some(level); volume.blocks.len()],
            bytes: 0,
            total_error: 0.0,
            mean_error: 0.0,
            full_bytes: 0,
        }
    }

    /// Trilinear sampling of the volume itself at texture coordinate p.
    fn reference(m: &MultiresVolume, volume: &Volume, p: [f32; 3]) -> f32 {
        let [lo, hi] = m.value_range;
        let d = volume.dims();
        let x = [0, 1, 2].map(|a| p[a] * d[a] as f32 - 0.5);
        let base = x.map(|q| q.floor());
        let mut value = 0.0;
        for k in 0..8u32 {
            let o = [k & 1, (k >> 1) & 1, k >> 2];
            let mut w = 1.0;
            let mut c = [0u32; 3];
            for a in 0..3 {
                let f = x[a] - base[a];
                w *= if o[a] == 1 { f } else { 1.0 - f };
                c[a] = (base[a] as i64 + i64::from(o[a])).clamp(0, i64::from(d[a]) - 1) as u32;
            }
            value += w * ((volume.get(c[0], c[1], c[2]) - lo) / (hi - lo)) as f32;
        }
        value
    }

    #[test]
    fn packing_places_every_block_and_its_samples() {
        let volume = ramp_volume([40, 24, 20]);
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        // Mixed levels: block i at level i mod 5, one empty.
        let mut s = all_at(&m, 0);
        for (i, l) in s.levels.iter_mut().enumerate() {
            *l = Some((i % LEVELS) as u8);
        }
        s.levels[1] = None;
        let atlas = Atlas::pack(&m, &s, 2048).unwrap();
        assert!(atlas.dims.iter().all(|d| d % 16 == 0));
        for (i, entry) in atlas.index.iter().enumerate() {
            assert_eq!(entry.level, s.levels[i]);
            if let Some(l) = entry.level {
                let e = level_edge(l as usize);
                let block = &m.blocks[i];
                for (x, y, z) in [(0, 0, 0), (e - 1, e - 1, e - 1), (e / 2, 0, e - 1)] {
                    let t = [
                        entry.offset[0] + x,
                        entry.offset[1] + y,
                        entry.offset[2] + z,
                    ];
                    assert_eq!(atlas.texel(t), block.value(l as usize, x, y, z));
                }
            }
        }
        // Too many pages for a small texture limit: an error that says what to do.
        let e = Atlas::pack(&m, &all_at(&m, 0), 16).unwrap_err();
        assert!(e.to_string().contains("lower the memory budget"), "{e}");
    }

    #[test]
    fn full_resolution_intrablock_sampling_matches_the_volume_inside_blocks_with_seams_at_faces() {
        let volume = ramp_volume([48, 32, 32]);
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        let atlas = Atlas::pack(&m, &all_at(&m, 0), 2048).unwrap();
        let (mut inside, mut seam) = (0.0f32, 0.0f32);
        for i in 0..200 {
            let t = i as f32 / 200.0;
            let p = [0.05 + 0.9 * t, 0.3 + 0.1 * t, 0.6];
            let d = (atlas.sample_intrablock(p) - reference(&m, &volume, p)).abs();
            // Within half a voxel of a block face the clamp shows.
            let v = p[0] * 48.0;
            let near_face = (v / 16.0 - (v / 16.0).round()).abs() * 16.0 < 0.5;
            if near_face {
                seam = seam.max(d);
            } else {
                inside = inside.max(d);
            }
        }
        assert!(inside < 1e-4, "inside blocks {inside}");
        assert!(
            seam > 1e-3,
            "the clamp leaves a seam at block faces ({seam})"
        );
    }

    #[test]
    fn a_coarse_level_samples_its_averages() {
        let volume = ramp_volume([32, 32, 32]);
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        let atlas = Atlas::pack(&m, &all_at(&m, 4), 2048).unwrap();
        // Level 4 is one value per block: every sample in the block is its mean.
        let mean = m.blocks[0].value(4, 0, 0, 0);
        for p in [[0.1, 0.1, 0.1], [0.45, 0.02, 0.3]] {
            assert!((atlas.sample_intrablock(p) - mean).abs() < 1e-6);
        }
    }

    #[test]
    fn interblock_interpolation_at_one_level_is_trilinear_across_block_faces() {
        let volume = ramp_volume([40, 32, 24]);
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        let atlas = Atlas::pack(&m, &all_at(&m, 0), 2048).unwrap();
        for mode in BlockInterpolation::ALL.into_iter().skip(1) {
            let mut worst = 0.0f32;
            for i in 0..400 {
                let t = i as f32 / 400.0;
                let p = [0.01 + 0.98 * t, 0.9 - 0.8 * t, 0.3 + 0.5 * t];
                worst = worst.max((atlas.sample(p, mode) - reference(&m, &volume, p)).abs());
            }
            assert!(worst < 1e-4, "{mode:?}: {worst}");
        }
    }

    #[test]
    fn interblock_interpolation_closes_the_seams_between_levels() {
        let volume = ramp_volume([64, 32, 32]);
        let m = MultiresVolume::build(&volume, ValueRange::Data, &|_, _| {}).unwrap();
        // Levels 0, 2, 4, 1 along x: every face joins two different levels.
        let mut s = all_at(&m, 0);
        for (i, l) in s.levels.iter_mut().enumerate() {
            *l = Some([0, 2, 4, 1][i % 4]);
        }
        let atlas = Atlas::pack(&m, &s, 2048).unwrap();
        let largest_jump = |mode| largest_jump(&atlas, mode);
        // The ramp rises 1/ (63 + 2·31 + 3·31) per voxel: 1/64 voxel changes it by
        // 7e-5; a seam jumps by about half a coarse block's slope.
        let ramp_per_step = 1.0 / 218.0 / 64.0;
        let intrablock = largest_jump(BlockInterpolation::Intrablock);
        assert!(
            intrablock > 100.0 * ramp_per_step,
            "intrablock {intrablock}"
        );
        for mode in BlockInterpolation::ALL.into_iter().skip(1) {
            let jump = largest_jump(mode);
            assert!(
                jump < 20.0 * ramp_per_step,
                "{mode:?} {jump} vs {ramp_per_step}"
            );
        }
    }
}
