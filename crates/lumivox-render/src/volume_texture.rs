//! Uploads a volume to filterable textures (formats: see `lumivox_scene::texels`)
//! in one of two layouts ([`VolumeLayout`]): a 3D texture, or slice pairs, a 2D
//! array texture whose layer z holds slices z and z + 1, so that a trilinear
//! sample is one bilinear sample and a lerp (`common/classify.wgsl`). Or a
//! multiresolution volume's packed atlas and block index
//! ([`GpuVolume::upload_multires`]; the kernels then sample it through
//! `common/multires.wgsl`).
//!
//! Limits are checked before any resource is created. The upload is split into
//! z-slabs of at most 64 MiB so that the staging memory stays bounded.

use std::borrow::Cow;
use std::sync::atomic::{AtomicU64, Ordering};

use lumivox_scene::VolumeGeometry;
use lumivox_scene::bricks::{BrickLayout, DEFAULT_BRICK_SIZE};
use lumivox_scene::texels::{TexelFormat, Texels, value_map};
use lumivox_volume::{ValueRange, ValueSummary, Volume};

use lumivox_multires::{MultiresVolume, Plan};

use crate::bricks::{BrickGrid, VolumeViews};
use crate::passes::VolumeSampling;
use crate::{GpuContext, RenderError};

static NEXT_ID: AtomicU64 = AtomicU64::new(8);

/// Ids are multiples of 8, so that a volume's caches can be keyed by
/// [`GpuVolume::sampled_id`].
pub(crate) fn next_id() -> u64 {
    NEXT_ID.fetch_add(8, Ordering::Relaxed)
}

const UPLOAD_SLAB_BYTES: usize = 64 << 20;

/// How a plain volume's values are stored on the GPU (the shaders'
/// `VOLUME_LAYOUT`). Both give the same trilinear samples; they differ in what a
/// sample costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VolumeLayout {
    /// One 3D texture; the sampler reads a sample's eight corners.
    Texture3d,
    /// A 2D array texture of two-channel texels: layer z holds slices z and
    /// min(z + 1, D − 1), so one bilinear sample of a layer reads the eight corners
    /// in four texels and the shader interpolates between the two slices. Twice
    /// the memory. On lavapipe a DVR frame is about a fifth faster
    /// (docs/performance.md); a GPU's 3D sampler needs no help, so GPUs keep 3D.
    SlicePairs,
}

impl VolumeLayout {
    /// The shaders' `VOLUME_LAYOUT`.
    pub fn shader_id(self) -> u32 {
        match self {
            Self::Texture3d => 0,
            Self::SlicePairs => 1,
        }
    }

    /// Slice pairs on a CPU device (lavapipe), where they are faster, if the
    /// volume fits its 2D array limits; else a 3D texture.
    pub fn preferred(ctx: &GpuContext, dims: [u32; 3]) -> Self {
        let on_cpu = ctx.info.device_type == wgpu::DeviceType::Cpu;
        if on_cpu && Self::SlicePairs.fits(ctx, dims) {
            Self::SlicePairs
        } else {
            Self::Texture3d
        }
    }

    fn fits(self, ctx: &GpuContext, dims: [u32; 3]) -> bool {
        let limits = ctx.device.limits();
        match self {
            Self::Texture3d => dims.iter().all(|&d| d <= limits.max_texture_dimension_3d),
            Self::SlicePairs => {
                dims[0] <= limits.max_texture_dimension_2d
                    && dims[1] <= limits.max_texture_dimension_2d
                    && dims[2] <= limits.max_texture_array_layers
            }
        }
    }

    /// The texture format holding a pair of `format` values, or one.
    fn wgpu_format(self, format: TexelFormat) -> wgpu::TextureFormat {
        match (self, format) {
            (Self::Texture3d, f) => wgpu_format(f),
            (Self::SlicePairs, TexelFormat::R8Unorm) => wgpu::TextureFormat::Rg8Unorm,
            (Self::SlicePairs, TexelFormat::R16Unorm) => wgpu::TextureFormat::Rg16Unorm,
            (Self::SlicePairs, TexelFormat::R16Float) => wgpu::TextureFormat::Rg16Float,
            (Self::SlicePairs, TexelFormat::R32Float) => wgpu::TextureFormat::Rg32Float,
        }
    }
}

