//! Linear float image → sRGB-encoded 8-bit image through the running mean of
//! progressive refinement (`shaders/display.wgsl`), which also sums each pixel's
//! squared luminance for the convergence estimate. A mean's first frame has a
//! pipeline of its own that starts the sums without reading them.

use super::{compute_pipeline, workgroups};
use crate::{GpuContext, RenderError};

#[derive(Debug)]
pub struct DisplayPass {
    pub(crate) bind_group_layout: wgpu::BindGroupLayout,
    /// `ACCUMULATE = 0`: the first frame of a mean.
    first_frame: wgpu::ComputePipeline,
    /// `ACCUMULATE = 1`: every later frame.
    accumulate: wgpu::ComputePipeline,
}

impl DisplayPass {
    pub fn new(ctx: &GpuContext) -> Result<Self, RenderError> {
        let bind_group_layout =
            ctx.device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("lumivox display"),
                    entries: &[
                        wgpu::BindGroupLayoutEntry {
                            binding: 0,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                                view_dimension: wgpu::TextureViewDimension::D2,
                                multisampled: false,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 1,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::StorageTexture {
                                access: wgpu::StorageTextureAccess::WriteOnly,
                                format: wgpu::TextureFormat::Rgba8Unorm,
                                view_dimension: wgpu::TextureViewDimension::D2,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 2,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Storage { read_only: false },
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 4,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Storage { read_only: false },
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 3,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Uniform,
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            count: None,
                        },
                    ],
                });
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox display"),
                bind_group_layouts: &[Some(&bind_group_layout)],
                immediate_size: 0,
            });
        let variant = |accumulate: bool| {
            let constants = [("ACCUMULATE", f64::from(u8::from(accumulate)))];
            compute_pipeline(ctx, &layout, lumivox_shaders::DISPLAY, &constants)
        };
        Ok(Self {
            bind_group_layout,
            first_frame: variant(false)?,
            accumulate: variant(true)?,
        })
    }

    /// `samples`: the frames in the mean, this one included.
    pub(crate) fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        samples: u32,
        size: (u32, u32),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox display"),
            timestamp_writes,
        });
        pass.set_pipeline(if samples > 1 {
            &self.accumulate
        } else {
            &self.first_frame
        });
        pass.set_bind_group(0, bind_group, &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
    }
}
