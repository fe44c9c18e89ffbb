//! The long-lived renderer: pipelines, sampler and the baked TF table.
//!
//! A frame is: validate → bake the TF table if its key changed → write uniforms →
//! reclassify the volume's bricks if the TF, range or mode changed → rebuild the
//! light caches the frame reads if their inputs changed (`passes::lighting`) →
//! ray-cast pass → display pass → submit. Nothing is rebuilt per frame except the
//! uniform contents; bind groups are cached on the target by what they reference.

use lumivox_scene::gpu_data::{
    BrickUniforms, LightingUniforms, RaycastUniforms, interleaved_tile_row_step,
};
use lumivox_scene::path_tracing::Illumination;
use lumivox_scene::{Camera, RenderSettings, TransferFunction};

use crate::bricks::{BrickClassifier, ClassifyKey};
use crate::geometry::{GeometryLayer, NoGeometry};
use crate::passes::deferred::DeferredShadePass;
use crate::passes::display::DisplayPass;
use crate::passes::lighting::{CacheBuilds, CacheInputs, LightingPass};
use crate::passes::mc_iso::McIsoPass;
use crate::passes::occlusion::LaoProgress;
use crate::passes::path_tracing::PathTracePass;
use crate::passes::raycast::{DEFERRED_ISO_KERNEL, RaycastKernel, RaycastPass, RaycastVariant};
use crate::readback::read_texture;
use crate::timing::{FrameTimer, PassTime};
use crate::transfer_table::TransferTable;
use crate::volume_texture::next_id;
use crate::{Frame, GpuContext, GpuVolume, RenderError, RenderTarget};

/// Which passes of a frame run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FramePasses {
    Full,
    /// The ray pass only (its first-hit G-buffer), no shading or display.
    SurfaceHitsOnly,
    /// Deferred shading and display over the G-buffer already there.
    ShadeOnly,
}

#[derive(Debug)]
pub struct Renderer {
    id: u64,
    raycast: RaycastPass,
    display: DisplayPass,
    deferred: DeferredShadePass,
    lighting: LightingPass,
    path_tracer: PathTracePass,
    mc_iso: McIsoPass,
    sampler: wgpu::Sampler,
    tf_table: TransferTable,
    classifier: BrickClassifier,
    no_geometry: NoGeometry,
    /// GPU time per phase, once [`Renderer::enable_pass_timing`] has been called.
    timer: Option<FrameTimer>,
}

