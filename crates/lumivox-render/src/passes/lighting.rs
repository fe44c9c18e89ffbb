//! Light for the ray caster: the lighting uniforms (bind group 1) and the caches
//! that the shaded modes read, each built by its own kernel only when what it
//! depends on changed:
//!
//! | cache | kernel | rebuilt when |
//! |---|---|---|
//! | gradient volume (∇ and value; rgba16float, rgba32float for 16-bit unorm and f32 data, which need FLOAT32_FILTERABLE) | `gradient_volume.wgsl`, `gradient_volume_f32.wgsl` | the volume or the filter |
//! | shadow volume (rgba16float, RGB transmittance) | `shadow_volume_sweep.wgsl` / `shadow_volume_rays.wgsl` | the key light, the TF, the value range, the cuts, the volume or its settings |
//! | its slice pairs (rg32float 2D array; grey shadows of slice-pair volumes on devices with FLOAT32_FILTERABLE) | `shadow_volume_pairs.wgsl` | the shadow volume |
//! | shadow map (r32float first-hit depth) | `shadow_map.wgsl` | the same |
//! | deep shadow map (N keys per texel, storage buffer) | `deep_shadow_map.wgsl` | the same |
//! | LAO map (rgba16float, emitted and occlusion light) | `lao_map.wgsl` ([`super::occlusion`]) | the TF, the value range, the cuts, the volume or the LAO settings |
//! | global light: segments, SVR, in-scattering (rgba16float) | `global_light_*.wgsl` ([`super::global_light`]) | the key light's place, the TF, the value range, the cuts, the volume or the global-light settings, each stage only when its inputs changed |
//!
//! The cache kernels take the ray caster's bind group 0 (volume, TF, bricks,
//! uniforms), the lighting uniforms alone as group 1, and their output as group 2.

use lumivox_scene::gpu_data::{LightingUniforms, RaycastUniforms};
use lumivox_scene::{GradientFilter, RenderSettings, ShadowMode};

use super::global_light::{GlobalInputs, GlobalLightPass};
use super::occlusion::{LaoInputs, LaoProgress, OcclusionPass};
use crate::{GpuContext, RenderError};

/// How many times each cache was (re)built by a renderer: to check that caches are
/// reused, and to time rebuilding.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheBuilds {
    pub gradients: u64,
    pub shadow_volume: u64,
    /// The grey shadow volume copied into slice pairs (`shadow_volume_pairs.wgsl`).
    pub shadow_volume_pairs: u64,
    /// Light maps swept (`Illumination::Lightmap`).
    pub light_map: u64,
    pub shadow_map: u64,
    pub deep_shadow_map: u64,
    /// LAO directions computed (K per full map, one per progressive frame).
    pub lao_directions: u64,
    /// DAO environment updates (one per TF change; no pass over the volume).
    pub dao_environments: u64,
    /// Global light: local segment maps, shadow volume representations and
    /// in-scattering directions computed.
    pub global_segments: u64,
    pub global_svr: u64,
    pub global_directions: u64,
}

/// What a shadow cache was built from: the volume, the TF table's bake, and every
/// uniform the cache kernels read except those of other lights and of shading.
#[derive(Debug, Clone, PartialEq)]
struct ShadowKey {
    volume: u64,
    table: u64,
    sweep: bool,
    bytes: Vec<u8>,
}

impl ShadowKey {
    /// `light_map`: the key of the light map, which also depends on its settings.
    fn new(
        volume: u64,
        table: u64,
        sweep: bool,
        light_map: bool,
        u: &RaycastUniforms,
        l: &LightingUniforms,
    ) -> Self {
        let mut key_light = *l;
        for other in key_light.lights.iter_mut().skip(1) {
            *other = bytemuck::Zeroable::zeroed();
        }
        key_light.lights[0].radiance[..3].fill(0.0);
        key_light.light_count = 0;
        key_light.two_sided = 0;
        key_light.shadow_skip = 0;
        key_light.ambient = 0.0;
        key_light.diffuse = 0.0;
        key_light.specular = 0.0;
        key_light.shininess = 0.0;
        key_light.gradient_threshold = 0.0;
        key_light.pcf_radius = 0;
        key_light.map_bias = 0.0;
        key_light.ao_bias = 0.0;
        key_light.ao_bleeding = 0.0;
        key_light.dao_grid_scale = [0.0; 3];
        key_light.dao_grid_offset = 0.0;
        if !light_map {
            key_light.light_map_scattering = 0.0;
            key_light.light_map_spread = 0.0;
        }
        let mut bytes = bytemuck::bytes_of(&key_light).to_vec();
        bytes.extend(medium_bytes(u));
        Self {
            volume,
            table,
            sweep,
            bytes,
        }
    }
}

/// The ray-caster uniforms that decide which medium a volume cache sees: placement,
/// step (the table's opacity correction), value mapping and cuts.
pub(crate) fn medium_bytes(u: &RaycastUniforms) -> Vec<u8> {
    let mut bytes = Vec::new();
    for part in [
        bytemuck::bytes_of(&u.tex_from_scene),
        bytemuck::bytes_of(&u.step_len_voxels),
        bytemuck::bytes_of(&u.value_scale),
        bytemuck::bytes_of(&u.value_offset),
        bytemuck::bytes_of(&u.crop_min),
        bytemuck::bytes_of(&u.crop_max),
        bytemuck::bytes_of(&u.clip_count),
        bytemuck::bytes_of(&u.clip_planes),
    ] {
        bytes.extend_from_slice(part);
    }
    bytes
}

#[derive(Debug)]
struct Cached<K, R> {
    key: K,
    resource: R,
}

