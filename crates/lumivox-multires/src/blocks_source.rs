//! Where the atlas reads a block's samples: a [`MultiresVolume`] in memory, or a
//! brick store on disk (`crate::store`), which reads only the levels selected.

use std::borrow::Cow;

use crate::MultiresError;
use crate::blocks::{MultiresVolume, level_offset, level_voxels};

pub trait BlockSource: Sync {
    /// Level `level` of block `block`: `level_voxels(level)` values, x fastest.
    fn level_values(&self, block: usize, level: usize) -> Result<Cow<'_, [u16]>, MultiresError>;

    /// Level `level`'s precomputed gradients of block `block`, one per value
    /// (half-float bits, xyz), where the source has them.
    fn level_gradients(
        &self,
        block: usize,
        level: usize,
    ) -> Result<Cow<'_, [[u16; 3]]>, MultiresError> {
        let _ = (block, level);
        Err(MultiresError::NoGradients)
    }

    /// A level's samples as the atlas holds them: its values and, if `gradients`,
    /// its gradient texels ([`gradient_texels`]).
    fn level_samples(
        &self,
        block: usize,
        level: usize,
        gradients: bool,
    ) -> Result<LevelSamples, MultiresError> {
        let values = self.level_values(block, level)?.into_owned();
        let gradients = if gradients {
            gradient_texels(&self.level_gradients(block, level)?)
        } else {
            Vec::new()
        };
        Ok(LevelSamples { values, gradients })
    }
}

/// One block's level as the atlas holds it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LevelSamples {
    /// Normalised values × 65535, x fastest.
    pub values: Vec<u16>,
    /// The gradient atlas's texels (`Rgba16Float` bits: ∇ per voxel, w unused),
    /// one per value; empty when the atlas holds no gradients.
    pub gradients: Vec<[u16; 4]>,
}

/// The gradient atlas's texels of a level: ∇s as half floats, w zero (there is no
/// three-channel texture format). A lit sample takes its value from the value
/// atlas, at its 16 bits.
pub fn gradient_texels(gradients: &[[u16; 3]]) -> Vec<[u16; 4]> {
    gradients.iter().map(|g| [g[0], g[1], g[2], 0]).collect()
}

impl BlockSource for MultiresVolume {
    fn level_values(&self, block: usize, level: usize) -> Result<Cow<'_, [u16]>, MultiresError> {
        let values = &self.blocks[block].values;
        let start = level_offset(level);
        values
            .get(start..start + level_voxels(level))
            .map(Cow::Borrowed)
            .ok_or(MultiresError::NotInMemory)
    }

    fn level_gradients(
        &self,
        block: usize,
        level: usize,
    ) -> Result<Cow<'_, [[u16; 3]]>, MultiresError> {
        if self.gradients.is_none() {
            return Err(MultiresError::NoGradients);
        }
        let start = level_offset(level);
        self.blocks[block]
            .gradients
            .get(start..start + level_voxels(level))
            .map(Cow::Borrowed)
            .ok_or(MultiresError::NotInMemory)
    }
}
