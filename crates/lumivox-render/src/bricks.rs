//! The brick grid on the GPU (layout and apron: `lumivox_scene::bricks`).
//!
//! - At upload, `brick_minmax.wgsl` records each brick's texel range (apron
//!   included) in a storage buffer; the volume is never read for bricks again.
//! - Before a frame whose TF, value range or isovalues differ from the last
//!   classification of this volume, `brick_classify.wgsl` rewrites the occupancy
//!   buffer from the ranges and the TF's opacity prefix table (O(1) per brick), and
//!   three passes of `brick_distance.wgsl` turn it into the distance map the rays
//!   leap through. The passes read and write grid textures (`between`, then the
//!   map itself): each reads 17 bricks per brick, and a texel fetch is vectorised
//!   where a storage-buffer load is not.
//!
//! The occupancy belongs to the volume, with the key it was classified for, so two
//! renderers sharing a volume reclassify when they alternate instead of reading
//! each other's grid.

use std::sync::Mutex;

use lumivox_scene::bricks::BrickLayout;
use lumivox_scene::gpu_data::{BrickUniforms, ClassifyBy};

use crate::passes::compute_pipeline;
use crate::passes::lighting::{Texture, texture};
use crate::{GpuContext, RenderError};

/// What an occupancy grid was computed for.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ClassifyKey {
    /// Identifies the baked TF table (a new id per bake).
    pub table_id: u64,
    pub uniforms: BrickUniforms,
}

/// Per-brick ranges and occupancy of one uploaded volume.
#[derive(Debug)]
pub struct BrickGrid {
    pub layout: BrickLayout,
    /// `vec2<f32>` (min, max) texel per brick.
    pub(crate) minmax: wgpu::Buffer,
    /// `u32` per brick: 1 occupied, 0 empty.
    pub(crate) occupancy: wgpu::Buffer,
    /// `R32Uint` grids between the passes: the occupancy flags, then the x and y
    /// passes' distances, taking turns.
    between: [wgpu::TextureView; 2],
    /// The distance map the ray loop reads, `R32Uint` per brick: 0 occupied, else the
    /// capped distance to an occupied brick (a texel fetch is vectorised where a
    /// storage-buffer load is not); written by the last distance pass.
    pub(crate) distance_texture: Texture,
    pub(crate) classified: Mutex<Option<ClassifyKey>>,
}

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

fn storage(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

const UNIFORM: wgpu::BindingType = wgpu::BindingType::Buffer {
    ty: wgpu::BufferBindingType::Uniform,
    has_dynamic_offset: false,
    min_binding_size: None,
};

/// An `R32Uint` brick grid a pass writes.
const GRID_WRITE: wgpu::BindingType = wgpu::BindingType::StorageTexture {
    access: wgpu::StorageTextureAccess::WriteOnly,
    format: wgpu::TextureFormat::R32Uint,
    view_dimension: wgpu::TextureViewDimension::D3,
};

fn uniform_buffer(ctx: &GpuContext, uniforms: &BrickUniforms) -> wgpu::Buffer {
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("lumivox brick uniforms"),
        size: std::mem::size_of::<BrickUniforms>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    ctx.queue
        .write_buffer(&buffer, 0, bytemuck::bytes_of(uniforms));
    buffer
}

/// A plain volume's views as the kernels bind them: its layout, the 3D texture
/// and the slice pairs (one of them a placeholder).
#[derive(Clone, Copy)]
pub(crate) struct VolumeViews<'a> {
    pub(crate) layout: crate::VolumeLayout,
    pub(crate) volume: &'a wgpu::TextureView,
    pub(crate) slices: &'a wgpu::TextureView,
}

impl BrickGrid {
    /// Creates the buffers with every brick's range given (texels, e.g. from a
    /// multiresolution volume's block summaries).
    pub(crate) fn from_ranges(
        ctx: &GpuContext,
        layout: BrickLayout,
        ranges: &[[f32; 2]],
    ) -> Result<Self, RenderError> {
        assert_eq!(ranges.len(), layout.count(), "one range per brick");
        let grid = Self::allocate(ctx, layout)?;
        ctx.queue
            .write_buffer(&grid.minmax, 0, bytemuck::cast_slice(ranges));
        Ok(grid)
    }

