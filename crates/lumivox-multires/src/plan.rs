//! From a GPU memory budget to what the renderer uploads: the levels the TF-based
//! selection ([`crate::lod::select`]) chooses and the atlas that packs them.
//!
//! The budget covers everything the multiresolution volume keeps on the GPU: the
//! atlas (2 bytes per texel, pages included; 8 more in the gradient atlas when the
//! blocks carry precomputed gradients), the index (8 bytes per block) and the
//! renderer's per-block skipping grid (24 bytes per block). The selection is given
//! the budget less the per-block parts; if page rounding then overshoots, it is run
//! again with the excess taken off.

use std::time::{Duration, Instant};

use crate::atlas::{Atlas, PAGE_TEXELS};
use crate::blocks::LEVELS;
use crate::lod::{BlockClass, Selection, all_errors, select, tf_lookup};
use crate::{BlockSource, MultiresError, MultiresVolume};

/// The index texture's bytes per block (`Rgba16Uint`).
pub const INDEX_BYTES_PER_BLOCK: u64 = 8;
/// The renderer's skipping grid per block: min–max (8), occupancy, distance, its
/// scratch and its texture (4 each).
pub const SKIPPING_BYTES_PER_BLOCK: u64 = 24;
/// Atlas bytes per texel (`R16Unorm`).
pub const ATLAS_BYTES_PER_TEXEL: u64 = 2;
/// Gradient atlas bytes per texel (`Rgba16Float`: ∇, w unused).
pub const GRADIENT_BYTES_PER_TEXEL: u64 = 8;

/// Bytes one atlas texel takes on the GPU: its value, and with `gradients` its
/// gradient atlas texel.
pub const fn texel_bytes(gradients: bool) -> u64 {
    ATLAS_BYTES_PER_TEXEL
        + if gradients {
            GRADIENT_BYTES_PER_TEXEL
        } else {
            0
        }
}

/// A selection under a budget and its packed atlas.
#[derive(Debug, Clone)]
pub struct Plan {
    pub selection: Selection,
    pub atlas: Atlas,
    /// Errors and selection (what a TF change reruns).
    pub select_time: Duration,
    pub pack_time: Duration,
}

impl Plan {
    /// Everything the plan keeps on the GPU, in bytes.
    pub fn gpu_bytes(&self) -> u64 {
        self.atlas.bytes()
            + self.atlas.index.len() as u64 * (INDEX_BYTES_PER_BLOCK + SKIPPING_BYTES_PER_BLOCK)
    }
}

/// The table `table` (entries over `table_range` in data values, as the renderer's
/// value range maps them) resampled over the blocks' normalised values
/// (`volume.value_range`), so that [`crate::lod`] reads it at block values.
pub fn table_in_block_units(
    table: &[[f32; 4]],
    table_range: [f64; 2],
    block_range: [f64; 2],
) -> Vec<[f32; 4]> {
    let n = table.len();
    let width = table_range[1] - table_range[0];
    (0..n)
        .map(|i| {
            let data =
                block_range[0] + (block_range[1] - block_range[0]) * i as f64 / (n - 1) as f64;
            let s = if width > 0.0 {
                ((data - table_range[0]) / width).clamp(0.0, 1.0)
            } else {
                0.0
            };
            tf_lookup(table, s as f32)
        })
        .collect()
}

/// Every visible block at 1³: the least any selection takes.
fn coarsest_selection(errors: &[crate::LevelErrors]) -> Selection {
    Selection {
        levels: errors
            .iter()
            .map(|e| (e.class != BlockClass::Empty).then_some(LEVELS as u8 - 1))
            .collect(),
        bytes: 0,
        total_error: 0.0,
        mean_error: 0.0,
        full_bytes: 0,
    }
}

/// The levels with the least visible error for `table` (in block units) whose
/// atlas, index and skipping grid fit `budget_bytes`, packed for a 3D texture limit
/// of `max_dim` texels per axis.
pub fn plan(
    volume: &MultiresVolume,
    table: &[[f32; 4]],
    budget_bytes: u64,
    max_dim: u32,
) -> Result<Plan, MultiresError> {
    plan_from(volume, volume, table, budget_bytes, max_dim)
}

/// [`plan`] reading the selected levels from `source` (e.g. a brick store).
pub fn plan_from(
    volume: &MultiresVolume,
    source: &dyn BlockSource,
    table: &[[f32; 4]],
    budget_bytes: u64,
    max_dim: u32,
) -> Result<Plan, MultiresError> {
    let gradients = volume.gradients.is_some();
    plan_with(volume, source, table, budget_bytes, max_dim, gradients)
}

