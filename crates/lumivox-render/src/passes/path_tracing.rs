//! The path-tracing pass (`shaders/pathtrace.wgsl`) and its majorant grid
//! (`shaders/brick_majorant.wgsl`).
//!
//! Group 0 and 1 are the ray caster's (volume, TF, bricks, image; lights and the
//! environment maps); group 2 holds the path tracer's uniforms, the per-brick
//! largest opacity (rebuilt when the volume, the TF bake or the value map changes)
//! and the environment's importance CDFs ([`PathTracePass::set_environment`]).

use lumivox_scene::environment_sampling::EnvironmentImportance;
use lumivox_scene::gpu_data::{BrickUniforms, ClassifyBy, PathUniforms};

use super::lighting::{Texture, texture};
use super::{compute_pipeline, workgroups};
use crate::{GpuContext, GpuVolume, RenderError};

#[derive(Debug, Clone, Copy, PartialEq)]
struct MajorantKey {
    volume: u64,
    table: u64,
    value_map: [u32; 2],
}

#[derive(Debug)]
pub struct PathTracePass {
    majorant_layout: wgpu::BindGroupLayout,
    majorant_pipeline: wgpu::ComputePipeline,
    group2_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pub(crate) pipeline: super::Pipelines<()>,
    uniforms: wgpu::Buffer,
    majorant_uniforms: wgpu::Buffer,
    /// The majorant grid, an `R32Float` 3D texture of one texel per brick.
    majorants: Option<(MajorantKey, Texture)>,
    env_cdf: wgpu::Buffer,
    importance: Option<EnvironmentImportance>,
    group: Option<wgpu::BindGroup>,
    /// Majorant grids built (one per volume, TF or value-range change).
    pub(crate) majorant_builds: u64,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
    dimension: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: dimension,
            multisampled: false,
        },
        ..storage(binding, true)
    }
}

fn uniform(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        ..storage(binding, true)
    }
}

fn cdf_buffer(ctx: &GpuContext, words: &[f32]) -> wgpu::Buffer {
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("lumivox environment CDF"),
        size: (words.len() * 4) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    ctx.queue
        .write_buffer(&buffer, 0, bytemuck::cast_slice(words));
    buffer
}

