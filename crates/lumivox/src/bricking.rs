//! Brick stores (`lumivox_multires::store`) from Zarr arrays larger than memory
//! (tutorial, "Out-of-Core Data Management"): the array is read one slab of 16
//! z-slices at a time through Zarr region reads, twice: once for its value range,
//! once to build and write the slab's blocks. No more than one slab of voxels and
//! its blocks is held at once.

use std::ops::Range;
use std::path::Path;

use lumivox_multires::store::{StoreError, StoreOptions, write_slabs};
use lumivox_volume::load::zarr::{self, ZarrOptions};
use lumivox_volume::{ValueRange, VolumeError};

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BrickingError {
    #[error(transparent)]
    Volume(#[from] VolumeError),
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// What [`zarr_to_store`] wrote.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bricked {
    pub dims: [u32; 3],
    /// Bytes of the level files.
    pub bytes: u64,
    /// The data values the blocks are normalised over.
    pub value_range: [f64; 2],
}

/// Writes the Zarr (or OME-Zarr) image at `input` (its level and region as
/// `options` say) as a brick store in `output`, a slab at a time, compressed and
/// with precomputed gradients as `store` says.
/// `progress(done, total)` counts slabs read over both passes.
pub fn zarr_to_store(
    input: &Path,
    options: &ZarrOptions,
    output: &Path,
    store: impl Into<StoreOptions>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Bricked, BrickingError> {
    let full = zarr::dims(input, options)?;
    let region: [Range<u64>; 3] = options
        .region
        .clone()
        .unwrap_or_else(|| std::array::from_fn(|a| 0..u64::from(full[a])));
    let dims: [u32; 3] =
        std::array::from_fn(|a| region[a].end.saturating_sub(region[a].start) as u32);
    let edge = lumivox_multires::BLOCK_EDGE;
    let slabs = dims[2].div_ceil(edge).max(1) as usize;
    let read = |z0: u32, z1: u32| {
        let z = region[2].start;
        zarr::load(
            input,
            &ZarrOptions {
                region: Some([
                    region[0].clone(),
                    region[1].clone(),
                    z + u64::from(z0)..z + u64::from(z1),
                ]),
                ..options.clone()
            },
        )
    };
    // Pass 1: the value range, and where the volume sits (from its first slab).
    let mut value_range = [f64::INFINITY, f64::NEG_INFINITY];
    let mut world_from_voxel = None;
    for s in 0..slabs as u32 {
        let slab = read(s * edge, ((s + 1) * edge).min(dims[2]))?;
        let [lo, hi] = slab.normalization_range(ValueRange::Data);
        value_range = [value_range[0].min(lo), value_range[1].max(hi)];
        world_from_voxel.get_or_insert(slab.world_from_voxel());
        progress(s as usize + 1, 2 * slabs);
    }
    let world_from_voxel = world_from_voxel.unwrap_or_default();
    // Pass 2: the blocks.
    let mut done = slabs;
    let bytes = write_slabs::<BrickingError>(
        output,
        dims,
        value_range,
        world_from_voxel,
        store,
        &mut |z0, z1| {
            done += 1;
            progress(done, 2 * slabs);
            Ok(read(z0, z1)?)
        },
        &|_, _| {},
    )?;
    Ok(Bricked {
        dims,
        bytes,
        value_range,
    })
}