/// [`plan_from`], packing the gradient atlas (and counting its bytes) only if
/// `gradients`.
fn plan_with(
    volume: &MultiresVolume,
    source: &dyn BlockSource,
    table: &[[f32; 4]],
    budget_bytes: u64,
    max_dim: u32,
    gradients: bool,
) -> Result<Plan, MultiresError> {
    let started = Instant::now();
    let errors = all_errors(volume, table);
    let per_block = volume.blocks.len() as u64 * (INDEX_BYTES_PER_BLOCK + SKIPPING_BYTES_PER_BLOCK);
    let too_small = |needed| MultiresError::BudgetTooSmall {
        needed,
        budget: budget_bytes,
    };
    // What the coarsest selection takes on the GPU, pages included: the least
    // budget that works.
    let coarsest = coarsest_selection(&errors);
    let texel_bytes = texel_bytes(gradients);
    let least = Atlas::bytes_for(&coarsest, max_dim, texel_bytes)? + per_block;
    if least > budget_bytes {
        return Err(too_small(least));
    }
    let mut atlas_budget = budget_bytes - per_block;
    // Fit the pages first (no block is read), then pack once.
    let selection = loop {
        let selection =
            select(volume, &errors, atlas_budget, texel_bytes).map_err(|e| match e {
                MultiresError::BudgetTooSmall { .. } => too_small(least),
                e => e,
            })?;
        let bytes = Atlas::bytes_for(&selection, max_dim, texel_bytes)? + per_block;
        let over = bytes.saturating_sub(budget_bytes);
        if over == 0 {
            break selection;
        }
        atlas_budget = atlas_budget
            .checked_sub(over)
            .ok_or_else(|| too_small(least))?;
    };
    let select_time = started.elapsed();
    let packing = Instant::now();
    let atlas = Atlas::pack_with(volume, source, &selection, max_dim, gradients)?;
    Ok(Plan {
        selection,
        atlas,
        select_time,
        pack_time: packing.elapsed(),
    })
}

/// The levels with the least visible error for `table` (in block units) whose
/// blocks pack into at most `pages` pages of 16³ texels: what a streamed atlas of
/// that many pages ([`crate::stream`]) holds. A TF change reruns only this.
pub fn select_for_pages(
    volume: &MultiresVolume,
    table: &[[f32; 4]],
    pages: u64,
) -> Result<Selection, MultiresError> {
    let errors = all_errors(volume, table);
    let texel_bytes = volume.atlas_texel_bytes();
    let page_bytes = PAGE_TEXELS * texel_bytes;
    let coarsest = coarsest_selection(&errors);
    let too_small = MultiresError::BudgetTooSmall {
        needed: Atlas::pages_for(&coarsest) * page_bytes,
        budget: pages * page_bytes,
    };
    let mut atlas_budget = pages * page_bytes;
    loop {
        let selection = match select(volume, &errors, atlas_budget, texel_bytes) {
            Err(MultiresError::BudgetTooSmall { .. }) => return Err(too_small),
            other => other?,
        };
        let over = Atlas::pages_for(&selection).saturating_sub(pages);
        if over == 0 {
            return Ok(selection);
        }
        atlas_budget = match atlas_budget.checked_sub(over * page_bytes) {
            Some(b) => b,
            None => return Err(too_small),
        };
    }
}

/// [`plan`] for a transfer function as the renderer applies it: baked per unit
/// length over the value range `range` (resolved against the volume's summary).
pub fn plan_for_tf(
    volume: &MultiresVolume,
    tf: &lumivox_scene::TransferFunction,
    range: lumivox_volume::ValueRange,
    budget_bytes: u64,
    max_dim: u32,
) -> Result<Plan, MultiresError> {
    plan_for_tf_from(volume, volume, tf, range, budget_bytes, max_dim)
}

/// [`plan_for_tf`] reading the selected levels from `source`.
pub fn plan_for_tf_from(
    volume: &MultiresVolume,
    source: &dyn BlockSource,
    tf: &lumivox_scene::TransferFunction,
    range: lumivox_volume::ValueRange,
    budget_bytes: u64,
    max_dim: u32,
) -> Result<Plan, MultiresError> {
    let table = table_in_block_units(
        &tf.bake(None),
        range.resolve(&volume.summary),
        volume.value_range,
    );
    plan_from(volume, source, &table, budget_bytes, max_dim)
}

/// [`plan_for_tf`] with replicated samples ([`Atlas::replicated`]): its larger
/// atlas is fitted to the same `budget_bytes` by planning the packed selection
/// under a smaller budget until the replicated atlas fits. It holds no gradients
/// (lit frames take them on the fly), whatever the blocks carry.
pub fn plan_replicated_for_tf(
    volume: &MultiresVolume,
    tf: &lumivox_scene::TransferFunction,
    range: lumivox_volume::ValueRange,
    budget_bytes: u64,
    max_dim: u32,
) -> Result<Plan, MultiresError> {
    let table = table_in_block_units(
        &tf.bake(None),
        range.resolve(&volume.summary),
        volume.value_range,
    );
    let mut packed_budget = budget_bytes;
    for _ in 0..16 {
        let mut plan = plan_with(volume, volume, &table, packed_budget, max_dim, false).map_err(
            |e| match e {
                MultiresError::BudgetTooSmall { needed, .. } => MultiresError::BudgetTooSmall {
                    needed,
                    budget: budget_bytes,
                },
                e => e,
            },
        )?;
        let packing = Instant::now();
        let replicated = plan.atlas.replicated(max_dim);
        plan.pack_time += packing.elapsed();
        let bytes = match replicated {
            Ok(atlas) => {
                plan.atlas = atlas;
                plan.gpu_bytes()
            }
            // Beyond the texture limit: fewer fine blocks, as over budget.
            Err(crate::AtlasError::TooLarge { .. }) => budget_bytes.saturating_mul(2),
        };
        if bytes <= budget_bytes {
            return Ok(plan);
        }
        packed_budget = (packed_budget as f64 * budget_bytes as f64 / bytes as f64 * 0.98) as u64;
    }
    Err(MultiresError::BudgetTooSmall {
        needed: budget_bytes.saturating_mul(2),
        budget: budget_bytes,
    })
}
