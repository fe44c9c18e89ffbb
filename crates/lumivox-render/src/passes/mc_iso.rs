//! Monte-Carlo isosurface ray casting's shading pass (`shaders/mc_iso.wgsl`): reads
//! the G-buffer of the deferred ray pass, as deferred shading does (the same group
//! 0), the lighting's environment maps (group 1) and its own uniforms (group 2).

use lumivox_scene::gpu_data::McIsoUniforms;

use super::workgroups;
use crate::{GpuContext, RenderError};

#[derive(Debug)]
pub struct McIsoPass {
    layout: wgpu::PipelineLayout,
    pub(crate) pipeline: super::Pipelines<()>,
    uniforms: wgpu::Buffer,
    group: wgpu::BindGroup,
}

impl McIsoPass {
    pub fn new(
        ctx: &GpuContext,
        deferred_layout: &wgpu::BindGroupLayout,
        lighting_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let device = &ctx.device;
        let group2_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox mc iso"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lumivox mc iso"),
            bind_group_layouts: &[
                Some(deferred_layout),
                Some(lighting_layout),
                Some(&group2_layout),
            ],
            immediate_size: 0,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox mc iso uniforms"),
            size: std::mem::size_of::<McIsoUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox mc iso"),
            layout: &group2_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        Self {
            layout,
            pipeline: Default::default(),
            uniforms,
            group,
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        uniforms: &McIsoUniforms,
        deferred_group: &wgpu::BindGroup,
        lighting_group: &wgpu::BindGroup,
        size: (u32, u32),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) -> Result<(), RenderError> {
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(uniforms));
        self.pipeline
            .get(ctx, &self.layout, lumivox_shaders::MC_ISO, (), &[])?;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox mc iso"),
            timestamp_writes,
        });
        pass.set_pipeline(self.pipeline.built(&()));
        pass.set_bind_group(0, deferred_group, &[]);
        pass.set_bind_group(1, lighting_group, &[]);
        pass.set_bind_group(2, &self.group, &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
        Ok(())
    }
}