#[derive(Debug)]
pub(crate) struct Texture {
    pub(crate) _texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
}

/// One frame's inputs to the caches.
pub(crate) struct CacheInputs<'a> {
    pub settings: &'a RenderSettings,
    pub volume_id: u64,
    /// The volume's own id (`GpuVolume::id`), whatever its sampling and content.
    pub volume_base_id: u64,
    pub volume_dims: [u32; 3],
    pub volume_format: lumivox_scene::texels::TexelFormat,
    /// A multiresolution volume's gradient atlas of the frame's filter: bound in
    /// place of a gradient volume, which is then never built.
    pub volume_gradients: Option<&'a crate::volume_texture::GradientAtlas>,
    pub table_bake: u64,
    pub raycast_uniforms: &'a RaycastUniforms,
    pub lighting_uniforms: &'a LightingUniforms,
    pub raycast_group: &'a wgpu::BindGroup,
    /// Whether this frame lights anything (false: the G-buffer alone).
    pub build_caches: bool,
    /// The TF the table was last baked from (the LAO map reads its emission).
    pub tf: Option<&'a lumivox_scene::TransferFunction>,
    pub geometry: &'a lumivox_scene::VolumeGeometry,
    /// Whether the ray pass reads the shadow volume as slice pairs
    /// (`RaycastVariant::shadow_pairs`).
    pub shadow_pairs: bool,
}

#[derive(Debug)]
pub struct LightingPass {
    /// Group 1 of the ray caster: uniforms and every cache.
    pub(crate) bind_group_layout: wgpu::BindGroupLayout,
    uniform_buffer: wgpu::Buffer,
    /// Group 1 of the cache kernels: the uniforms only.
    uniform_group: wgpu::BindGroup,
    gradient_out: wgpu::BindGroupLayout,
    gradient_out_f32: wgpu::BindGroupLayout,
    volume_out: wgpu::BindGroupLayout,
    pairs_out: wgpu::BindGroupLayout,
    pairs_layout: wgpu::PipelineLayout,
    /// `shadow_volume_pairs.wgsl`, built on first use. It binds only its own group
    /// (the 3D shadow volume in, the pairs out), not the cache kernels' three, and
    /// reads no volume, so it is not one of `pipelines` (built with the volume's
    /// sampling).
    pairs_pipeline: Option<wgpu::ComputePipeline>,
    sweep_out: wgpu::BindGroupLayout,
    map_out: wgpu::BindGroupLayout,
    dsm_out: wgpu::BindGroupLayout,
    gradient_layout: wgpu::PipelineLayout,
    gradient_layout_f32: wgpu::PipelineLayout,
    volume_layout: wgpu::PipelineLayout,
    sweep_layout: wgpu::PipelineLayout,
    map_layout: wgpu::PipelineLayout,
    dsm_layout: wgpu::PipelineLayout,
    pub(crate) pipelines: super::Pipelines<&'static str>,
    dummy_3d: Texture,
    dummy_map: Texture,
    /// Bound where no deep shadow map was built: one texel, one layer.
    dummy_dsm: Texture,
    /// Bound where no dynamic ambient occlusion ran: one environment.
    dummy_env: Texture,
    dummy_ids: Texture,
    gradients: Option<Cached<(u64, GradientFilter), Texture>>,
    /// `gradients` holds a volume's gradient atlas (not built here): dropped as
    /// soon as a frame does not read it, so that it does not outlive its volume.
    gradients_borrowed: bool,
    shadow_volume: Option<Cached<ShadowKey, Texture>>,
    /// `shadow_volume` as slice pairs (rg32float 2D array), where the ray pass
    /// reads them; keyed as the shadow volume it was copied from.
    shadow_pairs: Option<Cached<ShadowKey, Texture>>,
    /// Bound where no shadow pairs were made: one texel, one layer.
    dummy_pairs: Texture,
    /// The light map: the shadow volume's sweep with forward-scattered light.
    light_map: Option<Cached<ShadowKey, Texture>>,
    shadow_map: Option<Cached<ShadowKey, Texture>>,
    /// `dsm_keys` layers of `map_size`² rgba32float texels: key k of every texel
    /// is layer k.
    deep_shadow_map: Option<Cached<ShadowKey, Texture>>,
    occlusion: OcclusionPass,
    global: GlobalLightPass,
    /// The environment's radiance and irradiance maps, and its mean radiance.
    environment: Option<(Texture, Texture, [f32; 3])>,
    dummy_2d: Texture,
    /// Group 1 over the current caches; made again only when one is rebuilt.
    group: Option<wgpu::BindGroup>,
    pub(crate) builds: CacheBuilds,
}

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

fn storage_texture(
    format: wgpu::TextureFormat,
    dim: wgpu::TextureViewDimension,
) -> wgpu::BindingType {
    wgpu::BindingType::StorageTexture {
        access: wgpu::StorageTextureAccess::WriteOnly,
        format,
        view_dimension: dim,
    }
}

fn buffer(ty: wgpu::BufferBindingType, dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

pub(crate) fn texture(
    ctx: &GpuContext,
    label: &'static str,
    size: [u32; 3],
    dimension: wgpu::TextureDimension,
    format: wgpu::TextureFormat,
) -> Result<Texture, RenderError> {
    let texture = ctx.scoped(label, |device| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: size[2],
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    })?;
    let view = texture.create_view(&Default::default());
    Ok(Texture {
        _texture: texture,
        view,
    })
}

/// A 2D texture of `size[2]` layers, viewed as an array whatever their number.
fn layered_texture(
    ctx: &GpuContext,
    label: &'static str,
    size: [u32; 3],
    format: wgpu::TextureFormat,
) -> Result<Texture, RenderError> {
    let Texture { _texture, .. } = texture(ctx, label, size, wgpu::TextureDimension::D2, format)?;
    let view = _texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    });
    Ok(Texture { _texture, view })
}

