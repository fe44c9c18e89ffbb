//! The baked transfer-function table on the GPU.
//!
//! `TF_TABLE_LEN` entries, rounded to f16, as a 1D rgba16float texture of
//! `TF_TABLE_LEN` texels, which `classify` reads at the entry nearest the sample's
//! value (tutorial, "post-classification" with a 1D TF texture; 4096 entries make
//! the nearest one as good as the linear filter between two, docs/performance.md).
//! The path tracer's majorant grid reads the same texels. Next to it, the count of
//! entries with opacity before each entry, for brick classification.
//!
//! The texture replaced a storage buffer of entry pairs: lavapipe loads a storage
//! buffer at a per-lane index one lane at a time, while its sampler fetches all
//! lanes together (docs/performance.md: DVR went from 0.25 to 0.62 of the
//! fetch-only ceiling on an AMD EPYC; a one-row 2D texture gave 0.55, since its
//! bilinear sample reads 4 texels where a 1D one reads 2, and the nearest entry of
//! a 4× longer table, one texel, gives 0.69–0.73).
//!
//! It is re-baked only when what it depends on changes: the TF itself, and the
//! step length for compositing modes (opacity correction).

use lumivox_scene::{RenderSettings, TF_TABLE_LEN, TransferFunction};

use crate::{GpuContext, RenderError};

#[derive(Debug, Clone, PartialEq)]
struct BakeKey {
    tf: TransferFunction,
    /// `Some(step)` for compositing modes, `None` for projections.
    corrected_for_step: Option<f32>,
}

/// The step a table is corrected for: `Some(step)` when the mode composites.
fn correction(settings: &RenderSettings) -> Option<f32> {
    settings
        .mode
        .composites()
        .then_some(settings.step_len_voxels)
}

/// The step, in voxels, the table's opacities are for: the ray step when the mode
/// composites, the TF's opacity unit otherwise.
pub fn table_step_voxels(tf: &TransferFunction, settings: &RenderSettings) -> f32 {
    correction(settings).unwrap_or(tf.opacity_unit_voxels)
}

impl BakeKey {
    /// Compares without cloning, so an unchanged frame allocates nothing.
    fn matches(&self, tf: &TransferFunction, settings: &RenderSettings) -> bool {
        self.tf == *tf && self.corrected_for_step == correction(settings)
    }
}

#[derive(Debug)]
pub(crate) struct TransferTable {
    /// The table as a 1D rgba16float texture of `TF_TABLE_LEN` texels, which the
    /// ray-casting kernels read at the nearest entry (`classify`) and the majorant
    /// grid entry by entry.
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    /// `P[k]`, `k = 0..=N`: how many entries before `k` have opacity > 0
    /// (brick classification, `brick_classify.wgsl`).
    pub opacity_prefix: wgpu::Buffer,
    /// New for every bake: what a brick classification was made against.
    pub bake_id: u64,
    baked: Option<BakeKey>,
}

impl TransferTable {
    /// Fails where the device's 1D texture limit is below `TF_TABLE_LEN` (every
    /// Vulkan, Metal and D3D12 device has at least 4096; WebGPU's default is 8192).
    pub fn new(ctx: &GpuContext) -> Result<Self, RenderError> {
        let max = ctx.device.limits().max_texture_dimension_1d;
        if max < TF_TABLE_LEN as u32 {
            return Err(RenderError::Unsupported(format!(
                "the transfer-function table needs a 1D texture of {TF_TABLE_LEN} texels, \
                 and this device was opened with a limit of {max}: open it with the \
                 adapter's own limits (GpuContext::device_descriptor)"
            )));
        }
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("lumivox transfer function texture"),
            size: wgpu::Extent3d {
                width: TF_TABLE_LEN as u32,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D1,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let opacity_prefix = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox TF opacity prefix"),
            size: ((TF_TABLE_LEN + 1) * std::mem::size_of::<u32>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            texture,
            view,
            opacity_prefix,
            bake_id: 0,
            baked: None,
        })
    }

    /// The table exactly as the kernels read it for `settings`: baked, then
    /// rounded to f16 (the CPU reference looks up these same numbers).
    pub fn table_for(tf: &TransferFunction, settings: &RenderSettings) -> Vec<[f32; 4]> {
        let round = |c: f32| half::f16::from_f32(c).to_f32();
        tf.bake(correction(settings))
            .into_iter()
            .map(|e| e.map(round))
            .collect()
    }

    /// The TF of the last bake.
    pub fn baked_tf(&self) -> Option<&TransferFunction> {
        self.baked.as_ref().map(|k| &k.tf)
    }

    /// Uploads a new table if the TF or the opacity correction changed.
    pub fn update(&mut self, ctx: &GpuContext, tf: &TransferFunction, settings: &RenderSettings) {
        if self.baked.as_ref().is_some_and(|k| k.matches(tf, settings)) {
            return;
        }
        let table = Self::table_for(tf, settings);
        let texels: Vec<u16> = table
            .iter()
            .flatten()
            .map(|&c| half::f16::from_f32(c).to_bits())
            .collect();
        ctx.queue.write_texture(
            self.texture.as_image_copy(),
            bytemuck::cast_slice(&texels),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(TF_TABLE_LEN as u32 * 8),
                rows_per_image: None,
            },
            self.texture.size(),
        );
        ctx.queue.write_buffer(
            &self.opacity_prefix,
            0,
            bytemuck::cast_slice(&lumivox_scene::bricks::opacity_prefix(&table)),
        );
        self.bake_id = crate::volume_texture::next_id();
        self.baked = Some(BakeKey {
            tf: tf.clone(),
            corrected_for_step: correction(settings),
        });
    }
}
