//! Where the atlas reads a block's samples: a [`MultiresVolume`] in memory, or a
//! brick store on disk (`crate::store`), which reads only the levels selected.

use std::borrow::Cow;

use crate::MultiresError;
use crate::blocks::{MultiresVolume, level_offset, level_voxels};

pub trait BlockSource: Sync {
    /// Level `level` of block `block`: `level_voxels(level)` values, x fastest.
    fn level_values(&self, block: usize, level: usize) -> Result<Cow<'_, [u16]>, MultiresError>;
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
}