    fn allocate(ctx: &GpuContext, layout: BrickLayout) -> Result<Self, RenderError> {
        let count = layout.count() as u64;
        let limit = ctx.device.limits().max_storage_buffer_binding_size;
        if count * 8 > limit {
            return Err(RenderError::OverLimit {
                what: "the brick min-max grid (choose a larger brick size)",
                bytes: count * 8,
                limit,
            });
        }
        let buffer = |label, size, usage| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        let minmax = buffer(
            "lumivox brick min-max",
            count * 8,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        );
        let flags = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let occupancy = buffer("lumivox brick occupancy", count * 4, flags);
        let max_3d = ctx.device.limits().max_texture_dimension_3d;
        if layout.grid.iter().any(|&n| n > max_3d) {
            return Err(RenderError::Unsupported(format!(
                "the brick grid is {:?} bricks, above this device's 3D texture limit of \
                 {max_3d}: choose a larger brick size",
                layout.grid
            )));
        }
        // One texel per brick (checked against the 3D limit above).
        let grid_texture = |label| {
            texture(
                ctx,
                label,
                layout.grid,
                wgpu::TextureDimension::D3,
                wgpu::TextureFormat::R32Uint,
            )
        };
        let between = [
            grid_texture("lumivox brick occupancy grid")?.view,
            grid_texture("lumivox brick distance pass")?.view,
        ];
        let distance_texture = grid_texture("lumivox brick distance grid")?;
        Ok(Self {
            layout,
            minmax,
            occupancy,
            between,
            distance_texture,
            classified: Mutex::new(None),
        })
    }

    /// Creates the buffers and records every brick's range from `volume`.
    pub(crate) fn build(
        ctx: &GpuContext,
        volume: VolumeViews<'_>,
        layout: BrickLayout,
    ) -> Result<Self, RenderError> {
        let grid = Self::allocate(ctx, layout)?;
        let bind_group_layout =
            ctx.device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("lumivox brick min-max"),
                    entries: &[
                        entry(0, UNIFORM),
                        entry(
                            1,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                                view_dimension: wgpu::TextureViewDimension::D3,
                                multisampled: false,
                            },
                        ),
                        entry(2, storage(false)),
                        entry(3, crate::passes::raycast::VOLUME_SLICES),
                    ],
                });
        let pipeline_layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox brick min-max"),
                bind_group_layouts: &[Some(&bind_group_layout)],
                immediate_size: 0,
            });
        let pipeline = compute_pipeline(
            ctx,
            &pipeline_layout,
            lumivox_shaders::BRICK_MINMAX,
            &[("VOLUME_LAYOUT", f64::from(volume.layout.shader_id()))],
        )?;
        let uniforms = uniform_buffer(
            ctx,
            &BrickUniforms::new(&layout, ClassifyBy::Everything, 1.0, 0.0, &[]),
        );
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox brick min-max"),
            layout: &bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(volume.volume),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: grid.minmax.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(volume.slices),
                },
            ],
        });
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("lumivox brick min-max"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("lumivox brick min-max"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            let [gx, gy, gz] = layout.grid;
            pass.dispatch_workgroups(gx.div_ceil(4), gy.div_ceil(4), gz.div_ceil(4));
        }
        ctx.queue.submit([encoder.finish()]);
        Ok(grid)
    }

    /// Reads the (min, max) texel of every brick back (for tests and tools).
    pub fn read_minmax(&self, ctx: &GpuContext) -> Result<Vec<[f32; 2]>, RenderError> {
        let bytes = crate::readback::read_buffer(ctx, &self.minmax)?;
        Ok(bytemuck::cast_slice::<u8, [f32; 2]>(&bytes).to_vec())
    }

    /// Reads the occupancy of the last classification back.
    pub fn read_occupancy(&self, ctx: &GpuContext) -> Result<Vec<u32>, RenderError> {
        let bytes = crate::readback::read_buffer(ctx, &self.occupancy)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes).to_vec())
    }

    /// Reads the distance map of the last classification back.
    pub fn read_distance(&self, ctx: &GpuContext) -> Result<Vec<u32>, RenderError> {
        let bytes = crate::readback::read_texture(ctx, &self.distance_texture._texture, 4)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes).to_vec())
    }
}

/// The classification pass, owned by the renderer.
#[derive(Debug)]
pub(crate) struct BrickClassifier {
    bind_group_layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    distance_layout: wgpu::BindGroupLayout,
    /// One per axis.
    distance_pipelines: [wgpu::ComputePipeline; 3],
    uniforms: wgpu::Buffer,
    /// Keyed by volume id: the classification's and the three distance passes'.
    bind_groups: Option<(u64, [wgpu::BindGroup; 4])>,
}

