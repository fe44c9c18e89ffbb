//! The ray-casting pass (`shaders/raycast.wgsl`) and its fetch-only ceiling
//! (`shaders/fetch_ceiling.wgsl`). One pipeline per render mode, specialised with
//! the `RENDER_MODE`, `SHADING`, `GRADIENT`, `SHADOWS` and `AMBIENT` overrides
//! ([`RaycastVariant`]) so that no per-sample branch on them remains; each is built
//! the first time it is used. Group 1 is the lighting (`passes::lighting`).

use lumivox_scene::{RenderMode, RenderSettings, Shading};

use super::{compute_pipeline, workgroups};
use crate::{GpuContext, RenderError};

#[derive(Debug)]
pub struct RaycastPass {
    pub(crate) bind_group_layout: wgpu::BindGroupLayout,
    pub(crate) lighting_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pub(crate) pipelines: super::Pipelines<RaycastVariant>,
    /// The fetch-only ceiling, built for one way of reading the volume.
    ceiling: Option<(super::VolumeSampling, wgpu::ComputePipeline)>,
}

impl RaycastPass {
    pub fn new(ctx: &GpuContext) -> Self {
        let bind_group_layout = Self::group0_layout(ctx);
        let lighting_layout = super::lighting::bind_group_layout(ctx);
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox raycast"),
                bind_group_layouts: &[Some(&bind_group_layout), Some(&lighting_layout)],
                immediate_size: 0,
            });
        Self {
            bind_group_layout,
            lighting_layout,
            layout,
            pipelines: Default::default(),
            ceiling: None,
        }
    }

    fn group0_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let texture = |dim| wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: dim,
            multisampled: false,
        };
        ctx.device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("lumivox raycast"),
                entries: &[
                    entry(
                        0,
                        wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                    ),
                    entry(1, texture(wgpu::TextureViewDimension::D3)),
                    entry(
                        2,
                        wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    ),
                    entry(
                        3,
                        wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Float { filterable: true },
                            view_dimension: wgpu::TextureViewDimension::D1,
                            multisampled: false,
                        },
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
                        6,
                        wgpu::BindingType::StorageTexture {
                            access: wgpu::StorageTextureAccess::WriteOnly,
                            format: wgpu::TextureFormat::Rgba32Float,
                            view_dimension: wgpu::TextureViewDimension::D2,
                        },
                    ),
                    entry(
                        8,
                        wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Depth,
                            view_dimension: wgpu::TextureViewDimension::D2,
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
                        5,
                        wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Uint,
                            view_dimension: wgpu::TextureViewDimension::D3,
                            multisampled: false,
                        },
                    ),
                    entry(10, BLOCK_INDEX),
                    entry(11, VOLUME_SLICES),
                ],
            })
    }

    fn pipeline(
        &mut self,
        ctx: &GpuContext,
        variant: RaycastVariant,
    ) -> Result<&wgpu::ComputePipeline, RenderError> {
        // Adaptive steps follow the blocks of a multiresolution volume only.
        let adaptive = if self.pipelines.sampling().multires == 0 {
            1
        } else {
            variant.adaptive_steps
        };
        self.pipelines.get(
            ctx,
            &self.layout,
            lumivox_shaders::RAYCAST,
            variant,
            &[
                ("RENDER_MODE", f64::from(variant.mode)),
                ("SHADING", f64::from(variant.shading)),
                ("GRADIENT", f64::from(variant.gradient)),
                ("SHADOWS", f64::from(variant.shadows)),
                ("SHADOW_PAIRS", f64::from(variant.shadow_pairs)),
                ("AMBIENT", f64::from(variant.ambient)),
                ("GLOBAL", f64::from(variant.global)),
                ("ENVIRONMENT", f64::from(variant.environment)),
                ("LIGHT_MAP", f64::from(variant.light_map)),
                ("POINT_LIGHTS", f64::from(variant.point_lights)),
                ("LIGHT_COUNT", f64::from(variant.lights)),
                ("SHININESS_BITS", f64::from(variant.shininess_bits)),
                ("ADAPTIVE_STEPS", f64::from(adaptive)),
            ],
        )
    }

    fn ceiling_pipeline(
        &mut self,
        ctx: &GpuContext,
    ) -> Result<&wgpu::ComputePipeline, RenderError> {
        let sampling = self.pipelines.sampling();
        if self
            .ceiling
            .as_ref()
            .is_none_or(|(built_for, _)| *built_for != sampling)
        {
            let pipeline = compute_pipeline(
                ctx,
                &self.layout,
                lumivox_shaders::FETCH_CEILING,
                &sampling.constants(),
            )?;
            self.ceiling = Some((sampling, pipeline));
        }
        Ok(&self.ceiling.as_ref().expect("just built").1)
    }

    /// Builds every unshaded pipeline now rather than on first use (e.g. before
    /// timing); lit variants are built by their first frame.
    pub fn prepare_all(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        for mode in RenderMode::ALL {
            self.pipeline(ctx, RaycastVariant::unshaded(mode.shader_id()))?;
        }
        self.pipeline(ctx, RaycastVariant::unshaded(DEFERRED_ISO_KERNEL))?;
        self.ceiling_pipeline(ctx)?;
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        kernel: RaycastKernel,
        bind_group: &wgpu::BindGroup,
        lighting_group: &wgpu::BindGroup,
        size: (u32, u32),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) -> Result<(), RenderError> {
        let pipeline = match kernel {
            RaycastKernel::Render(id) => self.pipeline(ctx, id)?,
            RaycastKernel::FetchCeiling => self.ceiling_pipeline(ctx)?,
        };
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox raycast"),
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

/// Binding 10 of group 0: a multiresolution volume's block index
/// (common/multires.wgsl; a 1-texel placeholder for plain volumes).
pub(crate) const BLOCK_INDEX: wgpu::BindingType = wgpu::BindingType::Texture {
    sample_type: wgpu::TextureSampleType::Uint,
    view_dimension: wgpu::TextureViewDimension::D3,
    multisampled: false,
};

/// Binding 11 of group 0: a plain volume's slice pairs
/// ([`crate::VolumeLayout::SlicePairs`]; a 1-texel placeholder otherwise).
pub(crate) const VOLUME_SLICES: wgpu::BindingType = wgpu::BindingType::Texture {
    sample_type: wgpu::TextureSampleType::Float { filterable: true },
    view_dimension: wgpu::TextureViewDimension::D2Array,
    multisampled: false,
};

/// `RENDER_MODE` of the G-buffer pass of deferred iso shading.
pub const DEFERRED_ISO_KERNEL: u32 = 6;

/// The specialisation constants of one ray-casting pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RaycastVariant {
    /// `RENDER_MODE` (`RenderSettings::raycast_kernel_id`).
    pub mode: u32,
    /// `SHADING`: 0 none, 1 Blinn–Phong.
    pub shading: u32,
    /// `GRADIENT`: 0 central differences, 1 Sobel, 2 the precomputed volume.
    pub gradient: u32,
    /// `SHADOWS` (`ShadowMode::shader_id`).
    pub shadows: u32,
    /// `SHADOW_PAIRS`: 1 when the shadow volume is read as slice pairs (grey
    /// shadows of a slice-pair volume: `Renderer` decides per frame), else 0.
    pub shadow_pairs: u32,
    /// `AMBIENT` (`AmbientOcclusion::shader_id`).
    pub ambient: u32,
    /// `GLOBAL`: 1 when global light propagation lights the key light.
    pub global: u32,
    /// `ENVIRONMENT`: 1 when the environment lights shaded samples.
    pub environment: u32,
    /// `LIGHT_MAP`: 1 when the light map lights the key light.
    pub light_map: u32,
    /// `POINT_LIGHTS`: 1 when some light is a point light, 0 when all are
    /// directions (the point-light code is compiled out: lanes run in lockstep, so
    /// a branch not taken still costs its body; 25% of a shaded frame on lavapipe).
    pub point_lights: u32,
    /// `LIGHT_COUNT`: the number of lights shaded samples loop over
    /// (`Lighting::light_count`), so the loop has a constant length (8–10% of a
    /// shaded frame on lavapipe); 0 in unlit variants, which have no such loop.
    pub lights: u32,
    /// `SHININESS_BITS` ([`lumivox_scene::gpu_data::specular_power_bits`]): a whole
    /// shininess is taken by squaring instead of `pow` (10% of a shaded frame on
    /// lavapipe); 0 in unlit variants and for other shininesses.
    pub shininess_bits: u32,
    /// `ADAPTIVE_STEPS` (`MultiresSampling::adaptive_steps`; DVR of multiresolution
    /// volumes only, else 1).
    pub adaptive_steps: u32,
}