/// The texels of slice pairs from one value per texel (`bpt` bytes, x fastest):
/// texel (x, y, z) holds the values at z and min(z + 1, D − 1), layers `layers`.
fn slice_pair_bytes(
    values: &[u8],
    dims: [u32; 3],
    bpt: usize,
    layers: std::ops::Range<u32>,
) -> Vec<u8> {
    let slice = dims[0] as usize * dims[1] as usize * bpt;
    let mut out = Vec::with_capacity(2 * slice * layers.len());
    for z in layers {
        let here = &values[z as usize * slice..][..slice];
        let next_z = (z + 1).min(dims[2] - 1) as usize;
        let next = &values[next_z * slice..][..slice];
        for (a, b) in here.chunks_exact(bpt).zip(next.chunks_exact(bpt)) {
            out.extend_from_slice(a);
            out.extend_from_slice(b);
        }
    }
    out
}

/// A volume resident on the GPU.
#[derive(Debug)]
pub struct GpuVolume {
    /// Names the volume's resources (bind groups stay valid while it lives).
    pub(crate) id: u64,
    /// Names its values: a streamed volume takes a new one whenever blocks
    /// arrive, so that what was computed from the old values is computed again.
    pub(crate) content_id: u64,
    /// The values: the 3D texture or the slice pairs of a plain volume (see
    /// `layout`), a multiresolution volume's atlas.
    pub texture: wgpu::Texture,
    /// How a plain volume is stored ([`VolumeLayout::Texture3d`] for an atlas).
    pub layout: VolumeLayout,
    /// Binding 1 of the kernels: the 3D texture or atlas; a 1-texel placeholder
    /// for slice pairs.
    pub(crate) view: wgpu::TextureView,
    /// Binding 11: the slice pairs; a 1-texel placeholder otherwise.
    pub(crate) slices: wgpu::TextureView,
    /// The format of one value (the slice pairs hold two per texel).
    pub format: TexelFormat,
    pub geometry: VolumeGeometry,
    /// `data = texel · data_scale + data_offset`.
    pub(crate) data_affine: [f64; 2],
    /// Resolves value ranges (percentiles included) without the CPU volume.
    pub summary: ValueSummary,
    /// Brick min–max ranges and occupancy, for empty-space skipping.
    pub bricks: BrickGrid,
    /// A multiresolution volume's block index (`Rgba16Uint`, one texel per block);
    /// one placeholder texel for a plain volume.
    pub(crate) block_index: wgpu::TextureView,
    pub(crate) block_index_texture: wgpu::Texture,
    /// What a multiresolution volume keeps resident; `None` for a plain volume.
    pub multires: Option<MultiresResidency>,
    /// A multiresolution volume's precomputed gradients, when its blocks carry
    /// them: lit with these when precomputed gradients of their filter are asked.
    pub(crate) gradient_atlas: Option<GradientAtlas>,
}

/// The gradient atlas: ∇s per texel of the value atlas (`Rgba16Float`, w unused).
#[derive(Debug, Clone)]
pub(crate) struct GradientAtlas {
    pub(crate) texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
    pub(crate) filter: lumivox_scene::GradientFilter,
}

/// The gradient atlas's format and texel bytes.
pub(crate) const GRADIENT_ATLAS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The resident part of a multiresolution volume.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiresResidency {
    pub atlas_dims: [u32; 3],
    /// Atlas, index and skipping grid on the GPU.
    pub gpu_bytes: u64,
    /// Visible blocks at full resolution over the selected bytes.
    pub reduction: f64,
    /// The selection's estimated mean ΔE per visible voxel.
    pub mean_error: f64,
    /// Blocks per level (finest first) and empty blocks.
    pub blocks_per_level: [usize; lumivox_multires::LEVELS],
    pub empty_blocks: usize,
    /// The atlas keeps replicated samples around each block
    /// (`lumivox_multires::Atlas::replicated`): it is sampled with one fetch, and
    /// the interblock interpolation setting does not apply.
    pub replicated_samples: bool,
}

