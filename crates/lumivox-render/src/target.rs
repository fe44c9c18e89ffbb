//! Per-size frame data: the linear and display images, the uniform buffer and the
//! bind groups that tie them to a volume and a renderer.

use crate::readback::read_texture;
use crate::{GpuContext, RenderError};

/// Where frames are rendered: one per image size, reused across frames.
#[derive(Debug)]
pub struct RenderTarget {
    pub width: u32,
    pub height: u32,
    /// Linear RGBA, f32, premultiplied, background composited.
    pub linear: wgpu::Texture,
    pub(crate) linear_view: wgpu::TextureView,
    /// sRGB-encoded RGBA8 for display.
    pub display: wgpu::Texture,
    /// The iso and hybrid modes' first surface hit: scene-space gradient (xyz) and
    /// ray parameter t (w, scene units; −1 where no surface was hit). Other modes
    /// write −1 everywhere.
    pub surface: wgpu::Texture,
    pub(crate) surface_view: wgpu::TextureView,
    pub(crate) display_view: wgpu::TextureView,
    pub(crate) uniforms: wgpu::Buffer,
    /// Raycast bind group, keyed by (renderer id, volume id).
    pub(crate) raycast_bind_group: Option<((u64, u64), wgpu::BindGroup)>,
    pub(crate) display_bind_group: Option<(u64, wgpu::BindGroup)>,
    /// Deferred shading bind group, keyed by (renderer id, volume id).
    pub(crate) deferred_bind_group: Option<((u64, u64), wgpu::BindGroup)>,
}

/// A frame read back to the CPU.
#[derive(Debug, Clone)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// Linear premultiplied RGBA per pixel, row-major from the top.
    pub linear: Vec<[f32; 4]>,
    /// sRGB-encoded RGBA8, row-major from the top.
    pub display: Vec<u8>,
}

impl RenderTarget {
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<Self, RenderError> {
        let max = ctx.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::ImageTooLarge { width, height, max });
        }
        let image = |label, format| {
            ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        let (linear, display, surface) = ctx.scoped("creating the render target", |_| {
            (
                image("lumivox linear image", wgpu::TextureFormat::Rgba32Float),
                image("lumivox display image", wgpu::TextureFormat::Rgba8Unorm),
                image("lumivox surface hits", wgpu::TextureFormat::Rgba32Float),
            )
        })?;
        let uniforms = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox raycast uniforms"),
            size: std::mem::size_of::<lumivox_scene::gpu_data::RaycastUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            width,
            height,
            linear_view: linear.create_view(&Default::default()),
            display_view: display.create_view(&Default::default()),
            surface_view: surface.create_view(&Default::default()),
            linear,
            display,
            surface,
            uniforms,
            raycast_bind_group: None,
            display_bind_group: None,
            deferred_bind_group: None,
        })
    }

    /// Reads the linear image back (blocks until the GPU is done).
    pub fn read_linear(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        let bytes = read_texture(ctx, &self.linear, 16)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Reads the first-surface-hit image back (see [`RenderTarget::surface`]).
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        let bytes = read_texture(ctx, &self.surface, 16)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Reads the 8-bit display image back (blocks until the GPU is done).
    pub fn read_display(&self, ctx: &GpuContext) -> Result<Vec<u8>, RenderError> {
        read_texture(ctx, &self.display, 4)
    }

    pub fn read_frame(&self, ctx: &GpuContext) -> Result<Frame, RenderError> {
        Ok(Frame {
            width: self.width,
            height: self.height,
            linear: self.read_linear(ctx)?,
            display: self.read_display(ctx)?,
        })
    }
}