/// One compute pass: `groups` bound from index 0, one invocation per thread of
/// `threads` in workgroups of `workgroup`.
fn encode_dispatch(
    encoder: &mut wgpu::CommandEncoder,
    name: &'static str,
    pipeline: &wgpu::ComputePipeline,
    groups: &[&wgpu::BindGroup],
    workgroup: [u32; 3],
    threads: [u32; 3],
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(name),
        timestamp_writes: None,
    });
    pass.set_pipeline(pipeline);
    for (index, group) in groups.iter().enumerate() {
        pass.set_bind_group(index as u32, *group, &[]);
    }
    pass.dispatch_workgroups(
        threads[0].div_ceil(workgroup[0]),
        threads[1].div_ceil(workgroup[1]),
        threads[2].div_ceil(workgroup[2]),
    );
}

fn check_limit(what: &'static str, bytes: u64, limit: u64) -> Result<(), RenderError> {
    if bytes > limit {
        return Err(RenderError::OverLimit { what, bytes, limit });
    }
    Ok(())
}

/// Bytes between the sweep's per-slice uniforms (the dynamic-offset alignment).
const SWEEP_STRIDE: u64 = 256;

/// Group 1 of the ray caster (`shaders/common/lighting_bindings.wgsl`).
pub(crate) fn bind_group_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    use wgpu::BufferBindingType as B;
    use wgpu::TextureViewDimension as D;
    let float3d = wgpu::BindingType::Texture {
        sample_type: wgpu::TextureSampleType::Float { filterable: true },
        view_dimension: D::D3,
        multisampled: false,
    };
    let float2d = wgpu::BindingType::Texture {
        sample_type: wgpu::TextureSampleType::Float { filterable: true },
        view_dimension: D::D2,
        multisampled: false,
    };
    ctx.device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox lighting"),
            entries: &[
                entry(0, buffer(B::Uniform, false)),
                entry(1, float3d),
                entry(2, float3d),
                entry(
                    3,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: D::D2,
                        multisampled: false,
                    },
                ),
                entry(
                    4,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: D::D2Array,
                        multisampled: false,
                    },
                ),
                entry(5, float3d),
                entry(
                    6,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Uint,
                        view_dimension: D::D3,
                        multisampled: false,
                    },
                ),
                entry(
                    7,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: D::D1,
                        multisampled: false,
                    },
                ),
                entry(8, float3d),
                entry(9, float2d),
                entry(10, float2d),
                entry(11, float3d),
                entry(
                    12,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: D::D2Array,
                        multisampled: false,
                    },
                ),
            ],
        })
}

