//! Uploads a volume to a filterable 3D texture (formats: see `lumivox_scene::texels`).
//!
//! Limits are checked before any resource is created. The upload is split into
//! z-slabs of at most 64 MiB so that the staging memory stays bounded.

use std::sync::atomic::{AtomicU64, Ordering};

use lumivox_scene::VolumeGeometry;
use lumivox_scene::bricks::{BrickLayout, DEFAULT_BRICK_SIZE};
use lumivox_scene::texels::{TexelFormat, Texels, value_map};
use lumivox_volume::{ValueRange, ValueSummary, Volume};

use crate::bricks::BrickGrid;
use crate::{GpuContext, RenderError};

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

pub(crate) fn next_id() -> u64 {
    NEXT_ID.fetch_add(1, Ordering::Relaxed)
}

const UPLOAD_SLAB_BYTES: usize = 64 << 20;

/// A volume resident on the GPU.
#[derive(Debug)]
pub struct GpuVolume {
    pub(crate) id: u64,
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub format: TexelFormat,
    pub geometry: VolumeGeometry,
    /// `data = texel · data_scale + data_offset`.
    data_affine: [f64; 2],
    /// Resolves value ranges (percentiles included) without the CPU volume.
    pub summary: ValueSummary,
    /// Brick min–max ranges and occupancy, for empty-space skipping.
    pub bricks: BrickGrid,
}

pub(crate) fn wgpu_format(format: TexelFormat) -> wgpu::TextureFormat {
    match format {
        TexelFormat::R8Unorm => wgpu::TextureFormat::R8Unorm,
        TexelFormat::R16Unorm => wgpu::TextureFormat::R16Unorm,
        TexelFormat::R16Float => wgpu::TextureFormat::R16Float,
        TexelFormat::R32Float => wgpu::TextureFormat::R32Float,
    }
}

impl GpuVolume {
    /// Uploads with bricks of [`DEFAULT_BRICK_SIZE`]³ voxels.
    pub fn upload(ctx: &GpuContext, volume: &Volume) -> Result<Self, RenderError> {
        Self::upload_with_bricks(ctx, volume, DEFAULT_BRICK_SIZE)
    }

    /// Uploads, with bricks of `brick_size`³ voxels (2 or more) for skipping.
    pub fn upload_with_bricks(
        ctx: &GpuContext,
        volume: &Volume,
        brick_size: u32,
    ) -> Result<Self, RenderError> {
        if volume.components() != 1 {
            return Err(RenderError::UnsupportedVolume(format!(
                "this volume has {} components per voxel ({}); rendering colour and multi-channel volumes is not built yet: \
                 `lumivox convert` to NRRD keeps it, or load one channel",
                volume.components(),
                volume.kind().name()
            )));
        }
        let dims = volume.dims();
        let max = ctx.device.limits().max_texture_dimension_3d;
        if dims.iter().any(|&d| d > max) {
            return Err(RenderError::VolumeTooLarge { dims, max });
        }
        let format = TexelFormat::choose(volume, ctx.texel_caps());
        let texels = Texels::encode(volume, format);
        let bpt = format.bytes_per_texel();
        let size = wgpu::Extent3d {
            width: dims[0],
            height: dims[1],
            depth_or_array_layers: dims[2],
        };
        let texture = ctx.scoped("creating the volume texture", |device| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some("lumivox volume"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: wgpu_format(format),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            })
        })?;
        let slice_bytes = dims[0] as usize * dims[1] as usize * bpt;
        let slices_per_slab = (UPLOAD_SLAB_BYTES / slice_bytes.max(1)).max(1) as u32;
        let mut z = 0;
        while z < dims[2] {
            let depth = slices_per_slab.min(dims[2] - z);
            let start = z as usize * slice_bytes;
            let end = start + depth as usize * slice_bytes;
            ctx.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z },
                    aspect: wgpu::TextureAspect::All,
                },
                &texels.bytes[start..end],
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(dims[0] * bpt as u32),
                    rows_per_image: Some(dims[1]),
                },
                wgpu::Extent3d {
                    depth_or_array_layers: depth,
                    ..size
                },
            );
            z += depth;
        }
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let bricks = BrickGrid::build(ctx, &view, BrickLayout::new(dims, brick_size))?;
        Ok(Self {
            id: next_id(),
            texture,
            view,
            format,
            geometry: VolumeGeometry::of(volume),
            data_affine: [texels.data_scale, texels.data_offset],
            summary: ValueSummary::of(volume),
            bricks,
        })
    }

    pub fn dims(&self) -> [u32; 3] {
        self.geometry.dims
    }

    /// `value` (data units) mapped to `[0, 1]` by `range`, as the kernels see it
    /// (not clamped).
    pub fn normalise(&self, range: ValueRange, value: f64) -> f32 {
        let [lo, hi] = range.resolve(&self.summary);
        let width = if hi > lo { hi - lo } else { 1.0 };
        ((value - lo) / width) as f32
    }

    /// `[value_scale, value_offset]` for the kernels, mapping `range` to `[0, 1]`.
    pub fn value_map(&self, range: ValueRange) -> [f32; 2] {
        value_map(
            self.data_affine[0],
            self.data_affine[1],
            range.resolve(&self.summary),
        )
    }
}
