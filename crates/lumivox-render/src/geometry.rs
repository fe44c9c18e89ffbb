//! Opaque geometry from the host application, intermixed with the volume (tutorial,
//! "Intersect polygonal geometry").
//!
//! The host rasterises its meshes into a depth buffer and a colour image of the
//! render target's size, with the frame's camera: `CameraBasis::view_matrix` and
//! `CameraBasis::projection_matrix(near, far)`, which put every pixel centre on the
//! ray the volume casts through it. Rays then end at the geometry's depth (converted
//! back to a distance along each ray, so the cut is exact in perspective too), and
//! the volume composites over the geometry's colour: `out = C + (1 − A)·(G + (1 −
//! G.a)·background)`.

use crate::{GpuContext, RenderError};

/// What the host drew, for [`crate::Renderer::render_with_geometry`].
#[derive(Debug, Clone, Copy)]
pub struct GeometryLayer<'a> {
    /// `Depth32Float`, the target's size, with `TEXTURE_BINDING` usage; cleared to 1
    /// where nothing was drawn.
    pub depth: &'a wgpu::Texture,
    /// Linear, premultiplied RGBA (e.g. `Rgba16Float` or `Rgba8Unorm`), the target's
    /// size, `TEXTURE_BINDING`; alpha 0 where nothing was drawn.
    pub color: &'a wgpu::Texture,
    /// The near and far planes of the projection the depth was made with.
    pub near: f32,
    pub far: f32,
}

impl GeometryLayer<'_> {
    pub(crate) fn validate(&self, size: [u32; 2]) -> Result<(), RenderError> {
        let fail = |m: String| Err(RenderError::Geometry(m));
        if !(self.near > 0.0 && self.far > self.near && self.far.is_finite()) {
            return fail(format!(
                "near {} and far {} must satisfy 0 < near < far",
                self.near, self.far
            ));
        }
        for (what, t) in [("depth", self.depth), ("colour", self.color)] {
            if [t.width(), t.height()] != size {
                return fail(format!(
                    "the {what} image is {}x{}, the render target {}x{}",
                    t.width(),
                    t.height(),
                    size[0],
                    size[1]
                ));
            }
            if !t.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING) {
                return fail(format!("the {what} image needs TEXTURE_BINDING usage"));
            }
        }
        if self.depth.format() != wgpu::TextureFormat::Depth32Float {
            return fail(format!(
                "the depth image is {:?}; use Depth32Float",
                self.depth.format()
            ));
        }
        match self.color.format().sample_type(None, None) {
            Some(wgpu::TextureSampleType::Float { .. }) => Ok(()),
            _ => fail(format!(
                "the colour image is {:?}; use a float format such as Rgba16Float or Rgba8Unorm",
                self.color.format()
            )),
        }
    }
}

/// 1×1 stand-ins bound when a frame has no geometry (the kernels then never use them).
#[derive(Debug)]
pub(crate) struct NoGeometry {
    pub depth: wgpu::TextureView,
    pub color: wgpu::TextureView,
}

impl NoGeometry {
    pub fn new(ctx: &GpuContext) -> Self {
        let texture = |label, format| {
            ctx.device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: 1,
                        height: 1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        Self {
            depth: texture(
                "lumivox no geometry depth",
                wgpu::TextureFormat::Depth32Float,
            ),
            color: texture(
                "lumivox no geometry colour",
                wgpu::TextureFormat::Rgba8Unorm,
            ),
        }
    }
}
