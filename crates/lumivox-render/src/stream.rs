//! A multiresolution volume streamed from its brick store while frames go on (the
//! bookkeeping and its reasons: `lumivox_multires::stream`).
//!
//! [`GpuVolume::stream_multires`] sizes the atlas texture by the GPU budget (its
//! pages are what the budget leaves after the index and skipping grid) and uploads
//! an index in which every block shows its mean: the first frame draws the whole
//! volume at 1³ per block without reading the disk. [`VolumeStream::retarget_tf`]
//! selects the levels for a transfer function within the atlas's pages; each
//! frame, [`VolumeStream::update`] writes the blocks that have arrived into their
//! slots and the changed index slices, never waiting for a read.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::volume_texture::{
    AtlasFormat, GRADIENT_ATLAS_FORMAT, MultiresParts, create_texture_3d, next_id,
};
use crate::{GpuContext, GpuVolume, MultiresResidency, RenderError};
use lumivox_multires::stream::{
    BlockStream, StreamConfig, StreamStats, page_grid_within, pages_for_budget,
};
use lumivox_multires::{
    BlockSource, LEVELS, MultiresError, MultiresVolume, Selection, select_for_pages,
    table_in_block_units,
};

/// The streaming side of a [`GpuVolume`] made by [`GpuVolume::stream_multires`].
#[derive(Debug)]
pub struct VolumeStream {
    blocks: BlockStream,
    format: AtlasFormat,
    per_block_bytes: u64,
    last_select_time: Duration,
}

/// What one [`VolumeStream::update`] did, and what is left.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StreamFrame {
    pub blocks_uploaded: usize,
    pub bytes_uploaded: u64,
    /// z-slices of the block index rewritten.
    pub index_slices: usize,
    /// Blocks whose wanted level is not shown yet (0: the volume is complete).
    pub unmet: usize,
    pub in_flight: usize,
}

impl GpuVolume {
    /// A multiresolution volume whose levels `source` (a brick store) reads in
    /// the background, drawn from an atlas that fits `budget_bytes` together with
    /// the block index and the skipping grid. It starts with every block at its
    /// mean; [`VolumeStream::retarget_tf`] says which levels to bring in.
    pub fn stream_multires(
        ctx: &GpuContext,
        volume: &MultiresVolume,
        source: Arc<dyn BlockSource + Send + Sync>,
        budget_bytes: u64,
        config: StreamConfig,
    ) -> Result<(Self, VolumeStream), RenderError> {
        let max = ctx.device.limits().max_texture_dimension_3d;
        if volume.grid.iter().any(|&d| d > max) {
            return Err(RenderError::VolumeTooLarge {
                dims: volume.grid,
                max,
            });
        }
        let blocks = volume.blocks.len() as u64;
        let texel_bytes = volume.atlas_texel_bytes();
        let pages = pages_for_budget(budget_bytes, blocks, texel_bytes);
        let per_block_bytes = blocks
            * (lumivox_multires::plan::INDEX_BYTES_PER_BLOCK
                + lumivox_multires::plan::SKIPPING_BYTES_PER_BLOCK);
        let page_grid = page_grid_within(pages, max).ok_or(MultiresError::BudgetTooSmall {
            needed: per_block_bytes + page_bytes(texel_bytes),
            budget: budget_bytes,
        })?;
        let stream = BlockStream::new(volume, source, page_grid, config)?;
        let atlas_dims = stream.atlas_dims();
        let format = AtlasFormat::of(ctx);
        let texture = create_texture_3d(ctx, "lumivox streamed atlas", atlas_dims, format.wgpu())?;
        let gradients = match volume.gradients {
            Some(filter) => Some((
                create_texture_3d(
                    ctx,
                    "lumivox streamed gradient atlas",
                    atlas_dims,
                    GRADIENT_ATLAS_FORMAT,
                )?,
                filter,
            )),
            None => None,
        };
        let index_texels: Vec<[u16; 4]> = (0..volume.grid[2])
            .flat_map(|z| stream.index_slice(z))
            .collect();
        let residency = MultiresResidency {
            atlas_dims,
            gpu_bytes: stream.capacity_pages() * page_bytes(texel_bytes) + per_block_bytes,
            reduction: 0.0,
            mean_error: 0.0,
            blocks_per_level: [0; LEVELS],
            empty_blocks: volume.blocks.len(),
            replicated_samples: false,
        };
        let parts = MultiresParts {
            texture,
            format,
            gradients,
        };
        let gpu = Self::from_multires_parts(ctx, volume, parts, &index_texels, residency)?;
        Ok((
            gpu,
            VolumeStream {
                blocks: stream,
                format,
                per_block_bytes,
                last_select_time: Duration::ZERO,
            },
        ))
    }
}