impl RaycastVariant {
    pub fn unshaded(mode: u32) -> Self {
        Self {
            mode,
            shading: 0,
            gradient: 0,
            shadows: 0,
            shadow_pairs: 0,
            ambient: 0,
            global: 0,
            environment: 0,
            light_map: 0,
            point_lights: 0,
            lights: 0,
            shininess_bits: 0,
            adaptive_steps: 1,
        }
    }

    /// The variant the ray pass of a frame with `settings` runs. The G-buffer pass
    /// of deferred shading is unlit: the deferred pass lights its hits
    /// ([`RaycastVariant::lighting`]).
    pub fn of(settings: &RenderSettings) -> Self {
        let v = Self::lighting(settings);
        if v.mode == DEFERRED_ISO_KERNEL {
            return Self::unshaded(v.mode);
        }
        Self {
            adaptive_steps: if settings.mode == RenderMode::Dvr {
                settings.multires.adaptive_steps
            } else {
                1
            },
            ..v
        }
    }

    /// How the frame's samples or surfaces are lit, wherever that happens. The
    /// projections (MIP, MinIP, average) are never lit, so they build no light
    /// caches either.
    pub fn lighting(settings: &RenderSettings) -> Self {
        let l = &settings.lighting;
        let kernel = settings.raycast_kernel_id();
        let lit_mode = settings.mode.composites() || settings.mode.draws_isosurfaces();
        if !lit_mode {
            return Self::unshaded(kernel);
        }
        let ambient = l.ambient_occlusion.shader_id();
        let global = u32::from(l.global_light.enabled);
        let light_map =
            u32::from(settings.illumination == lumivox_scene::path_tracing::Illumination::Lightmap);
        if l.shading == Shading::None {
            // Unshaded isosurfaces keep their fixed headlight: only DVR samples
            // (DVR, hybrid) take ambient occlusion and global light without shading.
            if !settings.mode.composites() {
                return Self::unshaded(kernel);
            }
            return Self {
                ambient,
                global,
                light_map,
                ..Self::unshaded(kernel)
            };
        }
        Self {
            mode: kernel,
            shading: 1,
            gradient: match (l.precomputed_gradients, l.gradient) {
                (true, _) => 2,
                (false, lumivox_scene::GradientFilter::Central) => 0,
                (false, lumivox_scene::GradientFilter::Sobel) => 1,
            },
            shadows: l.shadows.shader_id(),
            shadow_pairs: 0,
            ambient,
            global,
            environment: u32::from(l.environment.enabled),
            light_map,
            point_lights: u32::from(l.has_point_lights()),
            lights: l.light_count(),
            shininess_bits: lumivox_scene::gpu_data::specular_power_bits(l.shininess),
            adaptive_steps: 1,
        }
    }
}

/// Which ray-casting kernel a frame runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RaycastKernel {
    Render(RaycastVariant),
    /// Same rays and fetches, nothing else: the speed limit for `Render`.
    FetchCeiling,
}

impl RaycastKernel {
    /// Whether the kernel stores its first surface hits (`surface_hits`): the iso
    /// and hybrid modes and the deferred G-buffer do, the others store nothing
    /// there (raycast.wgsl).
    pub fn writes_surface_hits(self) -> bool {
        matches!(self, Self::Render(v) if v.mode >= 4)
    }
}
