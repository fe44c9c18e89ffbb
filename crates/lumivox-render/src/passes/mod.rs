//! The passes of a frame. Each pass owns its pipelines and layouts (long-lived);
//! per-frame data lives in [`crate::RenderTarget`].
//!
//! - [`raycast`]: single-pass ray casting into the linear image (and the
//!   fetch-only ceiling kernel that bounds its speed);
//! - [`deferred`]: shading of the iso mode's first-hit G-buffer;
//! - [`lighting`]: the lighting uniforms and the caches the lit modes read
//!   (gradient volume, shadow volume, shadow map, deep shadow map, and the LAO map
//!   of [`occlusion`], the global light of [`global_light`]);
//! - [`mc_iso`]: Monte-Carlo isosurface shading of the deferred G-buffer;
//! - [`path_tracing`]: the volumetric path tracer, in place of the ray pass;
//! - [`display`]: linear image → sRGB 8-bit image.

pub mod deferred;
pub mod display;
pub mod global_light;
pub mod lighting;
pub mod mc_iso;
pub mod occlusion;
pub mod path_tracing;
pub mod raycast;

use crate::{GpuContext, RenderError};

/// Builds a compute pipeline from a kernel, inside an error scope.
pub(crate) fn compute_pipeline(
    ctx: &GpuContext,
    layout: &wgpu::PipelineLayout,
    kernel: lumivox_shaders::Kernel,
    constants: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline, RenderError> {
    let wgsl = lumivox_shaders::compose(kernel.file)?;
    ctx.scoped("building a compute pipeline", |device| {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(kernel.file),
            source: wgpu::ShaderSource::Wgsl(wgsl.into()),
        });
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(kernel.entry_point),
            layout: Some(layout),
            module: &module,
            entry_point: Some(kernel.entry_point),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        })
    })
}

/// Workgroups covering a `width × height` image with 8×8 groups.
pub(crate) fn workgroups(width: u32, height: u32) -> (u32, u32) {
    (
        width.div_ceil(lumivox_shaders::WORKGROUP_SIZE),
        height.div_ceil(lumivox_shaders::WORKGROUP_SIZE),
    )
}
