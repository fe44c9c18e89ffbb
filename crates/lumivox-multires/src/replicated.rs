//! Sample replication, the comparison for interblock interpolation (tutorial,
//! "Memory Management"; Ljung et al. 2006 weigh the two): every block's slot keeps,
//! besides its own e³ samples, one layer of samples on each side taken from its
//! neighbours, (e + 2)³ in all, so that one trilinear fetch inside the slot
//! reaches across the block's faces.
//!
//! The layer at block-local position −½/e (and 1 + ½/e) is the neighbour's sample
//! there with intrablock sampling, at the neighbour's own level: between blocks of
//! one level this is the neighbour's border sample and the fetch is exactly
//! trilinear; between levels each side still interpolates towards its own
//! resampling of the other, so a smaller seam remains. The price is memory:
//! (e + 2)³ / e³ per block, 1.42 at 16³ and 8 at 2³. Precomputed gradients are not
//! replicated: a replicated atlas is lit with gradients taken on the fly.
//!
//! Slots are packed level by level (finest first) in rows, layers and shelves
//! along z of a texture whose x and y are near the cube root of the texels.

use rayon::prelude::*;

use crate::atlas::{Atlas, AtlasError, IndexEntry};
use crate::blocks::{BLOCK_EDGE, LEVELS, level_edge};

/// Samples per axis of a level-`l` slot with its replicated layers.
pub const fn replicated_edge(l: usize) -> u32 {
    level_edge(l) + 2
}

impl Atlas {
    /// This packed atlas's blocks, each with a layer of replicated samples on every
    /// side, in a texture of at most `max_dim` texels per axis.
    pub fn replicated(&self, max_dim: u32) -> Result<Self, AtlasError> {
        let mut by_level: [Vec<usize>; LEVELS] = Default::default();
        for (i, e) in self.index.iter().enumerate() {
            if let Some(l) = e.level {
                by_level[l as usize].push(i);
            }
        }
        let texels: u64 = (0..LEVELS)
            .map(|l| by_level[l].len() as u64 * u64::from(replicated_edge(l)).pow(3))
            .sum();
        let side = ((texels as f64).cbrt() * 1.05).ceil() as u32;
        let width = side.clamp(replicated_edge(0), max_dim.max(replicated_edge(0)));
        // Slot origins: rows along x, rows stacked along y, layers along z.
        let mut origins = vec![None; self.index.len()];
        let mut z = 0u32;
        for (l, blocks) in by_level.iter().enumerate() {
            let s = replicated_edge(l);
            let per_row = width / s;
            let per_layer = per_row * (width / s);
            for (k, &b) in blocks.iter().enumerate() {
                let k = k as u32;
                let layer = k / per_layer;
                let in_layer = k % per_layer;
                origins[b] = Some([
                    (in_layer % per_row) * s,
                    (in_layer / per_row) * s,
                    z + layer * s,
                ]);
            }
            z += (blocks.len() as u32).div_ceil(per_layer) * s;
        }
        let depth = z.max(1);
        if width > max_dim || depth > max_dim {
            return Err(AtlasError::TooLarge {
                pages: texels.div_ceil(u64::from(BLOCK_EDGE).pow(3)),
                max: max_dim,
            });
        }
        let dims = [width, width, depth];
        let (w, h) = (width as usize, width as usize);
        let mut texels = vec![0u16; w * h * depth as usize];
        // Each slot's samples, from this atlas's intrablock sampling.
        let slots: Vec<(usize, Vec<u16>)> = origins
            .par_iter()
            .enumerate()
            .filter_map(|(b, o)| o.map(|_| b))
            .map(|b| (b, self.replicated_slot(b)))
            .collect();
        for (b, values) in slots {
            let o = origins[b].expect("a slot");
            let s = replicated_edge(self.index[b].level.expect("a level") as usize) as usize;
            for z in 0..s {
                for y in 0..s {
                    let row = (o[0] as usize) + w * (o[1] as usize + y + h * (o[2] as usize + z));
                    texels[row..row + s].copy_from_slice(&values[s * (y + s * z)..][..s]);
                }
            }
        }
        let index = self
            .index
            .iter()
            .zip(&origins)
            .map(|(e, o)| IndexEntry {
                offset: o.unwrap_or([0; 3]),
                ..*e
            })
            .collect();
        Ok(Self {
            dims,
            texels,
            // Not replicated: a replicated atlas is lit with on-the-fly gradients.
            gradients: None,
            index,
            grid: self.grid,
            volume_dims: self.volume_dims,
            replicated: true,
        })
    }

    /// Block b's (e + 2)³ samples at block-local positions (j − ½)/e, j = 0 … e + 1.
    fn replicated_slot(&self, b: usize) -> Vec<u16> {
        let g = self.grid;
        let block = [
            b as u32 % g[0],
            (b as u32 / g[0]) % g[1],
            b as u32 / (g[0] * g[1]),
        ];
        let e = level_edge(self.index[b].level.expect("a level") as usize);
        let s = e + 2;
        let mut values = Vec::with_capacity((s * s * s) as usize);
        for z in 0..s {
            for y in 0..s {
                for x in 0..s {
                    let p = [x, y, z].map(|j| j as f32);
                    let p = [0, 1, 2].map(|a| {
                        let v = (block[a] * BLOCK_EDGE) as f32
                            + BLOCK_EDGE as f32 * (p[a] - 0.5) / e as f32;
                        v / self.volume_dims[a] as f32
                    });
                    let value = self.sample_intrablock(p);
                    values.push((value * 65535.0).round().clamp(0.0, 65535.0) as u16);
                }
            }
        }
        values
    }