impl MultiresResidency {
    /// Takes `selection`'s figures: reduction, estimated error, blocks per level.
    pub(crate) fn select(&mut self, selection: &lumivox_multires::Selection) {
        let mut blocks_per_level = [0; lumivox_multires::LEVELS];
        for l in selection.levels.iter().flatten() {
            blocks_per_level[*l as usize] += 1;
        }
        self.reduction = selection.reduction();
        self.mean_error = selection.mean_error;
        self.blocks_per_level = blocks_per_level;
        self.empty_blocks = selection.levels.iter().filter(|l| l.is_none()).count();
    }
}

/// How an atlas's 16-bit fractions are stored: normalised where the device has
/// 16-bit norm formats, else half floats (the same bytes, 11 bits of precision).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AtlasFormat {
    Norm16,
    Half,
}

impl AtlasFormat {
    pub(crate) fn of(ctx: &GpuContext) -> Self {
        if ctx.texel_caps().norm16 {
            Self::Norm16
        } else {
            Self::Half
        }
    }

    pub(crate) fn wgpu(self) -> wgpu::TextureFormat {
        match self {
            Self::Norm16 => wgpu::TextureFormat::R16Unorm,
            Self::Half => wgpu::TextureFormat::R16Float,
        }
    }

    fn texel_format(self) -> TexelFormat {
        match self {
            Self::Norm16 => TexelFormat::R16Unorm,
            Self::Half => TexelFormat::R16Float,
        }
    }

    /// Texel bytes of `values` (fractions × 65535).
    pub(crate) fn bytes(self, values: &[u16]) -> Vec<u8> {
        match self {
            Self::Norm16 => bytemuck::cast_slice(values).to_vec(),
            Self::Half => values
                .iter()
                .flat_map(|&v| half::f16::from_f32(f32::from(v) / 65535.0).to_le_bytes())
                .collect(),
        }
    }
}

/// A multiresolution volume's atlas textures: values (in `format`), and the
/// gradient atlas with its filter if the blocks carry gradients.
pub(crate) struct MultiresParts {
    pub(crate) texture: wgpu::Texture,
    pub(crate) format: AtlasFormat,
    pub(crate) gradients: Option<(wgpu::Texture, lumivox_scene::GradientFilter)>,
}

