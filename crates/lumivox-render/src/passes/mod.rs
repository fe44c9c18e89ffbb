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

/// How the kernels read the volume: the shaders' `MULTIRES` constant (0 for a plain
/// volume, else the multiresolution atlas's `BlockInterpolation::shader_id`) and
/// `VOLUME_LAYOUT` (a plain volume's [`crate::VolumeLayout::shader_id`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct VolumeSampling {
    pub(crate) multires: u32,
    pub(crate) layout: u32,
}

impl VolumeSampling {
    /// The constants every kernel that reads the volume is built with.
    pub(crate) fn constants(self) -> [(&'static str, f64); 2] {
        [
            ("MULTIRES", f64::from(self.multires)),
            ("VOLUME_LAYOUT", f64::from(self.layout)),
        ]
    }
}

/// A pass's pipelines, all built for one way of reading the volume
/// ([`VolumeSampling`]). A frame whose volume is read another way drops them
/// ([`Pipelines::set_sampling`]).
#[derive(Debug)]
pub(crate) struct Pipelines<K> {
    sampling: VolumeSampling,
    built: std::collections::HashMap<K, wgpu::ComputePipeline>,
}

impl<K> Default for Pipelines<K> {
    fn default() -> Self {
        Self {
            sampling: VolumeSampling::default(),
            built: std::collections::HashMap::new(),
        }
    }
}

impl<K: std::hash::Hash + Eq + Clone> Pipelines<K> {
    pub(crate) fn set_sampling(&mut self, sampling: VolumeSampling) {
        if sampling != self.sampling {
            self.built.clear();
            self.sampling = sampling;
        }
    }

    pub(crate) fn sampling(&self) -> VolumeSampling {
        self.sampling
    }

    /// A pipeline [`Pipelines::get`] built.
    pub(crate) fn built(&self, key: &K) -> &wgpu::ComputePipeline {
        &self.built[key]
    }

    /// The pipeline for `key`, built from `kernel` with `constants` (and the
    /// [`VolumeSampling`] constants) the first time.
    pub(crate) fn get(
        &mut self,
        ctx: &GpuContext,
        layout: &wgpu::PipelineLayout,
        kernel: lumivox_shaders::Kernel,
        key: K,
        constants: &[(&str, f64)],
    ) -> Result<&wgpu::ComputePipeline, RenderError> {
        if !self.built.contains_key(&key) {
            let mut all = constants.to_vec();
            all.extend(self.sampling.constants());
            let p = compute_pipeline(ctx, layout, kernel, &all)?;
            self.built.insert(key.clone(), p);
        }
        Ok(&self.built[&key])
    }
}

/// Workgroups covering a `width × height` image with 8×8 groups.
pub(crate) fn workgroups(width: u32, height: u32) -> (u32, u32) {
    (
        width.div_ceil(lumivox_shaders::WORKGROUP_SIZE),
        height.div_ceil(lumivox_shaders::WORKGROUP_SIZE),
    )
}