    /// The twin of `replicated_texel` in common/multires.wgsl: one trilinear
    /// fetch in the slot of the block holding p.
    pub(crate) fn sample_replicated(&self, p: [f32; 3]) -> f32 {
        let edge = BLOCK_EDGE as f32;
        let v = [0, 1, 2].map(|a| p[a].clamp(0.0, 1.0) * self.volume_dims[a] as f32);
        let b = [0, 1, 2].map(|a| ((v[a] / edge).floor() as u32).min(self.grid[a] - 1));
        let entry = &self.index[(b[0] + self.grid[0] * (b[1] + self.grid[1] * b[2])) as usize];
        let Some(level) = entry.level else {
            return f32::from(entry.mean) / 65535.0;
        };
        let e = level_edge(level as usize) as f32;
        // Texel coordinates (texel centres at k + ½) of p in the slot.
        let t = [0, 1, 2].map(|a| {
            let local = ((v[a] - b[a] as f32 * edge) / edge).clamp(0.0, 1.0);
            entry.offset[a] as f32 + 1.0 + local * e - 0.5
        });
        let base = t.map(f32::floor);
        let mut value = 0.0;
        for k in 0..8u32 {
            let o = [k & 1, (k >> 1) & 1, k >> 2];
            let mut w = 1.0;
            let mut texel = [0u32; 3];
            for a in 0..3 {
                let f = t[a] - base[a];
                w *= if o[a] == 1 { f } else { 1.0 - f };
                texel[a] = base[a] as u32 + o[a];
            }
            value += w * self.texel(texel);
        }
        value
    }
}

#[cfg(test)]
mod tests {
    use crate::MultiresVolume;
    use crate::atlas::Atlas;
    use crate::lod::Selection;
    use lumivox_scene::multires::BlockInterpolation;
    use lumivox_volume::ValueRange;

    fn ramp(dims: [u32; 3]) -> MultiresVolume {
        let v = crate::atlas::tests::ramp_volume(dims);
        MultiresVolume::build(&v, ValueRange::Data, &|_, _| {}).unwrap()
    }

    fn levels(m: &MultiresVolume, f: impl Fn(usize) -> Option<u8>) -> Selection {
        Selection {
            levels: (0..m.blocks.len()).map(f).collect(),
            bytes: 0,
            total_error: 0.0,
            mean_error: 0.0,
            full_bytes: 0,
        }
    }

    /// Replication plans its selection without gradients, whatever the blocks
    /// carry: the same plan as from values alone, within the budget.
    #[test]
    fn a_replicated_plan_leaves_gradients_out() {
        let v = crate::atlas::tests::ramp_volume([48, 32, 32]);
        let with = MultiresVolume::build_with_gradients(
            &v,
            ValueRange::Data,
            Some(lumivox_scene::GradientFilter::Central),
            &|_, _| {},
        )
        .unwrap();
        let without = ramp([48, 32, 32]);
        let tf = lumivox_scene::TransferFunction::from_json(
            r#"{"points": [[0, 0,0,0,0], [1, 1,1,1,1]]}"#,
        )
        .unwrap();
        let budget = 64 << 10;
        let plan = |m: &MultiresVolume| {
            crate::plan_replicated_for_tf(m, &tf, ValueRange::Data, budget, 2048).unwrap()
        };
        let (a, b) = (plan(&with), plan(&without));
        assert!(a.atlas.replicated && a.atlas.gradients.is_none());
        assert_eq!(a.selection.levels, b.selection.levels);
        assert_eq!(a.atlas.texels, b.atlas.texels);
        assert!(a.gpu_bytes() <= budget);
    }

    #[test]
    fn at_one_level_replication_samples_like_interblock_interpolation() {
        let m = ramp([48, 32, 32]);
        let packed = Atlas::pack(&m, &levels(&m, |_| Some(0)), 2048).unwrap();
        let replicated = packed.replicated(2048).unwrap();
        for i in 0..400 {
            let t = i as f32 / 400.0;
            // Inside the volume by half a voxel: the clamp at its faces is alike.
            let p = [0.02 + 0.96 * t, 0.9 - 0.8 * t, 0.3 + 0.5 * t];
            let a = replicated.sample(p, BlockInterpolation::Intrablock);
            let b = packed.sample(p, BlockInterpolation::MaximumDistance);
            assert!((a - b).abs() < 1e-4, "at {p:?}: {a} vs {b}");
        }
    }

    #[test]
    fn between_levels_replication_narrows_the_seams_at_a_memory_price() {
        let m = ramp([64, 32, 32]);
        let s = levels(&m, |i| Some([0, 2, 4, 1][i % 4]));
        let packed = Atlas::pack(&m, &s, 2048).unwrap();
        let replicated = packed.replicated(2048).unwrap();
        use crate::atlas::tests::largest_jump;
        let intrablock = largest_jump(&packed, BlockInterpolation::Intrablock);
        let with_replication = largest_jump(&replicated, BlockInterpolation::Intrablock);
        let interblock = largest_jump(&packed, BlockInterpolation::MaximumDistance);
        assert!(
            with_replication < 0.5 * intrablock,
            "replicated {with_replication}, intrablock {intrablock}"
        );
        assert!(
            interblock <= with_replication,
            "{interblock} vs {with_replication}"
        );
        // (e + 2)³ / e³ more texels than the selection's samples.
        let samples: u64 = s
            .levels
            .iter()
            .flatten()
            .map(|&l| u64::from(crate::blocks::level_edge(l as usize)).pow(3))
            .sum();
        let slots: u64 = s
            .levels
            .iter()
            .flatten()
            .map(|&l| u64::from(super::replicated_edge(l as usize)).pow(3))
            .sum();
        assert!(replicated.texels.len() as u64 >= slots && slots > samples);
    }
}
