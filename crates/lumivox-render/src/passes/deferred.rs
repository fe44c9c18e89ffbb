//! Deferred isosurface shading (`shaders/shade_deferred.wgsl`): reads the ray pass's
//! first-hit G-buffer (`RenderTarget::surface`) and writes the shaded linear image.
//! The pipeline is built on first use.

use super::{compute_pipeline, workgroups};
use crate::{GpuContext, RenderError};

#[derive(Debug)]
pub struct DeferredShadePass {
    pub(crate) bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipeline: Option<wgpu::ComputePipeline>,
}

impl DeferredShadePass {
    pub fn new(ctx: &GpuContext) -> Self {
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let bind_group_layout =
            ctx.device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("lumivox deferred shading"),
                    entries: &[
                        entry(
                            0,
                            wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Uniform,
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                        ),
                        entry(
                            1,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                                view_dimension: wgpu::TextureViewDimension::D3,
                                multisampled: false,
                            },
                        ),
                        entry(
                            2,
                            wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                        ),
                        entry(
                            4,
                            wgpu::BindingType::StorageTexture {
                                access: wgpu::StorageTextureAccess::WriteOnly,
                                format: wgpu::TextureFormat::Rgba32Float,
                                view_dimension: wgpu::TextureViewDimension::D2,
                            },
                        ),
                        entry(
                            9,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                                view_dimension: wgpu::TextureViewDimension::D2,
                                multisampled: false,
                            },
                        ),
                        entry(
                            7,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                                view_dimension: wgpu::TextureViewDimension::D2,
                                multisampled: false,
                            },
                        ),
                    ],
                });
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox deferred shading"),
                bind_group_layouts: &[Some(&bind_group_layout)],
                immediate_size: 0,
            });
        Self {
            bind_group_layout,
            layout,
            pipeline: None,
        }
    }

    /// Builds the pipeline now rather than on first use.
    pub fn prepare(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        if self.pipeline.is_none() {
            self.pipeline = Some(compute_pipeline(
                ctx,
                &self.layout,
                lumivox_shaders::SHADE_DEFERRED,
                &[],
            )?);
        }
        Ok(())
    }

    pub(crate) fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        size: (u32, u32),
    ) -> Result<(), RenderError> {
        self.prepare(ctx)?;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox deferred shading"),
            timestamp_writes: None,
        });
        pass.set_pipeline(self.pipeline.as_ref().expect("prepared"));
        pass.set_bind_group(0, bind_group, &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
        Ok(())
    }
}
