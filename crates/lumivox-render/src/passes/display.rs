//! Linear float image → sRGB-encoded 8-bit image through the running mean of
//! progressive refinement (`shaders/display.wgsl`), which also sums each pixel's
//! squared luminance for the convergence estimate. The sums are written only once
//! a mean has a second frame: a first frame only encodes, and a second one first
//! starts the sums from the first frame's linear image (`Sums`).

use super::{compute_pipeline, workgroups};
use crate::{GpuContext, RenderError};

#[derive(Debug)]
pub struct DisplayPass {
    pub(crate) bind_group_layout: wgpu::BindGroupLayout,
    /// `SUMS = 0`: a mean's first frame, encoded without sums.
    encode_only: wgpu::ComputePipeline,
    /// `SUMS = 1`: the sums started from the linear image (no display image).
    start_sums: wgpu::ComputePipeline,
    /// `SUMS = 2`: every later frame, added to the sums.
    add_to_sums: wgpu::ComputePipeline,
}

/// What a display dispatch does with the running sums (`SUMS` in display.wgsl).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sums {
    None = 0,
    Start = 1,
    Add = 2,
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
        let variant = |sums: Sums| {
            let constants = [("SUMS", f64::from(sums as u8))];
            compute_pipeline(ctx, &layout, lumivox_shaders::DISPLAY, &constants)
        };
        Ok(Self {
            bind_group_layout,
            encode_only: variant(Sums::None)?,
            start_sums: variant(Sums::Start)?,
            add_to_sums: variant(Sums::Add)?,
        })
    }

    /// Before the second frame of a mean overwrites the linear image: starts the
    /// sums from it, the mean's first frame (S_1 = C_1, Q_1 = Y_1²).
    pub(crate) fn encode_start_of_sums(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        size: (u32, u32),
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox display: start of the sums"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.start_sums);
        pass.set_bind_group(0, bind_group, &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// `samples`: the frames in the mean, this one included (the sums hold the
    /// others once `samples` > 1: see [`DisplayPass::encode_start_of_sums`]).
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
            &self.add_to_sums
        } else {
            &self.encode_only
        });
        pass.set_bind_group(0, bind_group, &[]);
        let (x, y) = workgroups(size.0, size.1);
        pass.dispatch_workgroups(x, y, 1);
    }
}