impl PathTracePass {
    pub fn new(
        ctx: &GpuContext,
        raycast_layout: &wgpu::BindGroupLayout,
        lighting_layout: &wgpu::BindGroupLayout,
    ) -> Result<Self, RenderError> {
        let device = &ctx.device;
        let majorant_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox brick majorant"),
            entries: &[
                uniform(0),
                storage(1, true),
                texture_entry(
                    2,
                    wgpu::TextureSampleType::Float { filterable: true },
                    wgpu::TextureViewDimension::D1,
                ),
                wgpu::BindGroupLayoutEntry {
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::R32Float,
                        view_dimension: wgpu::TextureViewDimension::D3,
                    },
                    ..storage(3, false)
                },
            ],
        });
        let majorant_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox brick majorant"),
                bind_group_layouts: &[Some(&majorant_layout)],
                immediate_size: 0,
            });
        let majorant_pipeline = compute_pipeline(
            ctx,
            &majorant_pipeline_layout,
            lumivox_shaders::BRICK_MAJORANT,
            &[],
        )?;
        let group2_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox path tracing"),
            entries: &[
                uniform(0),
                texture_entry(
                    1,
                    wgpu::TextureSampleType::Float { filterable: false },
                    wgpu::TextureViewDimension::D3,
                ),
                storage(2, true),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lumivox path tracing"),
            bind_group_layouts: &[
                Some(raycast_layout),
                Some(lighting_layout),
                Some(&group2_layout),
            ],
            immediate_size: 0,
        });
        let buffer = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Ok(Self {
            majorant_layout,
            majorant_pipeline,
            group2_layout,
            pipeline_layout,
            pipeline: Default::default(),
            uniforms: buffer(
                "lumivox path uniforms",
                std::mem::size_of::<PathUniforms>() as u64,
            ),
            majorant_uniforms: buffer(
                "lumivox brick majorant uniforms",
                std::mem::size_of::<BrickUniforms>() as u64,
            ),
            majorants: None,
            // One cell: never sampled (environment = 0 without a map).
            env_cdf: cdf_buffer(ctx, &[0.0, 1.0, 0.0, 1.0]),
            importance: None,
            group: None,
            majorant_builds: 0,
        })
    }

    /// The environment the path tracer samples (its radiance is group 1's map).
    pub(crate) fn set_environment(&mut self, ctx: &GpuContext, importance: &EnvironmentImportance) {
        self.env_cdf = cdf_buffer(ctx, &importance.gpu_words());
        self.importance = Some(importance.clone());
        self.group = None;
    }

    pub(crate) fn importance(&self) -> Option<&EnvironmentImportance> {
        self.importance.as_ref()
    }

    /// Brings the majorant grid up to date for `volume` with the bound TF table
    /// (bake `table`) and value map, encoding its kernel when it changed.
    fn update_majorants(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        volume: &GpuVolume,
        tf_table: &wgpu::TextureView,
        table: u64,
        value_map: [f32; 2],
    ) -> Result<(), RenderError> {
        let key = MajorantKey {
            volume: volume.content_id,
            table,
            value_map: value_map.map(f32::to_bits),
        };
        if self.majorants.as_ref().is_some_and(|(k, ..)| *k == key) {
            return Ok(());
        }
        let layout = &volume.bricks.layout;
        let count = layout.count() as u64;
        // One texel per brick, like the distance map (BrickGrid checks the limit).
        let out = texture(
            ctx,
            "creating the majorant grid",
            layout.grid,
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::R32Float,
        )?;
        let brick_uniforms =
            BrickUniforms::new(layout, ClassifyBy::Opacity, value_map[0], value_map[1], &[]);
        ctx.queue.write_buffer(
            &self.majorant_uniforms,
            0,
            bytemuck::bytes_of(&brick_uniforms),
        );
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox brick majorant"),
            layout: &self.majorant_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.majorant_uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: volume.bricks.minmax.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(tf_table),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&out.view),
                },
            ],
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox brick majorant"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.majorant_pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(count.div_ceil(64) as u32, 1, 1);
        drop(pass);
        self.majorants = Some((key, out));
        self.majorant_builds += 1;
        self.group = None;
        Ok(())
    }

    /// Encodes one path-traced frame: the majorants if stale, then one path per
    /// pixel into the target's linear image.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        volume: &GpuVolume,
        tf_table: &crate::transfer_table::TransferTable,
        uniforms: &PathUniforms,
        value_map: [f32; 2],
        raycast_group: &wgpu::BindGroup,
        lighting_group: &wgpu::BindGroup,
        size: (u32, u32),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) -> Result<(), RenderError> {
        // The pipeline first: nothing after the majorants' encoding can fail.
        self.pipeline.get(
            ctx,
            &self.pipeline_layout,
            lumivox_shaders::PATHTRACE,
            (),
            &[],
        )?;
        self.update_majorants(
            ctx,
            encoder,
            volume,
            &tf_table.view,
            tf_table.bake_id,
            value_map,
        )?;
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(uniforms));
        if self.group.is_none() {
            let majorants = &self.majorants.as_ref().expect("built above").1.view;
            self.group = Some(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lumivox path tracing"),
                layout: &self.group2_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.uniforms.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(majorants),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: self.env_cdf.as_entire_binding(),
                    },
                ],
            }));
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox path tracing"),
            timestamp_writes,
        });
        pass.set_pipeline(self.pipeline.built(&()));
        pass.set_bind_group(0, raycast_group, &[]);
        pass.set_bind_group(1, lighting_group, &[]);
        pass.set_bind_group(2, self.group.as_ref().expect("made above"), &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
        Ok(())
    }

    /// Forgets the majorant grid, whose build may be in a frame that is not
    /// submitted.
    pub(crate) fn forget_unsubmitted(&mut self) {
        self.majorants = None;
        self.group = None;
    }

    /// The majorant grid's per-brick largest opacity (for tests).
    pub(crate) fn majorant_grid(&self) -> Option<&wgpu::Texture> {
        self.majorants.as_ref().map(|(_, grid)| &grid._texture)
    }
}