impl Renderer {
    pub fn new(ctx: &GpuContext) -> Result<Self, RenderError> {
        let sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("lumivox linear clamp"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            ..Default::default()
        });
        let raycast = RaycastPass::new(ctx);
        let lighting = LightingPass::new(
            ctx,
            &raycast.bind_group_layout,
            raycast.lighting_layout.clone(),
        );
        let deferred = DeferredShadePass::new(ctx, &raycast.lighting_layout);
        let path_tracer =
            PathTracePass::new(ctx, &raycast.bind_group_layout, &raycast.lighting_layout)?;
        let mc_iso = McIsoPass::new(ctx, &deferred.bind_group_layout, &raycast.lighting_layout);
        Ok(Self {
            id: next_id(),
            raycast,
            lighting,
            display: DisplayPass::new(ctx)?,
            deferred,
            path_tracer,
            mc_iso,
            sampler,
            tf_table: TransferTable::new(ctx)?,
            classifier: BrickClassifier::new(ctx)?,
            no_geometry: NoGeometry::new(ctx),
            timer: None,
        })
    }

    /// Builds every pipeline now, so that the first frame of a mode is not slower.
    pub fn prepare_all(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        self.raycast.prepare_all(ctx)?;
        self.deferred.prepare(ctx)
    }

    /// Times every later frame's phases on the GPU (timestamp queries); read them
    /// with [`Renderer::pass_times`]. Fails with a message on devices without
    /// `TIMESTAMP_QUERY`.
    pub fn enable_pass_timing(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        if self.timer.is_none() {
            self.timer = Some(FrameTimer::new(ctx)?);
        }
        Ok(())
    }

    /// The GPU time of each phase of the last frame (blocks until it has finished);
    /// empty until [`Renderer::enable_pass_timing`] and a frame.
    pub fn pass_times(&self, ctx: &GpuContext) -> Result<Vec<PassTime>, RenderError> {
        match &self.timer {
            Some(timer) => timer.read(ctx),
            None => Ok(Vec::new()),
        }
    }

    /// The TF table exactly as the kernels see it for `settings`.
    pub fn transfer_table(tf: &TransferFunction, settings: &RenderSettings) -> Vec<[f32; 4]> {
        TransferTable::table_for(tf, settings)
    }

    /// The uniforms a frame of `volume` with these parameters uses.
    pub fn uniforms(
        volume: &GpuVolume,
        camera: &Camera,
        settings: &RenderSettings,
        size: [u32; 2],
    ) -> Result<RaycastUniforms, RenderError> {
        settings.validate()?;
        let basis = camera.basis(size[0], size[1])?;
        let [scale, offset] = volume.value_map(settings.value_range());
        Ok(RaycastUniforms::new(
            &volume.geometry,
            &volume.bricks.layout,
            &basis,
            settings,
            size,
            scale,
            offset,
            &Self::normalised_isovalues(volume, settings),
        ))
    }

    /// The lighting uniforms a frame of `volume` with these parameters uses.
    pub fn lighting_uniforms(
        volume: &GpuVolume,
        tf: &TransferFunction,
        camera: &Camera,
        settings: &RenderSettings,
        size: [u32; 2],
    ) -> Result<LightingUniforms, RenderError> {
        let basis = camera.basis(size[0], size[1])?;
        let table_step = crate::transfer_table::table_step_voxels(tf, settings);
        Ok(LightingUniforms::new(
            settings,
            &volume.geometry,
            &basis,
            table_step,
        )?)
    }

    /// How many times each light cache has been built by this renderer.
    pub fn cache_builds(&self) -> CacheBuilds {
        self.lighting.builds
    }

    /// The shadow volume the last frame with `shadows: volume` read: RGB
    /// transmittance per shadow-volume voxel, x fastest.
    pub fn read_shadow_volume(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        read_half4(ctx, self.lighting.shadow_volume_texture())
    }

    /// The light map the last frame with `illumination: lightmap` read: the key
    /// light's mix(T, I, s) per shadow-volume voxel, x fastest.
    pub fn read_light_map(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        read_half4(ctx, self.lighting.light_map_texture())
    }

    /// The LAO map the last frame with `ambient_occlusion: lao` read: per map voxel
    /// the emitted light (rgb) and the occlusion light (a), x fastest.
    pub fn read_lao_map(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        read_half4(ctx, self.lighting.lao_texture())
    }

    /// The LAO kernel's uniform block for a frame of `settings` adding `count`
    /// directions after `first` (the CPU twin takes the same).
    pub fn lao_uniforms(
        volume: &GpuVolume,
        tf: &TransferFunction,
        settings: &RenderSettings,
        first: u32,
        count: u32,
    ) -> lumivox_scene::gpu_data::LaoUniforms {
        lumivox_scene::gpu_data::LaoUniforms::new(
            &settings.lighting.lao,
            tf,
            &volume.geometry,
            crate::transfer_table::table_step_voxels(tf, settings),
            first,
            count,
        )
    }

    /// The global-light kernels' uniform block for a frame of `settings` adding
    /// `count` in-scattering directions after `first` (the CPU twin takes the same).
    pub fn global_uniforms(
        volume: &GpuVolume,
        tf: &TransferFunction,
        settings: &RenderSettings,
        first: u32,
        count: u32,
    ) -> lumivox_scene::gpu_data::GlobalUniforms {
        lumivox_scene::gpu_data::GlobalUniforms::new(
            &settings.lighting.global_light,
            &volume.geometry,
            crate::transfer_table::table_step_voxels(tf, settings),
            first,
            count,
        )
    }

    /// The global light the last frame with `global_light.enabled` read: the local
    /// segments' RGB transmittance T_lp per map voxel, the SVR's T_g per SVR voxel,
    /// and the in-scattered light I_s (rgb; a the phase weights so far) per map
    /// voxel, x fastest.
    pub fn read_global_light(&self, ctx: &GpuContext) -> Result<GlobalLightMaps, RenderError> {
        let [segments, svr, scatter] = self.lighting.global_light_textures();
        Ok(GlobalLightMaps {
            segments: read_half4(ctx, segments)?,
            svr: read_half4(ctx, svr)?,
            scatter: read_half4(ctx, scatter)?,
        })
    }

    /// Gives the renderer the environment that lights shaded samples in frames with
    /// `lighting.environment.enabled` (`PreparedEnvironment::new` rounds it to
    /// what the GPU holds and filters its irradiance map).
    pub fn set_environment(
        &mut self,
        ctx: &GpuContext,
        env: &lumivox_scene::environment::PreparedEnvironment,
    ) -> Result<(), RenderError> {
        self.lighting.set_environment(ctx, env)?;
        self.path_tracer.set_environment(ctx, &env.importance);
        Ok(())
    }

    /// How many times the path tracer's majorant grid has been built.
    pub fn majorant_builds(&self) -> u64 {
        self.path_tracer.majorant_builds
    }

    /// The path tracer's majorant grid: per brick the largest table opacity a
    /// sample in it can have (after a path-traced frame).
    pub fn read_majorants(&self, ctx: &GpuContext) -> Result<Vec<f32>, RenderError> {
        let grid = self.path_tracer.majorant_grid().ok_or_else(no_cache)?;
        Ok(bytemuck::pod_collect_to_vec(&read_texture(ctx, grid, 4)?))
    }

    /// The path tracer's uniform block for a frame of `settings` (the CPU twin
    /// takes the same).
    pub fn path_uniforms(
        &self,
        tf: &TransferFunction,
        settings: &RenderSettings,
    ) -> lumivox_scene::gpu_data::PathUniforms {
        lumivox_scene::gpu_data::PathUniforms::new(
            settings,
            crate::transfer_table::table_step_voxels(tf, settings),
            self.path_tracer.importance(),
        )
    }

    /// How many of the in-scattering map's J directions are in (`None`: no frame
    /// has used global light). Progressive, one more per frame.
    pub fn global_light_progress(&self) -> Option<LaoProgress> {
        self.lighting.global_light_progress()
    }

    /// Gives the renderer dynamic ambient occlusion's clustered local histograms of
    /// `volume` (`LocalHistograms::compute` with the frame's `dao` settings and value
    /// range), for frames with `ambient_occlusion: dao`.
    pub fn set_local_histograms(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        histograms: lumivox_scene::LocalHistograms,
    ) -> Result<(), RenderError> {
        self.lighting
            .set_local_histograms(ctx, volume.id, histograms)
    }

    /// How long the last DAO environment update (on a TF change: one environment
    /// per cluster on the CPU, and its upload) took.
    pub fn dao_update_time(&self) -> Option<std::time::Duration> {
        self.lighting.dao_update_time()
    }

    /// How many of the LAO map's K directions are in (`None`: no frame has used
    /// LAO). A progressive map gains one per frame; render again until complete.
    pub fn lao_progress(&self) -> Option<LaoProgress> {
        self.lighting.lao_progress()
    }

    /// The precomputed gradient volume: per voxel ∇ of the raw texel value (xyz) and
    /// the raw value (w). For a multiresolution volume lit from its gradient atlas:
    /// the atlas's texels (w zero).
    pub fn read_gradients(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        let texture = self.lighting.gradient_texture().ok_or_else(no_cache)?;
        if texture.format() == wgpu::TextureFormat::Rgba32Float {
            return Ok(bytemuck::pod_collect_to_vec(&read_texture(
                ctx, texture, 16,
            )?));
        }
        read_half4(ctx, Some(texture))
    }

    /// The shadow map's first-hit depths, row by row.
    pub fn read_shadow_map(&self, ctx: &GpuContext) -> Result<Vec<f32>, RenderError> {
        let texture = self.lighting.shadow_map_texture().ok_or_else(no_cache)?;
        Ok(bytemuck::pod_collect_to_vec(&read_texture(
            ctx, texture, 4,
        )?))
    }

    /// The deep shadow map's keys, (depth, RGB transmittance), `dsm_keys` per texel.
    pub fn read_deep_shadow_map(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, RenderError> {
        let texture = self
            .lighting
            .deep_shadow_map_texture()
            .ok_or_else(no_cache)?;
        // Layer k holds key k of every texel; the keys of a texel come together.
        let layers: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&read_texture(ctx, texture, 16)?);
        let keys = texture.depth_or_array_layers() as usize;
        let texels = layers.len() / keys;
        Ok((0..layers.len())
            .map(|i| layers[(i % keys) * texels + i / keys])
            .collect())
    }

    fn normalised_isovalues(volume: &GpuVolume, settings: &RenderSettings) -> Vec<f32> {
        settings
            .isosurfaces
            .iter()
            .map(|iso| volume.normalise(settings.value_range(), f64::from(iso.value)))
            .collect()
    }

    /// Renders one frame into `target` and submits it; read it with
    /// [`RenderTarget::read_frame`] or use [`Renderer::render_frame`].
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: &TransferFunction,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        tf.validate()?;
        target.samples = 1;
        self.run(
            ctx,
            volume,
            Some(tf),
            camera,
            settings,
            target,
            RaycastKernel::Render(RaycastVariant::of(settings)),
            FramePasses::Full,
            None,
        )
    }

    /// [`Renderer::render`] with the host's opaque geometry: rays stop at its depth
    /// and the volume composites over its colour ([`GeometryLayer`]).
    #[allow(clippy::too_many_arguments)]
    pub fn render_with_geometry(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: &TransferFunction,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
        geometry: &GeometryLayer,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        tf.validate()?;
        target.samples = 1;
        self.run(
            ctx,
            volume,
            Some(tf),
            camera,
            settings,
            target,
            RaycastKernel::Render(RaycastVariant::of(settings)),
            FramePasses::Full,
            Some(geometry),
        )
    }

    /// Runs the fetch-only ceiling kernel with the same rays as [`Renderer::render`].
    pub fn render_fetch_ceiling(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        if volume.multires.is_some() {
            return Err(RenderError::UnsupportedVolume(
                "the fetch-only ceiling reads a plain volume texture; upload the volume with \
                 GpuVolume::upload to measure it"
                    .into(),
            ));
        }
        target.samples = 1;
        self.run(
            ctx,
            volume,
            None,
            camera,
            settings,
            target,
            RaycastKernel::FetchCeiling,
            FramePasses::Full,
            None,
        )
    }

    /// Finds every pixel's first isosurface hit into [`RenderTarget::surface`]
    /// (texture-space position and ray t; t = −1 for none) and nothing else: the
    /// G-buffer pass of deferred shading, for picking and depth. `settings` must be
    /// in the iso mode.
    pub fn render_surface_hits(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        let deferred = RenderSettings {
            deferred_shading: true,
            curvature_color: false,
            ..settings.clone()
        };
        // The iso kernel reads no TF: the table is left as it is.
        target.samples = 1;
        self.run(
            ctx,
            volume,
            None,
            camera,
            &deferred,
            target,
            RaycastKernel::Render(RaycastVariant::unshaded(DEFERRED_ISO_KERNEL)),
            FramePasses::SurfaceHitsOnly,
            None,
        )
    }

    /// Shades the G-buffer the last deferred frame left in `target` again, with new
    /// surface colours, opacities or curvature colouring, without casting a ray: the
    /// point of deferred shading. `camera` and the surfaces' values must be those of
    /// that frame.
    pub fn reshade(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        let deferred = RenderSettings {
            deferred_shading: true,
            ..settings.clone()
        };
        target.samples = 1;
        self.run(
            ctx,
            volume,
            None,
            camera,
            &deferred,
            target,
            RaycastKernel::Render(RaycastVariant::unshaded(DEFERRED_ISO_KERNEL)),
            FramePasses::ShadeOnly,
            None,
        )
    }

    /// Adds one more frame of the same view to `target`'s running mean and shows
    /// the mean: progressive refinement of the stochastic parts of a frame (ray
    /// jitter, soft-shadow discs), each new frame with the next `frame_index`.
    /// Start with [`Renderer::render`]; every argument but the target must be what
    /// that frame had, or the mean mixes two views. Returns the frames now in it.
    pub fn refine(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: &TransferFunction,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
    ) -> Result<u32, RenderError> {
        tf.validate()?;
        if target.samples == 0 {
            // Nothing to add to: this frame starts the mean.
            self.render(ctx, volume, tf, camera, settings, target)?;
            return Ok(target.samples);
        }
        let next = target.samples.saturating_add(1);
        let sample = RenderSettings {
            frame_index: settings.frame_index.wrapping_add(next - 1),
            ..settings.clone()
        };
        target.samples = next;
        self.run(
            ctx,
            volume,
            Some(tf),
            camera,
            &sample,
            target,
            RaycastKernel::Render(RaycastVariant::of(&sample)),
            FramePasses::Full,
            None,
        )?;
        Ok(target.samples)
    }

    /// Renders, waits and reads the frame back.
    pub fn render_frame(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: &TransferFunction,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
    ) -> Result<Frame, RenderError> {
        self.render(ctx, volume, tf, camera, settings, target)?;
        target.read_frame(ctx)
    }

    /// Classifies `volume`'s bricks for `tf` and `settings` now, if they changed
    /// since its last classification, and waits for the GPU. Frames do this by
    /// themselves; this is for timing it and for reading the grid
    /// ([`crate::bricks::BrickGrid::read_occupancy`]). Returns whether it ran.
    pub fn classify_bricks(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: &TransferFunction,
        settings: &RenderSettings,
    ) -> Result<bool, RenderError> {
        tf.validate()?;
        settings.validate()?;
        self.tf_table.update(ctx, tf, settings);
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("lumivox brick classification"),
            });
        let [value_scale, value_offset] = volume.value_map(settings.value_range());
        let brick_uniforms = BrickUniforms::new(
            &volume.bricks.layout,
            settings.mode.classify_by(),
            value_scale,
            value_offset,
            &Self::normalised_isovalues(volume, settings),
        );
        let ran = encode_classification(
            &mut self.classifier,
            &self.tf_table,
            ctx,
            &mut encoder,
            volume,
            brick_uniforms,
        );
        ctx.queue.submit([encoder.finish()]);
        ctx.wait_idle()?;
        Ok(ran)
    }

    /// [`Renderer::run_passes`], keeping the target's sample count true: a frame
    /// that fails, or that has no display pass, leaves no mean to refine.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: Option<&TransferFunction>,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
        kernel: RaycastKernel,
        passes: FramePasses,
        geometry: Option<&GeometryLayer>,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        let displays =
            kernel != RaycastKernel::FetchCeiling && passes != FramePasses::SurfaceHitsOnly;
        // A multiresolution volume reads precomputed gradients from its gradient
        // atlas, if its blocks carry them with the asked filter; else it takes them
        // on the fly: a gradient volume would hold every voxel at full resolution.
        let on_the_fly;
        let (settings, kernel) = if volume.multires.is_some()
            && settings.lighting.precomputed_gradients
            && volume.gradient_atlas_for(settings).is_none()
        {
            let mut s = settings.clone();
            s.lighting.precomputed_gradients = false;
            on_the_fly = s;
            let kernel = match kernel {
                RaycastKernel::Render(v) if v.gradient == 2 => {
                    RaycastKernel::Render(RaycastVariant {
                        gradient: RaycastVariant::lighting(&on_the_fly).gradient,
                        ..v
                    })
                }
                k => k,
            };
            (&on_the_fly, kernel)
        } else {
            (settings, kernel)
        };
        let ran = self.run_passes(
            ctx, volume, tf, camera, settings, target, kernel, passes, geometry,
        );
        if ran.is_err() || !displays {
            target.samples = 0;
        }
        ran
    }

    #[allow(clippy::too_many_arguments)]
    fn run_passes(
        &mut self,
        ctx: &GpuContext,
        volume: &GpuVolume,
        tf: Option<&TransferFunction>,
        camera: &Camera,
        settings: &RenderSettings,
        target: &mut RenderTarget,
        kernel: RaycastKernel,
        passes: FramePasses,
        geometry: Option<&GeometryLayer>,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        let size = [target.width, target.height];
        let displays_frame =
            kernel != RaycastKernel::FetchCeiling && passes != FramePasses::SurfaceHitsOnly;
        let mut uniforms = Self::uniforms(volume, camera, settings, size)?;
        // lavapipe gives each thread a contiguous run of workgroups; spread each
        // run over the whole image so that no thread waits for another's costlier
        // part (tile_pixel in raycast_bindings.wgsl; docs/performance.md).
        if ctx.info.device_type == wgpu::DeviceType::Cpu {
            uniforms.tile_row_step =
                interleaved_tile_row_step(size[1].div_ceil(lumivox_shaders::WORKGROUP_SIZE));
        }
        // Every kernel that reads the volume is built for how this one is read.
        let sampling = volume.sampling(settings);
        self.raycast.pipelines.set_sampling(sampling);
        self.deferred.pipelines.set_sampling(sampling);
        self.mc_iso.pipeline.set_sampling(sampling);
        self.path_tracer.pipeline.set_sampling(sampling);
        self.lighting.set_sampling(sampling);
        let geometry_views = match geometry {
            Some(g) => {
                g.validate(size)?;
                uniforms.geometry = 1;
                uniforms.geometry_near = g.near;
                uniforms.geometry_far = g.far;
                Some((
                    g.depth.create_view(&Default::default()),
                    g.color.create_view(&Default::default()),
                ))
            }
            None => None,
        };
        if let Some(tf) = tf {
            self.tf_table.update(ctx, tf, settings);
        }
        // The step the bound table is for (frames before any TF, e.g. surface hits
        // only, light nothing).
        let table_step = self
            .tf_table
            .baked_tf()
            .map_or(settings.step_len_voxels, |tf| {
                crate::transfer_table::table_step_voxels(tf, settings)
            });
        let mut lighting_uniforms = LightingUniforms::new(
            settings,
            &volume.geometry,
            &camera.basis(size[0], size[1])?,
            table_step,
        )?;
        let kernel = match kernel {
            RaycastKernel::Render(v)
                if shadow_volume_in_pairs(ctx, volume, settings, &v, &lighting_uniforms) =>
            {
                RaycastKernel::Render(RaycastVariant {
                    shadow_pairs: 1,
                    ..v
                })
            }
            k => k,
        };
        if settings.lighting.environment.enabled {
            let mean = self.lighting.environment_mean().ok_or_else(|| {
                RenderError::Scene(lumivox_scene::SceneError::Settings(
                    "environment light needs a map: give one to Renderer::set_environment \
                     (lumivox::environment::load_exr, or Sky::render)"
                        .into(),
                ))
            })?;
            lighting_uniforms.env_mean = mean.map(|m| m * settings.lighting.environment.intensity);
        }
        ctx.queue
            .write_buffer(&target.uniforms, 0, bytemuck::bytes_of(&uniforms));
        ctx.queue.write_buffer(
            &target.display_uniforms,
            0,
            bytemuck::bytes_of(&lumivox_scene::gpu_data::DisplayUniforms::new(
                target.samples,
                settings,
            )),
        );
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("lumivox frame"),
            });
        let mut timer = self.timer.as_mut();
        if let Some(t) = timer.as_deref_mut() {
            t.begin(&mut encoder);
        }
        if uniforms.skip == 1 && passes != FramePasses::ShadeOnly {
            // Derived from the frame's uniforms: nothing is recomputed or allocated.
            let brick_uniforms = BrickUniforms::for_frame(
                &volume.bricks.layout,
                settings.mode.classify_by(),
                &uniforms,
            );
            encode_classification(
                &mut self.classifier,
                &self.tf_table,
                ctx,
                &mut encoder,
                volume,
                brick_uniforms,
            );
        }
        // Cached per (renderer, volume); a frame with geometry binds the host's
        // images in a bind group of its own.
        let key = (self.id, volume.id);
        let (depth_view, color_view) = match &geometry_views {
            Some((d, c)) => (d, c),
            None => (&self.no_geometry.depth, &self.no_geometry.color),
        };
        let make_raycast_group = || {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lumivox raycast"),
                layout: &self.raycast.bind_group_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: target.uniforms.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&volume.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::Sampler(&self.sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&self.tf_table.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::TextureView(&target.linear_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wgpu::BindingResource::TextureView(
                            &volume.bricks.distance_texture.view,
                        ),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: wgpu::BindingResource::TextureView(&target.surface_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 8,
                        resource: wgpu::BindingResource::TextureView(depth_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 9,
                        resource: wgpu::BindingResource::TextureView(color_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 10,
                        resource: wgpu::BindingResource::TextureView(&volume.block_index),
                    },
                    wgpu::BindGroupEntry {
                        binding: 11,
                        resource: wgpu::BindingResource::TextureView(&volume.slices),
                    },
                ],
            })
        };
        let frame_group = geometry_views.as_ref().map(|_| make_raycast_group());
        if frame_group.is_none() && target.raycast_bind_group.as_ref().map(|(k, _)| *k) != Some(key)
        {
            target.raycast_bind_group = Some((key, make_raycast_group()));
        }
        if target.display_bind_group.as_ref().map(|(k, _)| *k) != Some(self.id) {
            let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lumivox display"),
                layout: &self.display.bind_group_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&target.linear_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&target.display_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: target.running_sum.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: target.display_uniforms.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: target.running_square.as_entire_binding(),
                    },
                ],
            });
            target.display_bind_group = Some((self.id, bind_group));
        }
        if displays_frame && target.samples == 2 {
            // The linear image still holds the mean's first frame.
            let display_bg = &target.display_bind_group.as_ref().expect("set above").1;
            self.display.encode_start_of_sums(
                &mut encoder,
                display_bg,
                (target.width, target.height),
            );
        }
        let raycast_bg = match &frame_group {
            Some(g) => g,
            None => &target.raycast_bind_group.as_ref().expect("set above").1,
        };
        // The path tracer takes the ray pass's place and reads no light cache.
        let path_traced = settings.illumination == Illumination::Pathtrace
            && matches!(kernel, RaycastKernel::Render(_));
        let inputs = CacheInputs {
            settings,
            volume_id: volume.sampled_id(sampling),
            volume_base_id: volume.id,
            volume_dims: volume.geometry.dims,
            volume_format: volume.format,
            volume_gradients: volume.gradient_atlas_for(settings),
            table_bake: self.tf_table.bake_id,
            raycast_uniforms: &uniforms,
            lighting_uniforms: &lighting_uniforms,
            raycast_group: raycast_bg,
            build_caches: passes != FramePasses::SurfaceHitsOnly && !path_traced,
            tf: self.tf_table.baked_tf(),
            geometry: &volume.geometry,
            shadow_pairs: matches!(kernel, RaycastKernel::Render(v) if v.shadow_pairs == 1),
        };
        // Whether the surface-hit image holds this frame's hits; reshading keeps
        // the last frame's.
        let mut surface_hits = target.surface_hits;
        let encoded = self
            .lighting
            .prepare(ctx, &mut encoder, &inputs)
            .and_then(|group| {
                if path_traced {
                    surface_hits = false;
                    let path_uniforms = lumivox_scene::gpu_data::PathUniforms::new(
                        settings,
                        table_step,
                        self.path_tracer.importance(),
                    );
                    self.path_tracer.encode(
                        ctx,
                        &mut encoder,
                        volume,
                        &self.tf_table,
                        &path_uniforms,
                        [uniforms.value_scale, uniforms.value_offset],
                        raycast_bg,
                        &group,
                        (target.width, target.height),
                        timer.as_deref_mut().and_then(|t| t.pass("path tracing")),
                    )?;
                } else if passes != FramePasses::ShadeOnly {
                    // Reshading keeps the last frame's G-buffer: no ray pass.
                    surface_hits = kernel.writes_surface_hits();
                    self.raycast.encode(
                        ctx,
                        &mut encoder,
                        kernel,
                        raycast_bg,
                        &group,
                        (target.width, target.height),
                        timer.as_deref_mut().and_then(|t| t.pass("ray cast")),
                    )?;
                }
                Ok(group)
            });
        let lighting_group = match encoded {
            Ok(group) => group,
            Err(e) => {
                // The classification and cache updates encoded above are never
                // submitted.
                self.lighting.forget_unsubmitted();
                self.path_tracer.forget_unsubmitted();
                *volume
                    .bricks
                    .classified
                    .lock()
                    .unwrap_or_else(|e| e.into_inner()) = None;
                return Err(e);
            }
        };
        if matches!(kernel, RaycastKernel::Render(v) if v.mode == DEFERRED_ISO_KERNEL)
            && passes != FramePasses::SurfaceHitsOnly
        {
            let key = (self.id, volume.id);
            let make_deferred_group = || {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("lumivox deferred shading"),
                    layout: &self.deferred.bind_group_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: target.uniforms.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&volume.view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&self.sampler),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: wgpu::BindingResource::TextureView(&self.tf_table.view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: wgpu::BindingResource::TextureView(&target.linear_view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 5,
                            resource: wgpu::BindingResource::TextureView(
                                &volume.bricks.distance_texture.view,
                            ),
                        },
                        wgpu::BindGroupEntry {
                            binding: 7,
                            resource: wgpu::BindingResource::TextureView(&target.surface_view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 9,
                            resource: wgpu::BindingResource::TextureView(color_view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 10,
                            resource: wgpu::BindingResource::TextureView(&volume.block_index),
                        },
                        wgpu::BindGroupEntry {
                            binding: 11,
                            resource: wgpu::BindingResource::TextureView(&volume.slices),
                        },
                    ],
                })
            };
            let frame_deferred = geometry_views.as_ref().map(|_| make_deferred_group());
            if frame_deferred.is_none()
                && target.deferred_bind_group.as_ref().map(|(k, _)| *k) != Some(key)
            {
                target.deferred_bind_group = Some((key, make_deferred_group()));
            }
            let bg = match &frame_deferred {
                Some(g) => g,
                None => &target.deferred_bind_group.as_ref().expect("set above").1,
            };
            if settings.illumination == Illumination::McIso {
                self.mc_iso.encode(
                    ctx,
                    &mut encoder,
                    &lumivox_scene::gpu_data::McIsoUniforms::new(&settings.mc_iso),
                    bg,
                    &lighting_group,
                    (target.width, target.height),
                    timer.as_deref_mut().and_then(|t| t.pass("mc iso shading")),
                )?;
            } else {
                self.deferred.encode(
                    ctx,
                    &mut encoder,
                    bg,
                    &lighting_group,
                    RaycastVariant::lighting(settings),
                    (target.width, target.height),
                    timer
                        .as_deref_mut()
                        .and_then(|t| t.pass("deferred shading")),
                )?;
            }
        }
        if displays_frame {
            let display_bg = &target.display_bind_group.as_ref().expect("set above").1;
            self.display.encode(
                &mut encoder,
                display_bg,
                target.samples,
                (target.width, target.height),
                timer.as_deref_mut().and_then(|t| t.pass("display")),
            );
        }
        if let Some(t) = timer {
            t.finish(&mut encoder);
        }
        target.surface_hits = surface_hits;
        Ok(ctx.queue.submit([encoder.finish()]))
    }
}

