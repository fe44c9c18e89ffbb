//! Deferred isosurface shading (`shaders/shade_deferred.wgsl`): reads the ray pass's
//! first-hit G-buffer (`RenderTarget::surface`) and writes the shaded linear image.
//! One pipeline per lighting variant (`SHADING`, `GRADIENT`, `SHADOWS`, `AMBIENT`),
//! built on first use; group 1 is the lighting (`passes::lighting`).

use super::raycast::RaycastVariant;
use super::workgroups;
use crate::{GpuContext, RenderError};

#[derive(Debug)]
pub struct DeferredShadePass {
    pub(crate) bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    /// By the specialisation constants the kernel reads (`pipeline`).
    pub(crate) pipelines: super::Pipelines<RaycastVariant>,
}

impl DeferredShadePass {
    pub fn new(ctx: &GpuContext, lighting_layout: &wgpu::BindGroupLayout) -> Self {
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
                        // The TF table and the brick distance map, for shadow rays.
                        entry(
                            3,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                                view_dimension: wgpu::TextureViewDimension::D1,
                                multisampled: false,
                            },
                        ),
                        entry(
                            5,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Uint,
                                view_dimension: wgpu::TextureViewDimension::D3,
                                multisampled: false,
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
                        entry(10, super::raycast::BLOCK_INDEX),
                        entry(11, super::raycast::VOLUME_SLICES),
                    ],
                });
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox deferred shading"),
                bind_group_layouts: &[Some(&bind_group_layout), Some(lighting_layout)],
                immediate_size: 0,
            });
        Self {
            bind_group_layout,
            layout,
            pipelines: Default::default(),
        }
    }

    /// Builds the unlit pipeline now rather than on first use.
    pub fn prepare(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        self.pipeline(ctx, RaycastVariant::unshaded(0)).map(|_| ())
    }

    fn pipeline(
        &mut self,
        ctx: &GpuContext,
        v: RaycastVariant,
    ) -> Result<&wgpu::ComputePipeline, RenderError> {
        // The kernel reads these constants only; the others are left at their defaults.
        let key = RaycastVariant {
            mode: 0,
            shadow_pairs: 0,
            light_map: 0,
            point_lights: 0,
            adaptive_steps: 1,
            ..v
        };
        self.pipelines.get(
            ctx,
            &self.layout,
            lumivox_shaders::SHADE_DEFERRED,
            key,
            &[
                ("SHADING", f64::from(v.shading)),
                ("GRADIENT", f64::from(v.gradient)),
                ("SHADOWS", f64::from(v.shadows)),
                ("AMBIENT", f64::from(v.ambient)),
                ("GLOBAL", f64::from(v.global)),
                ("ENVIRONMENT", f64::from(v.environment)),
                ("LIGHT_COUNT", f64::from(v.lights)),
                ("SHININESS_BITS", f64::from(v.shininess_bits)),
            ],
        )
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        lighting_group: &wgpu::BindGroup,
        variant: RaycastVariant,
        size: (u32, u32),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) -> Result<(), RenderError> {
        let pipeline = self.pipeline(ctx, variant)?;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox deferred shading"),
            timestamp_writes,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.set_bind_group(1, lighting_group, &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
        Ok(())
    }
}