impl LightingPass {
    pub fn new(
        ctx: &GpuContext,
        raycast_layout: &wgpu::BindGroupLayout,
        bind_group_layout: wgpu::BindGroupLayout,
    ) -> Self {
        let device = &ctx.device;
        use wgpu::BufferBindingType as B;
        use wgpu::TextureViewDimension as D;
        let uniform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox lighting uniforms"),
            entries: &[entry(0, buffer(B::Uniform, false))],
        });
        let uniform_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox lighting uniforms"),
            size: std::mem::size_of::<LightingUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox lighting uniforms"),
            layout: &uniform_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform_buffer.as_entire_binding(),
            }],
        });
        let out_layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let rgba16_3d = storage_texture(wgpu::TextureFormat::Rgba16Float, D::D3);
        let gradient_out = out_layout("lumivox gradient out", &[entry(0, rgba16_3d)]);
        let gradient_out_f32 = out_layout(
            "lumivox gradient out f32",
            &[entry(
                0,
                storage_texture(wgpu::TextureFormat::Rgba32Float, D::D3),
            )],
        );
        let volume_out = out_layout("lumivox shadow volume out", &[entry(0, rgba16_3d)]);
        let pairs_out = out_layout(
            "lumivox shadow pairs out",
            &[
                entry(
                    0,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: D::D3,
                        multisampled: false,
                    },
                ),
                entry(
                    1,
                    storage_texture(wgpu::TextureFormat::Rg32Float, D::D2Array),
                ),
            ],
        );
        let sweep_out = out_layout(
            "lumivox shadow sweep out",
            &[
                entry(0, rgba16_3d),
                entry(1, buffer(B::Storage { read_only: false }, false)),
                entry(2, buffer(B::Uniform, true)),
            ],
        );
        let map_out = out_layout(
            "lumivox shadow map out",
            &[entry(
                0,
                storage_texture(wgpu::TextureFormat::R32Float, D::D2),
            )],
        );
        let dsm_out = out_layout(
            "lumivox deep shadow map out",
            &[entry(
                0,
                storage_texture(wgpu::TextureFormat::Rgba32Float, D::D2Array),
            )],
        );
        let layout = |out: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox light cache"),
                bind_group_layouts: &[Some(raycast_layout), Some(&uniform_layout), Some(out)],
                immediate_size: 0,
            })
        };
        let dummy_3d = texture(
            ctx,
            "lumivox unused 3D",
            [1, 1, 1],
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::Rgba16Float,
        )
        .expect("a 1-texel texture");
        let dummy_map = texture(
            ctx,
            "lumivox unused shadow map",
            [1, 1, 1],
            wgpu::TextureDimension::D2,
            wgpu::TextureFormat::R32Float,
        )
        .expect("a 1-texel texture");
        let dummy_ids = texture(
            ctx,
            "lumivox unused DAO clusters",
            [1, 1, 1],
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::R32Uint,
        )
        .expect("a 1-texel texture");
        let dummy_dsm = layered_texture(
            ctx,
            "lumivox unused deep shadow map",
            [1, 1, 1],
            wgpu::TextureFormat::Rgba32Float,
        )
        .expect("a 1-texel texture");
        let dummy_pairs = layered_texture(
            ctx,
            "lumivox unused shadow pairs",
            [1, 1, 1],
            wgpu::TextureFormat::Rgba16Float,
        )
        .expect("a 1-texel texture");
        let dummy_env = texture(
            ctx,
            "lumivox unused DAO environments",
            [1, 1, 1],
            wgpu::TextureDimension::D1,
            wgpu::TextureFormat::Rgba32Float,
        )
        .expect("a 1-texel texture");
        Self {
            gradient_layout: layout(&gradient_out),
            gradient_layout_f32: layout(&gradient_out_f32),
            volume_layout: layout(&volume_out),
            pairs_layout: device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("lumivox shadow volume pairs"),
                bind_group_layouts: &[Some(&pairs_out)],
                immediate_size: 0,
            }),
            pairs_pipeline: None,
            sweep_layout: layout(&sweep_out),
            map_layout: layout(&map_out),
            dsm_layout: layout(&dsm_out),
            bind_group_layout,
            uniform_buffer,
            uniform_group,
            gradient_out,
            gradient_out_f32,
            volume_out,
            pairs_out,
            sweep_out,
            map_out,
            dsm_out,
            pipelines: Default::default(),
            dummy_3d,
            dummy_map,
            dummy_dsm,
            dummy_env,
            dummy_ids,
            dummy_pairs,
            shadow_pairs: None,
            gradients: None,
            gradients_borrowed: false,
            shadow_volume: None,
            light_map: None,
            shadow_map: None,
            deep_shadow_map: None,
            occlusion: OcclusionPass::new(ctx, raycast_layout, &uniform_layout),
            global: GlobalLightPass::new(ctx, raycast_layout, &uniform_layout),
            environment: None,
            dummy_2d: texture(
                ctx,
                "lumivox unused environment",
                [1, 1, 1],
                wgpu::TextureDimension::D2,
                wgpu::TextureFormat::Rgba16Float,
            )
            .expect("a 1-texel texture"),
            group: None,
            builds: CacheBuilds::default(),
        }
    }

    /// A cache kernel's output group: `resources` at bindings 0, 1, ….
    fn output_group(
        ctx: &GpuContext,
        layout: &wgpu::BindGroupLayout,
        resources: &[wgpu::BindingResource<'_>],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
            .iter()
            .enumerate()
            .map(|(binding, resource)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource: resource.clone(),
            })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox light cache out"),
            layout,
            entries: &entries,
        })
    }

    /// Builds this pass's kernels (and LAO's and global light's) for volumes read
    /// with `sampling` (`GpuVolume::sampling`).
    pub(crate) fn set_sampling(&mut self, sampling: super::VolumeSampling) {
        self.pipelines.set_sampling(sampling);
        self.occlusion.pipeline.set_sampling(sampling);
        self.global.pipelines.set_sampling(sampling);
    }

    fn pipeline(
        &mut self,
        ctx: &GpuContext,
        name: &'static str,
        kernel: lumivox_shaders::Kernel,
        constants: &[(&str, f64)],
    ) -> Result<&wgpu::ComputePipeline, RenderError> {
        {
            let layout = match kernel.file {
                "gradient_volume.wgsl" => &self.gradient_layout,
                "gradient_volume_f32.wgsl" => &self.gradient_layout_f32,
                "shadow_volume_rays.wgsl" => &self.volume_layout,
                "shadow_volume_sweep.wgsl" => &self.sweep_layout,
                "shadow_map.wgsl" => &self.map_layout,
                _ => &self.dsm_layout,
            };
            self.pipelines.get(ctx, layout, kernel, name, constants)
        }
    }

    /// Writes the frame's lighting uniforms, brings the caches the frame reads up to
    /// date (encoding their kernels before the ray pass), and returns group 1.
    pub(crate) fn prepare(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<wgpu::BindGroup, RenderError> {
        ctx.queue.write_buffer(
            &self.uniform_buffer,
            0,
            bytemuck::bytes_of(inp.lighting_uniforms),
        );
        let lighting = &inp.settings.lighting;
        let variant = super::raycast::RaycastVariant::lighting(inp.settings);
        let shaded = inp.build_caches && variant.shading == 1;
        let before = self.builds;
        let mut updated = Ok(());
        let reads_atlas = variant.shading == 1
            && lighting.precomputed_gradients
            && inp.volume_gradients.is_some();
        if self.gradients_borrowed && !reads_atlas {
            self.gradients = None;
            self.gradients_borrowed = false;
            self.group = None;
        }
        if shaded && lighting.precomputed_gradients {
            updated = self.update_gradients(ctx, encoder, inp);
        }
        if shaded && updated.is_ok() {
            updated = match lighting.shadows {
                ShadowMode::Volume => self.update_shadow_volume(ctx, encoder, inp),
                ShadowMode::Map => self.update_shadow_map(ctx, encoder, inp),
                ShadowMode::Deep => self.update_deep_shadow_map(ctx, encoder, inp),
                _ => Ok(()),
            };
        }
        if inp.build_caches && variant.light_map == 1 && updated.is_ok() {
            updated = self.update_light_map(ctx, encoder, inp);
        }
        let mut occlusion_changed = false;
        if inp.build_caches && variant.ambient == 1 && updated.is_ok() {
            updated = match inp.tf {
                Some(tf) => self
                    .occlusion
                    .update(
                        ctx,
                        encoder,
                        &LaoInputs {
                            lao: &lighting.lao,
                            tf,
                            geometry: inp.geometry,
                            volume_id: inp.volume_id,
                            table_bake: inp.table_bake,
                            table_step_voxels: crate::transfer_table::table_step_voxels(
                                tf,
                                inp.settings,
                            ),
                            classify_by: inp.settings.mode.classify_by(),
                            raycast_uniforms: inp.raycast_uniforms,
                            raycast_group: inp.raycast_group,
                            uniform_group: &self.uniform_group,
                        },
                        &self.dummy_3d,
                    )
                    .map(|changed| occlusion_changed = changed),
                None => Err(RenderError::Scene(lumivox_scene::SceneError::Settings(
                    "local ambient occlusion needs a transfer function".into(),
                ))),
            };
            self.builds.lao_directions = self.occlusion.directions_computed;
        }
        if inp.build_caches && variant.ambient == 2 && updated.is_ok() {
            updated = match inp.tf {
                Some(tf) => {
                    self.occlusion
                        // The histograms belong to the volume, whichever way it is sampled.
                        .update_dao(ctx, inp.volume_base_id, inp.settings, tf, inp.table_bake)
                }
                None => Err(RenderError::Scene(lumivox_scene::SceneError::Settings(
                    "dynamic ambient occlusion needs a transfer function".into(),
                ))),
            };
            self.builds.dao_environments = self.occlusion.dao_updates;
        }
        if inp.build_caches && variant.global == 1 && updated.is_ok() {
            updated = match inp.tf {
                Some(tf) => self
                    .global
                    .update(
                        ctx,
                        encoder,
                        &GlobalInputs {
                            global: &lighting.global_light,
                            geometry: inp.geometry,
                            volume_id: inp.volume_id,
                            table_bake: inp.table_bake,
                            table_step_voxels: crate::transfer_table::table_step_voxels(
                                tf,
                                inp.settings,
                            ),
                            classify_by: inp.settings.mode.classify_by(),
                            raycast_uniforms: inp.raycast_uniforms,
                            lighting_uniforms: inp.lighting_uniforms,
                            raycast_group: inp.raycast_group,
                            uniform_group: &self.uniform_group,
                        },
                        &self.dummy_3d,
                    )
                    .map(|changed| occlusion_changed |= changed),
                None => Err(RenderError::Scene(lumivox_scene::SceneError::Settings(
                    "global light needs a transfer function".into(),
                ))),
            };
            let b = self.global.builds;
            self.builds.global_segments = b.segments;
            self.builds.global_svr = b.svr;
            self.builds.global_directions = b.directions;
        }
        if updated.is_err() || self.builds != before || occlusion_changed {
            self.group = None;
        }
        updated?;
        if self.group.is_none() {
            self.group = Some(self.make_group(ctx));
        }
        Ok(self.group.clone().expect("made above"))
    }

    fn make_group(&self, ctx: &GpuContext) -> wgpu::BindGroup {
        fn view_of<K>(
            c: &Option<Cached<K, Texture>>,
            fallback: &wgpu::TextureView,
        ) -> wgpu::TextureView {
            c.as_ref()
                .map_or_else(|| fallback.clone(), |c| c.resource.view.clone())
        }
        let gradient_view = view_of(&self.gradients, &self.dummy_3d.view);
        let volume_view = view_of(&self.shadow_volume, &self.dummy_3d.view);
        let pairs_view = view_of(&self.shadow_pairs, &self.dummy_pairs.view);
        let light_map_view = view_of(&self.light_map, &self.dummy_3d.view);
        let map_view = view_of(&self.shadow_map, &self.dummy_map.view);
        let ao_view = self.occlusion.view().unwrap_or(&self.dummy_3d.view).clone();
        let global_view = self.global.view().unwrap_or(&self.dummy_3d.view).clone();
        let (env_view, irradiance_view) = self
            .environment
            .as_ref()
            .map_or((&self.dummy_2d.view, &self.dummy_2d.view), |(e, i, _)| {
                (&e.view, &i.view)
            });
        let (ids_view, environment) = self
            .occlusion
            .dao_resources()
            .unwrap_or((&self.dummy_ids.view, &self.dummy_env.view));
        let dsm = &self
            .deep_shadow_map
            .as_ref()
            .map_or(&self.dummy_dsm, |c| &c.resource)
            .view;
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox lighting"),
            layout: &self.bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniform_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&gradient_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&volume_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&map_view),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(dsm),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&ao_view),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::TextureView(ids_view),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: wgpu::BindingResource::TextureView(environment),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: wgpu::BindingResource::TextureView(&global_view),
                },
                wgpu::BindGroupEntry {
                    binding: 9,
                    resource: wgpu::BindingResource::TextureView(env_view),
                },
                wgpu::BindGroupEntry {
                    binding: 10,
                    resource: wgpu::BindingResource::TextureView(irradiance_view),
                },
                wgpu::BindGroupEntry {
                    binding: 11,
                    resource: wgpu::BindingResource::TextureView(&light_map_view),
                },
                wgpu::BindGroupEntry {
                    binding: 12,
                    resource: wgpu::BindingResource::TextureView(&pairs_view),
                },
            ],
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn dispatch(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        name: &'static str,
        kernel: lumivox_shaders::Kernel,
        constants: &[(&str, f64)],
        groups: (&wgpu::BindGroup, &wgpu::BindGroup),
        threads: [u32; 3],
    ) -> Result<(), RenderError> {
        let uniform_group = self.uniform_group.clone();
        let pipeline = self.pipeline(ctx, name, kernel, constants)?;
        encode_dispatch(
            encoder,
            name,
            pipeline,
            &[groups.0, &uniform_group, groups.1],
            kernel.workgroup_size,
            threads,
        );
        Ok(())
    }

    fn update_gradients(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<(), RenderError> {
        let filter = inp.settings.lighting.gradient;
        if let Some(atlas) = inp.volume_gradients {
            // Precomputed with the blocks: bound as it is (the same texture while
            // a stream fills it).
            let key = (inp.volume_base_id, filter);
            if !self.gradients.as_ref().is_some_and(|c| c.key == key) {
                self.gradients = Some(Cached {
                    key,
                    resource: Texture {
                        _texture: atlas.texture.clone(),
                        view: atlas.view.clone(),
                    },
                });
                self.gradients_borrowed = true;
                self.group = None;
            }
            return Ok(());
        }
        let key = (inp.volume_id, filter);
        if self.gradients.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        self.gradients = None;
        self.gradients_borrowed = false;
        // The value rides in w, and lit samples classify it: f16 keeps 8-bit unorm
        // texels apart (within 1/20 of a step) and f16 texels exactly; 16-bit unorm
        // and f32 texels need f32, filterable only with FLOAT32_FILTERABLE.
        use lumivox_scene::texels::TexelFormat;
        let fits_f16 = matches!(
            inp.volume_format,
            TexelFormat::R8Unorm | TexelFormat::R16Float
        );
        if !fits_f16 && !ctx.texel_caps().float32_filterable {
            return Err(RenderError::UnsupportedVolume(format!(
                "precomputed gradients of {:?} data need the FLOAT32_FILTERABLE feature, \
                 which this GPU lacks; set precomputed_gradients to false \
                 (--precomputed-gradients off)",
                inp.volume_format
            )));
        }
        let wide = !fits_f16;
        let (format, kernel, out_layout) = if wide {
            (
                wgpu::TextureFormat::Rgba32Float,
                lumivox_shaders::GRADIENT_VOLUME_F32,
                &self.gradient_out_f32,
            )
        } else {
            (
                wgpu::TextureFormat::Rgba16Float,
                lumivox_shaders::GRADIENT_VOLUME,
                &self.gradient_out,
            )
        };
        let out = texture(
            ctx,
            "precomputing gradients (8 or 16 bytes per voxel; set precomputed_gradients \
             to false if the GPU has too little memory)",
            inp.volume_dims,
            wgpu::TextureDimension::D3,
            format,
        )?;
        let group = Self::output_group(
            ctx,
            out_layout,
            &[wgpu::BindingResource::TextureView(&out.view)],
        );
        let (name, f) = match (filter, wide) {
            (GradientFilter::Central, false) => ("gradients central", 0.0),
            (GradientFilter::Sobel, false) => ("gradients sobel", 1.0),
            (GradientFilter::Central, true) => ("gradients central f32", 0.0),
            (GradientFilter::Sobel, true) => ("gradients sobel f32", 1.0),
        };
        self.dispatch(
            ctx,
            encoder,
            name,
            kernel,
            &[("FILTER", f)],
            (inp.raycast_group, &group),
            inp.volume_dims,
        )?;
        self.gradients = Some(Cached { key, resource: out });
        self.builds.gradients += 1;
        Ok(())
    }

    fn shadow_key(&self, inp: &CacheInputs<'_>, sweep: bool) -> ShadowKey {
        ShadowKey::new(
            inp.volume_id,
            inp.table_bake,
            sweep,
            false,
            inp.raycast_uniforms,
            inp.lighting_uniforms,
        )
    }

    /// Sweeps the light map if its inputs changed (`shadow_volume_sweep.wgsl` with
    /// `LIGHT_MAP = 1`).
    fn update_light_map(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<(), RenderError> {
        let key = ShadowKey::new(
            inp.volume_id,
            inp.table_bake,
            true,
            true,
            inp.raycast_uniforms,
            inp.lighting_uniforms,
        );
        if self.light_map.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        self.light_map = None;
        let out = texture(
            ctx,
            "creating the light map (8 bytes per shadow voxel; raise \
             shadow_volume_downsample if the GPU has too little memory)",
            inp.lighting_uniforms.shadow_volume_dims,
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::Rgba16Float,
        )?;
        self.sweep(ctx, encoder, inp, &out, true)?;
        self.light_map = Some(Cached { key, resource: out });
        self.builds.light_map += 1;
        Ok(())
    }

    fn update_shadow_volume(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<(), RenderError> {
        let sweep = inp.settings.lighting.sweeps_shadow_volume();
        let key = self.shadow_key(inp, sweep);
        if self.shadow_volume.as_ref().is_some_and(|c| c.key == key) {
            return self.update_shadow_pairs(ctx, encoder, inp);
        }
        self.shadow_volume = None;
        self.shadow_pairs = None;
        let l = inp.lighting_uniforms;
        let dims = l.shadow_volume_dims;
        let out = texture(
            ctx,
            "creating the shadow volume (8 bytes per shadow voxel; raise \
             shadow_volume_downsample if the GPU has too little memory)",
            dims,
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::Rgba16Float,
        )?;
        if sweep {
            self.sweep(ctx, encoder, inp, &out, false)?;
        } else {
            let group = Self::output_group(
                ctx,
                &self.volume_out,
                &[wgpu::BindingResource::TextureView(&out.view)],
            );
            self.dispatch(
                ctx,
                encoder,
                "shadow volume rays",
                lumivox_shaders::SHADOW_VOLUME_RAYS,
                &[],
                (inp.raycast_group, &group),
                dims,
            )?;
        }
        self.shadow_volume = Some(Cached { key, resource: out });
        self.builds.shadow_volume += 1;
        self.update_shadow_pairs(ctx, encoder, inp)
    }

    /// Copies the shadow volume into slice pairs if the ray pass reads them and
    /// they are not those of the current shadow volume (`shadow_volume_pairs.wgsl`).
    fn update_shadow_pairs(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<(), RenderError> {
        let Some(volume) = self.shadow_volume.as_ref().filter(|_| inp.shadow_pairs) else {
            return Ok(());
        };
        if self
            .shadow_pairs
            .as_ref()
            .is_some_and(|c| c.key == volume.key)
        {
            return Ok(());
        }
        let key = volume.key.clone();
        let dims = inp.lighting_uniforms.shadow_volume_dims;
        let pairs = layered_texture(
            ctx,
            "creating the shadow volume's slice pairs (8 bytes per shadow voxel; raise \
             shadow_volume_downsample if the GPU has too little memory)",
            dims,
            wgpu::TextureFormat::Rg32Float,
        )?;
        let group = Self::output_group(
            ctx,
            &self.pairs_out,
            &[
                wgpu::BindingResource::TextureView(&volume.resource.view),
                wgpu::BindingResource::TextureView(&pairs.view),
            ],
        );
        let kernel = lumivox_shaders::SHADOW_VOLUME_PAIRS;
        if self.pairs_pipeline.is_none() {
            self.pairs_pipeline = Some(super::compute_pipeline(
                ctx,
                &self.pairs_layout,
                kernel,
                &[],
            )?);
        }
        encode_dispatch(
            encoder,
            "shadow volume pairs",
            self.pairs_pipeline.as_ref().expect("built above"),
            &[&group],
            kernel.workgroup_size,
            dims,
        );
        self.shadow_pairs = Some(Cached {
            key,
            resource: pairs,
        });
        self.builds.shadow_volume_pairs += 1;
        Ok(())
    }

    /// The slice-by-slice sweep into `out`: the shadow volume, or with
    /// `light_map` the light map (two lights per slice texel).
    fn sweep(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
        out: &Texture,
        light_map: bool,
    ) -> Result<(), RenderError> {
        let l = inp.lighting_uniforms;
        let axis = l.sweep_axis as usize;
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        let dims = l.shadow_volume_dims;
        let slices = dims[axis];
        let directions = if l.lights[0].radiance[3] > 0.0 {
            l.soft_samples
        } else {
            1
        };
        let channels = if light_map { 2 } else { 1 };
        let slice_bytes =
            2 * channels * u64::from(directions) * u64::from(dims[a]) * u64::from(dims[b]) * 16;
        let limits = ctx.device.limits();
        check_limit(
            "the shadow-volume sweep's slices (fewer soft_samples or a larger \
             shadow_volume_downsample)",
            slice_bytes,
            limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size),
        )?;
        let slice_buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox shadow sweep slices"),
            size: slice_bytes,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let mut steps = vec![0u8; (u64::from(slices) * SWEEP_STRIDE) as usize];
        for k in 0..slices {
            let at = (u64::from(k) * SWEEP_STRIDE) as usize;
            steps[at..at + 4].copy_from_slice(&k.to_le_bytes());
        }
        let step_buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox shadow sweep steps"),
            size: steps.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue.write_buffer(&step_buffer, 0, &steps);
        let group = Self::output_group(
            ctx,
            &self.sweep_out,
            &[
                wgpu::BindingResource::TextureView(&out.view),
                slice_buffer.as_entire_binding(),
                wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &step_buffer,
                    offset: 0,
                    size: std::num::NonZeroU64::new(16),
                }),
            ],
        );
        let uniform_group = self.uniform_group.clone();
        let kernel = lumivox_shaders::SHADOW_VOLUME_SWEEP;
        let pipeline = if light_map {
            self.pipeline(ctx, "light map sweep", kernel, &[("LIGHT_MAP", 1.0)])?
        } else {
            self.pipeline(ctx, "shadow volume sweep", kernel, &[])?
        };
        // One pass; each dispatch sees the slice the one before wrote.
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox shadow volume sweep"),
            timestamp_writes: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, inp.raycast_group, &[]);
        pass.set_bind_group(1, &uniform_group, &[]);
        let w = kernel.workgroup_size;
        for k in 0..slices {
            pass.set_bind_group(2, &group, &[(u64::from(k) * SWEEP_STRIDE) as u32]);
            pass.dispatch_workgroups(dims[a].div_ceil(w[0]), dims[b].div_ceil(w[1]), 1);
        }
        Ok(())
    }

    fn check_map_size(ctx: &GpuContext, size: u32) -> Result<(), RenderError> {
        let max = ctx.device.limits().max_texture_dimension_2d;
        if size > max {
            return Err(RenderError::Scene(lumivox_scene::SceneError::Settings(
                format!("shadow_map_size {size} exceeds this GPU's 2D texture limit of {max}"),
            )));
        }
        Ok(())
    }

    fn update_shadow_map(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<(), RenderError> {
        let key = self.shadow_key(inp, false);
        if self.shadow_map.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        self.shadow_map = None;
        let size = inp.lighting_uniforms.map_size;
        Self::check_map_size(ctx, size)?;
        let out = texture(
            ctx,
            "creating the shadow map",
            [size, size, 1],
            wgpu::TextureDimension::D2,
            wgpu::TextureFormat::R32Float,
        )?;
        let group = Self::output_group(
            ctx,
            &self.map_out,
            &[wgpu::BindingResource::TextureView(&out.view)],
        );
        self.dispatch(
            ctx,
            encoder,
            "shadow map",
            lumivox_shaders::SHADOW_MAP,
            &[],
            (inp.raycast_group, &group),
            [size, size, 1],
        )?;
        self.shadow_map = Some(Cached { key, resource: out });
        self.builds.shadow_map += 1;
        Ok(())
    }

    fn update_deep_shadow_map(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &CacheInputs<'_>,
    ) -> Result<(), RenderError> {
        let key = self.shadow_key(inp, false);
        if self.deep_shadow_map.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        self.deep_shadow_map = None;
        let l = inp.lighting_uniforms;
        Self::check_map_size(ctx, l.map_size)?;
        let layers = ctx.device.limits().max_texture_array_layers;
        if l.dsm_keys > layers {
            return Err(RenderError::Scene(lumivox_scene::SceneError::Settings(
                format!(
                    "dsm_keys {} exceeds this GPU's limit of {layers} texture array layers",
                    l.dsm_keys
                ),
            )));
        }
        let out = layered_texture(
            ctx,
            "creating the deep shadow map",
            [l.map_size, l.map_size, l.dsm_keys],
            wgpu::TextureFormat::Rgba32Float,
        )?;
        let group = Self::output_group(
            ctx,
            &self.dsm_out,
            &[wgpu::BindingResource::TextureView(&out.view)],
        );
        self.dispatch(
            ctx,
            encoder,
            "deep shadow map",
            lumivox_shaders::DEEP_SHADOW_MAP,
            &[],
            (inp.raycast_group, &group),
            [l.map_size, l.map_size, 1],
        )?;
        self.deep_shadow_map = Some(Cached { key, resource: out });
        self.builds.deep_shadow_map += 1;
        Ok(())
    }

    /// The caches as built, for tests and tools: (texture or buffer, what it is).
    pub(crate) fn shadow_volume_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow_volume.as_ref().map(|c| &c.resource._texture)
    }

    pub(crate) fn light_map_texture(&self) -> Option<&wgpu::Texture> {
        self.light_map.as_ref().map(|c| &c.resource._texture)
    }

    pub(crate) fn shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow_map.as_ref().map(|c| &c.resource._texture)
    }

    pub(crate) fn deep_shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.deep_shadow_map.as_ref().map(|c| &c.resource._texture)
    }

    pub(crate) fn lao_texture(&self) -> Option<&wgpu::Texture> {
        self.occlusion.texture()
    }

    /// Uploads dynamic ambient occlusion's histograms of a volume.
    pub(crate) fn set_local_histograms(
        &mut self,
        ctx: &GpuContext,
        volume_id: u64,
        histograms: lumivox_scene::LocalHistograms,
    ) -> Result<(), RenderError> {
        self.group = None;
        self.occlusion.set_histograms(ctx, volume_id, histograms)
    }

    /// How long the last DAO environment update took.
    pub(crate) fn dao_update_time(&self) -> Option<std::time::Duration> {
        self.occlusion.dao_update
    }

    /// Forgets caches whose update may have been encoded into a frame that is not
    /// submitted (the next frame rebuilds what it reads).
    pub(crate) fn forget_unsubmitted(&mut self) {
        self.occlusion.forget();
        self.global.forget();
        self.shadow_volume = None;
        self.shadow_pairs = None;
        self.light_map = None;
        self.shadow_map = None;
        self.deep_shadow_map = None;
        self.group = None;
    }

    pub(crate) fn lao_progress(&self) -> Option<LaoProgress> {
        self.occlusion.progress()
    }

    /// Uploads an environment (radiance and irradiance maps as rgba16float).
    pub(crate) fn set_environment(
        &mut self,
        ctx: &GpuContext,
        env: &lumivox_scene::environment::PreparedEnvironment,
    ) -> Result<(), RenderError> {
        let max = ctx.device.limits().max_texture_dimension_2d;
        let r = &env.radiance;
        if r.width.max(r.height) > max {
            return Err(RenderError::ImageTooLarge {
                width: r.width,
                height: r.height,
                max,
            });
        }
        let upload = |map: &lumivox_scene::EnvironmentMap, label| -> Result<Texture, RenderError> {
            let t = ctx.scoped(label, |d| {
                d.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: map.width,
                        height: map.height,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba16Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                })
            })?;
            let texels: Vec<half::f16> = map
                .radiance
                .iter()
                .flat_map(|c| [c[0], c[1], c[2], 1.0].map(half::f16::from_f32))
                .collect();
            ctx.queue.write_texture(
                t.as_image_copy(),
                bytemuck::cast_slice(&texels),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(8 * map.width),
                    rows_per_image: Some(map.height),
                },
                t.size(),
            );
            let view = t.create_view(&Default::default());
            Ok(Texture { _texture: t, view })
        };
        let radiance = upload(
            &env.radiance,
            "creating the environment map (8 bytes per texel)",
        )?;
        let irradiance = upload(&env.irradiance, "creating the irradiance map")?;
        self.environment = Some((radiance, irradiance, env.mean));
        self.group = None;
        Ok(())
    }

    /// The environment's mean radiance, once one is set.
    pub(crate) fn environment_mean(&self) -> Option<[f32; 3]> {
        self.environment.as_ref().map(|(_, _, m)| *m)
    }

    pub(crate) fn global_light_progress(&self) -> Option<LaoProgress> {
        self.global.progress()
    }

    /// The global light's segments, SVR and in-scattering map.
    pub(crate) fn global_light_textures(&self) -> [Option<&wgpu::Texture>; 3] {
        self.global.textures()
    }

    pub(crate) fn gradient_texture(&self) -> Option<&wgpu::Texture> {
        self.gradients.as_ref().map(|c| &c.resource._texture)
    }
}