/// Bytes of one atlas page at `texel_bytes` per texel (both atlases).
fn page_bytes(texel_bytes: u64) -> u64 {
    lumivox_multires::atlas::PAGE_TEXELS * texel_bytes
}

/// Writes `bytes` into the box `write` names of `texture`, `texel_bytes` a texel.
fn write_box(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    write: &lumivox_multires::stream::AtlasWrite,
    bytes: &[u8],
    texel_bytes: u32,
) {
    let [ex, ey, ez] = write.extent;
    ctx.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: write.offset[0],
                y: write.offset[1],
                z: write.offset[2],
            },
            aspect: wgpu::TextureAspect::All,
        },
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(ex * texel_bytes),
            rows_per_image: Some(ey),
        },
        wgpu::Extent3d {
            width: ex,
            height: ey,
            depth_or_array_layers: ez,
        },
    );
}

impl VolumeStream {
    /// Selects the levels with the least visible error for `tf` (over `range`)
    /// that fit the atlas, and starts bringing them in; levels still resident
    /// show at once. Returns the selection.
    pub fn retarget_tf(
        &mut self,
        gpu: &mut GpuVolume,
        volume: &MultiresVolume,
        tf: &lumivox_scene::TransferFunction,
        range: lumivox_volume::ValueRange,
    ) -> Result<Selection, RenderError> {
        let started = Instant::now();
        let table = table_in_block_units(
            &tf.bake(None),
            range.resolve(&volume.summary),
            volume.value_range,
        );
        let selection = select_for_pages(volume, &table, self.blocks.capacity_pages())?;
        self.last_select_time = started.elapsed();
        self.retarget(gpu, &selection);
        Ok(selection)
    }

    /// Wants `selection`'s levels (of this volume; at most the atlas's pages,
    /// `lumivox_multires::Atlas::pages_for`).
    pub fn retarget(&mut self, gpu: &mut GpuVolume, selection: &Selection) {
        self.blocks.retarget(selection);
        if let Some(residency) = &mut gpu.multires {
            residency.select(selection);
        }
    }

    /// Uploads the blocks that have arrived (up to the configured bytes) and the
    /// index slices they change; returns at once whatever the readers are doing.
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        gpu: &mut GpuVolume,
    ) -> Result<StreamFrame, RenderError> {
        let update = self.blocks.update()?;
        let mut frame = StreamFrame {
            blocks_uploaded: update.blocks,
            index_slices: update.index_slices.len(),
            ..Default::default()
        };
        for write in &update.writes {
            let bytes = self.format.bytes(&write.values);
            frame.bytes_uploaded += bytes.len() as u64;
            write_box(ctx, &gpu.texture, write, &bytes, 2);
            if let Some(atlas) = &gpu.gradient_atlas {
                let bytes: &[u8] = bytemuck::cast_slice(&write.gradients);
                frame.bytes_uploaded += bytes.len() as u64;
                write_box(ctx, &atlas.texture, write, bytes, 8);
            }
        }
        let grid = gpu.block_index_texture.size();
        for &z in &update.index_slices {
            let texels = self.blocks.index_slice(z);
            ctx.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &gpu.block_index_texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z },
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(&texels),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(grid.width * 8),
                    rows_per_image: Some(grid.height),
                },
                wgpu::Extent3d {
                    depth_or_array_layers: 1,
                    ..grid
                },
            );
        }
        if !update.writes.is_empty() || !update.index_slices.is_empty() {
            // New values: light caches and path-traced accumulation start again.
            gpu.content_id = next_id();
            // The writes go in a submission of their own, ahead of the next frame.
            ctx.queue.submit([]);
        }
        frame.unmet = self.blocks.unmet();
        frame.in_flight = self.blocks.in_flight();
        Ok(frame)
    }

    /// Blocks whose wanted level is not shown yet.
    pub fn unmet(&self) -> usize {
        self.blocks.unmet()
    }

    /// Whether every wanted level is shown and uploaded (and no read error waits
    /// to be reported by the next update).
    pub fn is_complete(&self) -> bool {
        self.blocks.is_complete()
    }

    pub fn stats(&self) -> StreamStats {
        self.blocks.stats()
    }

    /// Pages of the atlas (16³ texels each).
    pub fn capacity_pages(&self) -> u64 {
        self.blocks.capacity_pages()
    }

    /// Levels resident in the atlas, wanted or cached.
    pub fn resident_levels(&self) -> usize {
        self.blocks.resident_levels()
    }

    /// How long the last [`VolumeStream::retarget_tf`] took to estimate the
    /// errors and select.
    pub fn select_time(&self) -> Duration {
        self.last_select_time
    }

    /// The index and skipping grid's bytes on the GPU.
    pub fn per_block_bytes(&self) -> u64 {
        self.per_block_bytes
    }
}