/// The `MULTIRES` constant of an atlas with replicated samples.
pub const REPLICATED_SAMPLING: u32 = 5;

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

    /// Uploads, with bricks of `brick_size`³ voxels (2 or more) for skipping, in
    /// the device's [`VolumeLayout::preferred`] layout.
    pub fn upload_with_bricks(
        ctx: &GpuContext,
        volume: &Volume,
        brick_size: u32,
    ) -> Result<Self, RenderError> {
        let layout = VolumeLayout::preferred(ctx, volume.dims());
        Self::upload_with_layout(ctx, volume, brick_size, layout)
    }

    /// Uploads with bricks of `brick_size`³ voxels, stored in `layout`.
    pub fn upload_with_layout(
        ctx: &GpuContext,
        volume: &Volume,
        brick_size: u32,
        layout: VolumeLayout,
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
        if !layout.fits(ctx, dims) {
            let limits = ctx.device.limits();
            return Err(match layout {
                VolumeLayout::Texture3d => RenderError::VolumeTooLarge {
                    dims,
                    max: limits.max_texture_dimension_3d,
                },
                VolumeLayout::SlicePairs => RenderError::UnsupportedVolume(format!(
                    "volume {dims:?} does not fit slice pairs on this device (at most {} \
                     texels in x and y and {} slices); upload it as a 3D texture \
                     (VolumeLayout::Texture3d) or under a memory budget (`lumivox render \
                     --budget SIZE`)",
                    limits.max_texture_dimension_2d, limits.max_texture_array_layers
                )),
            });
        }
        let format = TexelFormat::choose(volume, ctx.texel_caps());
        let texels = Texels::encode(volume, format);
        let bpt = format.bytes_per_texel();
        let wgpu_format = layout.wgpu_format(format);
        let (texture, view, slices) = match layout {
            VolumeLayout::Texture3d => {
                let texture = upload_texture_3d(
                    ctx,
                    "lumivox volume",
                    dims,
                    wgpu_format,
                    bpt,
                    &texels.bytes,
                )?;
                let view = texture.create_view(&Default::default());
                (texture, view, slices_placeholder(ctx)?)
            }
            VolumeLayout::SlicePairs => {
                let texture = upload_layers(
                    ctx,
                    "lumivox volume slice pairs",
                    dims,
                    wgpu::TextureDimension::D2,
                    wgpu_format,
                    2 * bpt,
                    |layers| Cow::Owned(slice_pair_bytes(&texels.bytes, dims, bpt, layers)),
                )?;
                let slices = texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2Array),
                    ..Default::default()
                });
                (texture, volume_placeholder(ctx)?, slices)
            }
        };
        let bricks = BrickGrid::build(
            ctx,
            VolumeViews {
                layout,
                volume: &view,
                slices: &slices,
            },
            BrickLayout::new(dims, brick_size),
        )?;
        let placeholder = upload_texture_3d(
            ctx,
            "lumivox block index placeholder",
            [1; 3],
            wgpu::TextureFormat::Rgba16Uint,
            8,
            &[0; 8],
        )?;
        let id = next_id();
        Ok(Self {
            id,
            content_id: id,
            texture,
            layout,
            view,
            slices,
            format,
            geometry: VolumeGeometry::of(volume),
            data_affine: [texels.data_scale, texels.data_offset],
            summary: ValueSummary::of(volume),
            bricks,
            block_index: placeholder.create_view(&Default::default()),
            block_index_texture: placeholder,
            multires: None,
            gradient_atlas: None,
        })
    }

    /// Uploads a multiresolution volume as `plan` selected and packed it (its
    /// atlas and block index); skipping takes each block's sample range
    /// (`MultiresVolume::sample_ranges`), one brick per block.
    pub fn upload_multires(
        ctx: &GpuContext,
        volume: &MultiresVolume,
        plan: &Plan,
    ) -> Result<Self, RenderError> {
        let atlas = &plan.atlas;
        let max = ctx.device.limits().max_texture_dimension_3d;
        for dims in [atlas.dims, volume.grid] {
            if dims.iter().any(|&d| d > max) {
                return Err(RenderError::VolumeTooLarge { dims, max });
            }
        }
        let format = AtlasFormat::of(ctx);
        let texture = upload_texture_3d(
            ctx,
            "lumivox multires atlas",
            atlas.dims,
            format.wgpu(),
            2,
            &format.bytes(&atlas.texels),
        )?;
        let gradients = match (&atlas.gradients, volume.gradients) {
            (Some(texels), Some(filter)) => Some((
                upload_texture_3d(
                    ctx,
                    "lumivox multires gradient atlas",
                    atlas.dims,
                    GRADIENT_ATLAS_FORMAT,
                    8,
                    bytemuck::cast_slice(texels),
                )?,
                filter,
            )),
            _ => None,
        };
        let mut residency = MultiresResidency {
            atlas_dims: atlas.dims,
            gpu_bytes: plan.gpu_bytes(),
            reduction: 0.0,
            mean_error: 0.0,
            blocks_per_level: [0; lumivox_multires::LEVELS],
            empty_blocks: 0,
            replicated_samples: atlas.replicated,
        };
        residency.select(&plan.selection);
        let parts = MultiresParts {
            texture,
            format,
            gradients,
        };
        Self::from_multires_parts(ctx, volume, parts, &atlas.gpu_index(), residency)
    }

    /// A multiresolution volume from its atlas texture, the index texels and what
    /// it keeps resident; skipping takes each block's sample range
    /// (`MultiresVolume::sample_ranges`), one brick per block.
    pub(crate) fn from_multires_parts(
        ctx: &GpuContext,
        volume: &MultiresVolume,
        parts: MultiresParts,
        index_texels: &[[u16; 4]],
        residency: MultiresResidency,
    ) -> Result<Self, RenderError> {
        let MultiresParts {
            texture,
            format,
            gradients,
        } = parts;
        let index = upload_texture_3d(
            ctx,
            "lumivox block index",
            volume.grid,
            wgpu::TextureFormat::Rgba16Uint,
            8,
            bytemuck::cast_slice(index_texels),
        )?;
        let layout = BrickLayout::new(volume.dims, lumivox_multires::BLOCK_EDGE);
        let bricks = BrickGrid::from_ranges(ctx, layout, &volume.sample_ranges())?;
        let [lo, hi] = volume.value_range;
        let id = next_id();
        Ok(Self {
            id,
            content_id: id,
            view: texture.create_view(&Default::default()),
            texture,
            layout: VolumeLayout::Texture3d,
            slices: slices_placeholder(ctx)?,
            format: format.texel_format(),
            geometry: volume.geometry,
            data_affine: [hi - lo, lo],
            summary: volume.summary.clone(),
            bricks,
            block_index: index.create_view(&Default::default()),
            block_index_texture: index,
            multires: Some(residency),
            gradient_atlas: gradients.map(|(texture, filter)| GradientAtlas {
                view: texture.create_view(&Default::default()),
                texture,
                filter,
            }),
        })
    }

    /// The gradient atlas the frame lights with: precomputed gradients asked,
    /// of the filter the blocks carry.
    pub(crate) fn gradient_atlas_for(
        &self,
        settings: &lumivox_scene::RenderSettings,
    ) -> Option<&GradientAtlas> {
        let l = &settings.lighting;
        self.gradient_atlas
            .as_ref()
            .filter(|g| l.precomputed_gradients && g.filter == l.gradient)
    }

    /// The filter of the precomputed gradients a multiresolution volume carries.
    pub fn multires_gradients(&self) -> Option<lumivox_scene::GradientFilter> {
        self.gradient_atlas.as_ref().map(|g| g.filter)
    }

    /// What the light caches of this volume read with `sampling`
    /// ([`GpuVolume::sampling`]): another interpolation of a multiresolution
    /// volume gives other values, so other caches.
    pub(crate) fn sampled_id(&self, sampling: VolumeSampling) -> u64 {
        self.content_id + u64::from(sampling.multires)
    }

    /// How the kernels read this volume with `settings`: their `MULTIRES`
    /// constant (0 for a plain volume) and `VOLUME_LAYOUT`.
    pub(crate) fn sampling(&self, settings: &lumivox_scene::RenderSettings) -> VolumeSampling {
        let multires = match &self.multires {
            Some(r) if r.replicated_samples => REPLICATED_SAMPLING,
            Some(_) => settings.multires.interpolation.shader_id(),
            None => 0,
        };
        VolumeSampling {
            multires,
            layout: self.layout.shader_id(),
        }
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

/// An empty 3D texture of `dims` texels to sample and write into.
pub(crate) fn create_texture_3d(
    ctx: &GpuContext,
    label: &'static str,
    dims: [u32; 3],
    format: wgpu::TextureFormat,
) -> Result<wgpu::Texture, RenderError> {
    create_layered(ctx, label, dims, wgpu::TextureDimension::D3, format)
}

/// An empty texture of `dims` texels: 3D, or 2D with `dims[2]` array layers.
fn create_layered(
    ctx: &GpuContext,
    label: &'static str,
    dims: [u32; 3],
    dimension: wgpu::TextureDimension,
    format: wgpu::TextureFormat,
) -> Result<wgpu::Texture, RenderError> {
    ctx.scoped("creating a volume texture", |device| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: dims[0],
                height: dims[1],
                depth_or_array_layers: dims[2],
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    })
}