/// Whether a ray pass of `variant` reads the shadow volume as slice pairs
/// (`shadow_volume_pairs.wgsl`): as the volume itself is read, where its shadows are
/// grey (colored_shadows = 0: one transmittance per voxel), the device filters
/// rg32float and the shadow volume fits its 2D array limits.
fn shadow_volume_in_pairs(
    ctx: &GpuContext,
    volume: &GpuVolume,
    settings: &RenderSettings,
    variant: &RaycastVariant,
    lighting: &LightingUniforms,
) -> bool {
    let limits = ctx.device.limits();
    let [x, y, z] = lighting.shadow_volume_dims;
    variant.shadows == lumivox_scene::ShadowMode::Volume.shader_id()
        && volume.layout == crate::VolumeLayout::SlicePairs
        && settings.lighting.colored_shadows == 0.0
        && ctx.texel_caps().float32_filterable
        && x.max(y) <= limits.max_texture_dimension_2d
        && z <= limits.max_texture_array_layers
}

/// Reclassifies `volume`'s bricks if the table or uniforms changed; whether it ran.
fn encode_classification(
    classifier: &mut BrickClassifier,
    tf_table: &TransferTable,
    ctx: &GpuContext,
    encoder: &mut wgpu::CommandEncoder,
    volume: &GpuVolume,
    brick_uniforms: BrickUniforms,
) -> bool {
    let key = ClassifyKey {
        table_id: tf_table.bake_id,
        uniforms: brick_uniforms,
    };
    classifier.update(
        ctx,
        encoder,
        volume.id,
        &volume.bricks,
        &tf_table.opacity_prefix,
        key,
    )
}

/// The global light's caches as [`Renderer::read_global_light`] reads them.
#[derive(Debug, Clone)]
pub struct GlobalLightMaps {
    pub segments: Vec<[f32; 4]>,
    pub svr: Vec<[f32; 4]>,
    pub scatter: Vec<[f32; 4]>,
}

fn no_cache() -> RenderError {
    RenderError::Readback("no frame has built this cache yet".into())
}

fn read_half4(
    ctx: &GpuContext,
    texture: Option<&wgpu::Texture>,
) -> Result<Vec<[f32; 4]>, RenderError> {
    let texture = texture.ok_or_else(no_cache)?;
    let halves: Vec<half::f16> = bytemuck::pod_collect_to_vec(&read_texture(ctx, texture, 8)?);
    Ok(halves
        .chunks_exact(4)
        .map(|c| [c[0].to_f32(), c[1].to_f32(), c[2].to_f32(), c[3].to_f32()])
        .collect())
}