impl BrickClassifier {
    pub fn new(ctx: &GpuContext) -> Result<Self, RenderError> {
        let bind_group_layout =
            ctx.device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("lumivox brick classify"),
                    entries: &[
                        entry(0, UNIFORM),
                        entry(1, storage(true)),
                        entry(2, storage(true)),
                        entry(3, storage(false)),
                        entry(4, GRID_WRITE),
                    ],
                });
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox brick classify"),
                bind_group_layouts: &[Some(&bind_group_layout)],
                immediate_size: 0,
            });
        let pipeline = compute_pipeline(ctx, &layout, lumivox_shaders::BRICK_CLASSIFY, &[])?;
        let distance_layout =
            ctx.device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("lumivox brick distance"),
                    entries: &[
                        entry(0, UNIFORM),
                        entry(
                            1,
                            wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Uint,
                                view_dimension: wgpu::TextureViewDimension::D3,
                                multisampled: false,
                            },
                        ),
                        entry(2, GRID_WRITE),
                    ],
                });
        let distance_pipeline_layout =
            ctx.device
                .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("lumivox brick distance"),
                    bind_group_layouts: &[Some(&distance_layout)],
                    immediate_size: 0,
                });
        let axis = |a: u32| {
            compute_pipeline(
                ctx,
                &distance_pipeline_layout,
                lumivox_shaders::BRICK_DISTANCE,
                &[("AXIS", f64::from(a))],
            )
        };
        let distance_pipelines = [axis(0)?, axis(1)?, axis(2)?];
        let uniforms = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox brick classify uniforms"),
            size: std::mem::size_of::<BrickUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            bind_group_layout,
            pipeline,
            distance_layout,
            distance_pipelines,
            uniforms,
            bind_groups: None,
        })
    }

    /// Encodes a reclassification of `grid` if `key` differs from its last one.
    /// Returns whether it did.
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        volume_id: u64,
        grid: &BrickGrid,
        opacity_prefix: &wgpu::Buffer,
        key: ClassifyKey,
    ) -> bool {
        let mut classified = grid.classified.lock().unwrap_or_else(|e| e.into_inner());
        if classified.as_ref() == Some(&key) {
            return false;
        }
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&key.uniforms));
        // The prefix buffer is the renderer's own and never replaced: the volume
        // alone decides the bind groups.
        if self.bind_groups.as_ref().map(|(k, _)| *k) != Some(volume_id) {
            let view = wgpu::BindingResource::TextureView;
            // Binding 0 is the uniforms, the rest in order.
            let group = |layout, label, resources: Vec<wgpu::BindingResource>| {
                let entries: Vec<_> = std::iter::once(self.uniforms.as_entire_binding())
                    .chain(resources)
                    .enumerate()
                    .map(|(i, resource)| wgpu::BindGroupEntry {
                        binding: i as u32,
                        resource,
                    })
                    .collect();
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(label),
                    layout,
                    entries: &entries,
                })
            };
            let [first, second] = &grid.between;
            let distance_pass = |label, source, result| {
                group(
                    &self.distance_layout,
                    label,
                    vec![view(source), view(result)],
                )
            };
            let groups = [
                group(
                    &self.bind_group_layout,
                    "lumivox brick classify",
                    vec![
                        grid.minmax.as_entire_binding(),
                        opacity_prefix.as_entire_binding(),
                        grid.occupancy.as_entire_binding(),
                        view(first),
                    ],
                ),
                // The flags → x → y → the map, the two grids taking turns.
                distance_pass("lumivox brick distance x", first, second),
                distance_pass("lumivox brick distance y", second, first),
                distance_pass(
                    "lumivox brick distance z",
                    first,
                    &grid.distance_texture.view,
                ),
            ];
            self.bind_groups = Some((volume_id, groups));
        }
        let groups = &self.bind_groups.as_ref().expect("set above").1;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox brick classify"),
            timestamp_writes: None,
        });
        let groups_x = (grid.layout.count() as u32).div_ceil(64);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &groups[0], &[]);
        pass.dispatch_workgroups(groups_x, 1, 1);
        for (pipeline, group) in self.distance_pipelines.iter().zip(&groups[1..]) {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(groups_x, 1, 1);
        }
        *classified = Some(key);
        true
    }
}