/// A 3D texture of `dims` texels created and filled from `bytes` (x fastest,
/// `bytes_per_texel` each) in z-slabs of at most 64 MiB.
pub(crate) fn upload_texture_3d(
    ctx: &GpuContext,
    label: &'static str,
    dims: [u32; 3],
    format: wgpu::TextureFormat,
    bytes_per_texel: usize,
    bytes: &[u8],
) -> Result<wgpu::Texture, RenderError> {
    let slice_bytes = dims[0] as usize * dims[1] as usize * bytes_per_texel;
    upload_layers(
        ctx,
        label,
        dims,
        wgpu::TextureDimension::D3,
        format,
        bytes_per_texel,
        |layers| {
            Cow::Borrowed(
                &bytes[layers.start as usize * slice_bytes..layers.end as usize * slice_bytes],
            )
        },
    )
}

/// A texture of `dims` texels (3D, or 2D with `dims[2]` layers) created and filled
/// in z-slabs of at most 64 MiB, `slab(z0..z1)` giving the texels of those slices
/// or layers (x fastest, `bytes_per_texel` each).
fn upload_layers<'a>(
    ctx: &GpuContext,
    label: &'static str,
    dims: [u32; 3],
    dimension: wgpu::TextureDimension,
    format: wgpu::TextureFormat,
    bytes_per_texel: usize,
    slab: impl Fn(std::ops::Range<u32>) -> Cow<'a, [u8]>,
) -> Result<wgpu::Texture, RenderError> {
    let size = wgpu::Extent3d {
        width: dims[0],
        height: dims[1],
        depth_or_array_layers: dims[2],
    };
    let texture = create_layered(ctx, label, dims, dimension, format)?;
    let slice_bytes = dims[0] as usize * dims[1] as usize * bytes_per_texel;
    let slices_per_slab = (UPLOAD_SLAB_BYTES / slice_bytes.max(1)).max(1) as u32;
    let mut z = 0;
    while z < dims[2] {
        let depth = slices_per_slab.min(dims[2] - z);
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y: 0, z },
                aspect: wgpu::TextureAspect::All,
            },
            &slab(z..z + depth),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(dims[0] * bytes_per_texel as u32),
                rows_per_image: Some(dims[1]),
            },
            wgpu::Extent3d {
                depth_or_array_layers: depth,
                ..size
            },
        );
        z += depth;
    }
    Ok(texture)
}

