//! The baked transfer-function table on the GPU: a `TF_TABLE_LEN × 1` texture,
//! rgba32float where the device filters it, else rgba16float.
//!
//! It is re-baked only when what it depends on changes: the TF itself, and the
//! step length for compositing modes (opacity correction).

use lumivox_scene::{RenderSettings, TransferFunction, TF_TABLE_LEN};

use crate::GpuContext;

#[derive(Debug, Clone, PartialEq)]
struct BakeKey {
    tf: TransferFunction,
    /// `Some(step)` for compositing modes, `None` for projections.
    corrected_for_step: Option<f32>,
}

#[derive(Debug)]
pub(crate) struct TransferTable {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    float32: bool,
    baked: Option<BakeKey>,
}

impl TransferTable {
    pub fn new(ctx: &GpuContext) -> Self {
        let float32 = ctx.texel_caps().float32_filterable;
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("lumivox transfer function"),
            size: wgpu::Extent3d { width: TF_TABLE_LEN as u32, height: 1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: if float32 { wgpu::TextureFormat::Rgba32Float } else { wgpu::TextureFormat::Rgba16Float },
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Self { texture, view, float32, baked: None }
    }

    /// The table the kernels sample for `settings` (the CPU reference uses it too).
    pub fn table_for(tf: &TransferFunction, settings: &RenderSettings) -> Vec<[f32; 4]> {
        tf.bake(settings.mode.composites().then_some(settings.step_len_voxels))
    }

    /// Whether the table is stored as f32 (else f16, rounding each entry).
    pub fn is_float32(&self) -> bool {
        self.float32
    }

    /// Uploads a new table if the TF or the opacity correction changed.
    pub fn update(&mut self, ctx: &GpuContext, tf: &TransferFunction, settings: &RenderSettings) {
        let key = BakeKey {
            tf: tf.clone(),
            corrected_for_step: settings.mode.composites().then_some(settings.step_len_voxels),
        };
        if self.baked.as_ref() == Some(&key) {
            return;
        }
        let table = Self::table_for(tf, settings);
        let bytes: Vec<u8> = if self.float32 {
            bytemuck::cast_slice(&table).to_vec()
        } else {
            table.iter().flatten().flat_map(|&c| half::f16::from_f32(c).to_le_bytes()).collect()
        };
        let bpt = if self.float32 { 16 } else { 8 };
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(TF_TABLE_LEN as u32 * bpt), rows_per_image: Some(1) },
            wgpu::Extent3d { width: TF_TABLE_LEN as u32, height: 1, depth_or_array_layers: 1 },
        );
        self.baked = Some(key);
    }
}
