//! Per-size frame data: the linear and display images, the uniform buffer and the
//! bind groups that tie them to a volume and a renderer.

use crate::readback::{read_buffer, read_texture};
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
    /// leave it as it was (a per-pixel store costs about 1.5% of a DVR frame on
    /// lavapipe); [`RenderTarget::read_surface`] then reads −1 everywhere.
    pub surface: wgpu::Texture,
    pub(crate) surface_view: wgpu::TextureView,
    pub(crate) display_view: wgpu::TextureView,
    pub(crate) uniforms: wgpu::Buffer,
    /// Σ of the linear frames in the running mean (RGBA f32 per pixel).
    pub(crate) running_sum: wgpu::Buffer,
    /// Σ of the frames' squared luminance (f32 per pixel), for the convergence
    /// estimate.
    pub(crate) running_square: wgpu::Buffer,
    /// The display pass's sample count.
    pub(crate) display_uniforms: wgpu::Buffer,
    /// Frames in the running mean the display image shows (0: none).
    pub(crate) samples: u32,
    /// Whether `surface` holds the last frame's surface hits.
    pub(crate) surface_hits: bool,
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
        let sum_bytes = u64::from(width) * u64::from(height) * 16;
        let limit = ctx
            .device
            .limits()
            .max_storage_buffer_binding_size
            .min(ctx.device.limits().max_buffer_size);
        if sum_bytes > limit {
            return Err(RenderError::OverLimit {
                what: "the running mean of an image this large",
                bytes: sum_bytes,
                limit,
            });
        }
        let running_sum = ctx.scoped("creating the render target", |device| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("lumivox running sum"),
                size: sum_bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        })?;
        let running_square = ctx.scoped("creating the render target", |device| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("lumivox running square sum"),
                size: sum_bytes / 4,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        })?;
        let display_uniforms = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox display uniforms"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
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
            running_sum,
            running_square,
            display_uniforms,
            samples: 0,
            surface_hits: false,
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

    /// Reads the first-surface-hit image back (see [`RenderTarget::surface`]):
    /// after a frame in a mode without surfaces, t = −1 everywhere.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        if !self.surface_hits {
            let pixels = self.width as usize * self.height as usize;
            return Ok(vec![[0.0, 0.0, 0.0, -1.0]; pixels]);
        }
        let bytes = read_texture(ctx, &self.surface, 16)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Reads the 8-bit display image back (blocks until the GPU is done).
    pub fn read_display(&self, ctx: &GpuContext) -> Result<Vec<u8>, RenderError> {
        read_texture(ctx, &self.display, 4)
    }

    /// Frames in the running mean the display image shows: 1 after
    /// [`crate::Renderer::render`], one more after each [`crate::Renderer::refine`];
    /// 0 before the first frame and after one that failed or had no display pass
    /// (then `refine` starts a new mean).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The mean of the frames [`RenderTarget::samples`] counts (for one frame, the
    /// linear image itself).
    pub fn read_mean(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        if self.samples <= 1 {
            return self.read_linear(ctx);
        }
        let sum: Vec<[f32; 4]> =
            bytemuck::pod_collect_to_vec(&read_buffer(ctx, &self.running_sum)?);
        let n = self.samples as f32;
        Ok(sum.into_iter().map(|s| s.map(|v| v / n)).collect())
    }

    /// How far the running mean may still be from its limit: per pixel the
    /// standard error of the mean luminance, from the frames' luminance and its
    /// square (`shaders/display.wgsl`). Needs at least two frames.
    pub fn read_convergence(&self, ctx: &GpuContext) -> Result<Convergence, RenderError> {
        if self.samples < 2 {
            return Err(RenderError::Readback(
                "a convergence estimate needs at least two frames in the mean (refine first)"
                    .into(),
            ));
        }
        let sum: Vec<[f32; 4]> =
            bytemuck::pod_collect_to_vec(&read_buffer(ctx, &self.running_sum)?);
        let square: Vec<f32> =
            bytemuck::pod_collect_to_vec(&read_buffer(ctx, &self.running_square)?);
        Ok(Convergence::from_sums(self.samples, &sum, &square))
    }

    /// The displayed image: the mean linear image and its 8-bit encoding.
    pub fn read_frame(&self, ctx: &GpuContext) -> Result<Frame, RenderError> {
        Ok(Frame {
            width: self.width,
            height: self.height,
            linear: self.read_mean(ctx)?,
            display: self.read_display(ctx)?,
        })
    }
}

/// The noise left in a progressive mean of `samples` frames.
#[derive(Debug, Clone)]
pub struct Convergence {
    pub samples: u32,
    /// Per pixel, row-major from the top: the standard error of the mean
    /// luminance, √((Q/n − Ȳ²) / (n − 1)).
    pub standard_error: Vec<f32>,
    /// The root mean square of `standard_error` over all pixels.
    pub rms_error: f32,
    /// `rms_error` over the mean luminance of the pixels that have any: the
    /// relative noise a viewer sees.
    pub relative_error: f32,
}

impl Convergence {
    /// From the running sums of RGBA and of the squared luminance.
    pub fn from_sums(samples: u32, sum: &[[f32; 4]], square: &[f32]) -> Self {
        let n = f64::from(samples.max(2));
        let mut squares = 0.0f64;
        let (mut lit, mut lit_count) = (0.0f64, 0usize);
        let standard_error: Vec<f32> = sum
            .iter()
            .zip(square)
            .map(|(s, q)| {
                let mean = (0.2126 * f64::from(s[0])
                    + 0.7152 * f64::from(s[1])
                    + 0.0722 * f64::from(s[2]))
                    / n;
                if mean > 0.0 {
                    lit += mean;
                    lit_count += 1;
                }
                let variance = ((f64::from(*q) / n - mean * mean) / (n - 1.0)).max(0.0);
                squares += variance;
                variance.sqrt() as f32
            })
            .collect();
        let rms = (squares / standard_error.len().max(1) as f64).sqrt();
        let mean_lit = lit / lit_count.max(1) as f64;
        Self {
            samples,
            standard_error,
            rms_error: rms as f32,
            relative_error: if mean_lit > 0.0 {
                (rms / mean_lit) as f32
            } else {
                0.0
            },
        }
    }
}