/// Binding 1's 1-texel placeholder where the volume is not a 3D texture.
fn volume_placeholder(ctx: &GpuContext) -> Result<wgpu::TextureView, RenderError> {
    let t = upload_texture_3d(
        ctx,
        "lumivox volume placeholder",
        [1; 3],
        wgpu::TextureFormat::R8Unorm,
        1,
        &[0],
    )?;
    Ok(t.create_view(&Default::default()))
}

/// Binding 11's 1-texel placeholder where the volume is not slice pairs.
fn slices_placeholder(ctx: &GpuContext) -> Result<wgpu::TextureView, RenderError> {
    let t = upload_layers(
        ctx,
        "lumivox slice pairs placeholder",
        [1; 3],
        wgpu::TextureDimension::D2,
        wgpu::TextureFormat::Rg8Unorm,
        2,
        |_| Cow::Owned(vec![0; 2]),
    )?;
    Ok(t.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    }))
}

#[cfg(test)]
mod tests {
    use super::slice_pair_bytes;

    #[test]
    fn slice_pairs_hold_each_slice_and_the_next_clamped() {
        // 2 × 1 × 3 voxels of 2 bytes: voxel (x, z) = [10 z + x, 100 + z].
        let dims = [2, 1, 3];
        let values: Vec<u8> = (0..3u8)
            .flat_map(|z| (0..2u8).flat_map(move |x| [10 * z + x, 100 + z]))
            .collect();
        let pairs = slice_pair_bytes(&values, dims, 2, 0..3);
        let texel = |x: usize, z: usize| &pairs[(z * 2 + x) * 4..][..4];
        assert_eq!(texel(0, 0), [0, 100, 10, 101]);
        assert_eq!(texel(1, 1), [11, 101, 21, 102]);
        // The last slice pairs with itself, as the sampler clamps to the edge.
        assert_eq!(texel(1, 2), [21, 102, 21, 102]);
        // A slab of layers gives the same texels as the whole.
        assert_eq!(slice_pair_bytes(&values, dims, 2, 1..3), pairs[8..]);
    }
}
