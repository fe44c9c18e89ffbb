//! Multiresolution volumes for lumivox: flat blocking and level-of-detail selection
//! driven by the transfer function (tutorial, "Memory Management"; Ljung, Lundström
//! & Ynnerman, "Transfer Function Based Adaptive Decompression for Volume Rendering
//! of Large Medical Data Sets", 2004).
//!
//! - [`blocks`]: the volume cut into 16³ blocks, each kept at 16³, 8³, 4³, 2³ and 1³
//!   by average downsampling, with its value range and a histogram summary that
//!   says, per value bin, which value each level shows its voxels with;
//! - [`lod`]: per block and transfer function, its class (empty, homogeneous,
//!   varying) and each level's visible error as a CIE L\*u\*v\* ΔE estimated from
//!   the summary; then the levels that minimise the total error under a memory
//!   budget;
//! - [`atlas`]: the selected blocks packed into one 3D texture of 16³ pages with an
//!   index of levels and offsets, and intrablock sampling with the inset δ(l);
//! - [`plan`]: from a GPU memory budget to the selection and its atlas;
//! - [`store`]: the brick store on disk, read level by level;
//! - [`stream`]: an atlas of fixed size filled from a store in the background,
//!   an LRU cache of block slots, coarse first;
//! - [`color`]: CIE L\*u\*v\* and ΔE\*uv of the transfer function's colours.
//!
//! Preprocessing runs over the blocks in parallel (rayon) and reports its progress;
//! a TF change reruns only [`lod`], which reads the summaries and not the voxels.

pub mod atlas;
pub mod blocks;
mod blocks_source;
pub mod color;
pub mod lod;
pub mod plan;
mod replicated;
pub mod store;
pub mod stream;

pub use atlas::{Atlas, AtlasError};
pub use blocks::BlockSource;
pub use blocks::{BLOCK_EDGE, Block, LEVELS, MultiresVolume};
pub use blocks_source::{LevelSamples, gradient_texels};
pub use lod::{BlockClass, LevelErrors, Selection};
pub use plan::{
    Plan, plan, plan_for_tf, plan_for_tf_from, plan_from, plan_replicated_for_tf, select_for_pages,
    table_in_block_units,
};

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MultiresError {
    #[error(
        "a memory budget of {budget} bytes cannot hold even the coarsest level of every \
         visible block ({needed} bytes); raise the budget"
    )]
    BudgetTooSmall { needed: u64, budget: u64 },
    #[error("the volume has {0} components; multiresolution blocking takes scalar volumes")]
    NotScalar(u8),
    #[error(transparent)]
    Atlas(#[from] AtlasError),
    #[error("this multiresolution volume keeps its blocks on disk: read them from its brick store")]
    NotInMemory,
    #[error(transparent)]
    Store(#[from] crate::store::StoreError),
    #[error("could not start a block reader thread: {0}")]
    Reader(std::io::Error),
    #[error(
        "this multiresolution volume has no precomputed gradients: build its blocks with \
         them (`MultiresVolume::build_with_gradients`), or write its brick store with \
         `lumivox convert --bricked --gradients central`"
    )]
    NoGradients,
    #[error("a block reader stopped unexpectedly; the blocks it read show their means")]
    ReadersStopped,
}
