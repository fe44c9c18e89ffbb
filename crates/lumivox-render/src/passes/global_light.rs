//! Global light propagation's GPU caches (Hernell et al. 2008;
//! `lumivox_scene::global_light` has the algorithm), three rgba16float 3D textures
//! built in order, each only when what it depends on changed:
//!
//! | cache | kernel | rebuilt when |
//! |---|---|---|
//! | local segments T_lp (map voxels) | `global_light_segments.wgsl` | the key light's position or direction, the TF, the value range, the cuts, the volume, the shadow step or colour, L, the resolution |
//! | SVR T_g (coarser) | `global_light_svr.wgsl` | the segments, the SVR's downsampling |
//! | in-scattering I_s (map voxels) | `global_light_scatter.wgsl` | the SVR, J, M, R_Ω, the phase function |
//!
//! Not I_bias, the light's colour or intensity, nor the camera (unless the key
//! light is the headlight): the ray caster applies those. Progressive, the first
//! frame after a change builds the segments, the SVR and one in-scattering
//! direction, and each later frame adds one more, ping-ponging between two maps.

use lumivox_scene::gpu_data::{ClassifyBy, GlobalUniforms, LightingUniforms, RaycastUniforms};
use lumivox_scene::{GlobalLight, VolumeGeometry};

use super::lighting::{Texture, texture};
use super::occlusion::LaoProgress;
use crate::{GpuContext, RenderError};

/// What the local segments were built from.
#[derive(Debug, Clone, PartialEq)]
struct SegmentKey {
    volume: u64,
    table: u64,
    classify_by: ClassifyBy,
    segment_voxels: f32,
    half_resolution: bool,
    bytes: Vec<u8>,
}

#[derive(Debug, Clone, PartialEq)]
struct SvrKey {
    segments: SegmentKey,
    svr_downsample: u32,
}

#[derive(Debug, Clone, PartialEq)]
struct ScatterKey {
    svr: SvrKey,
    table_step_voxels: f32,
    settings: GlobalLight,
}

impl ScatterKey {
    fn new(inp: &GlobalInputs<'_>) -> Self {
        let u = inp.raycast_uniforms;
        let l = inp.lighting_uniforms;
        let mut bytes = super::lighting::medium_bytes(u);
        for part in [
            bytemuck::bytes_of(&u.skip),
            bytemuck::bytes_of(&u.iso_count),
            bytemuck::bytes_of(&u.iso_values),
            bytemuck::bytes_of(&l.lights[0].vector),
            bytemuck::bytes_of(&l.shadow_step_voxels),
            bytemuck::bytes_of(&l.colored_shadows),
            bytemuck::bytes_of(&l.shadow_skip),
        ] {
            bytes.extend_from_slice(part);
        }
        let g = inp.global;
        Self {
            svr: SvrKey {
                segments: SegmentKey {
                    volume: inp.volume_id,
                    table: inp.table_bake,
                    classify_by: inp.classify_by,
                    segment_voxels: g.segment_voxels,
                    half_resolution: g.half_resolution,
                    bytes,
                },
                svr_downsample: g.svr_downsample,
            },
            table_step_voxels: inp.table_step_voxels,
            // Only what the in-scattering reads; the rest is in the keys above or
            // applied by the ray caster.
            settings: GlobalLight {
                enabled: true,
                bias: 0.0,
                progressive: false,
                segment_voxels: 0.0,
                svr_downsample: 0,
                half_resolution: false,
                ..*g
            },
        }
    }
}

#[derive(Debug)]
struct Cached<K> {
    key: K,
    texture: Texture,
}

#[derive(Debug)]
struct ScatterMap {
    key: ScatterKey,
    maps: Vec<Texture>,
    current: usize,
    progress: LaoProgress,
}

/// One frame's inputs to the global light.
pub(crate) struct GlobalInputs<'a> {
    pub global: &'a GlobalLight,
    pub geometry: &'a VolumeGeometry,
    pub volume_id: u64,
    pub table_bake: u64,
    pub table_step_voxels: f32,
    pub classify_by: ClassifyBy,
    pub raycast_uniforms: &'a RaycastUniforms,
    pub lighting_uniforms: &'a LightingUniforms,
    pub raycast_group: &'a wgpu::BindGroup,
    pub uniform_group: &'a wgpu::BindGroup,
}

/// How many times each global-light cache was built.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct GlobalBuilds {
    pub segments: u64,
    pub svr: u64,
    pub directions: u64,
}

#[derive(Debug)]
pub(crate) struct GlobalLightPass {
    out_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pub(crate) pipelines: super::Pipelines<&'static str>,
    uniforms: wgpu::Buffer,
    segments: Option<Cached<SegmentKey>>,
    svr: Option<Cached<SvrKey>>,
    scatter: Option<ScatterMap>,
    pub(crate) builds: GlobalBuilds,
}

const MAP_MEMORY: &str = "creating a global-light map (8 bytes per map voxel: the segments, \
     and the in-scattering once or twice when progressive; set global_light.half_resolution \
     if the GPU has too little memory)";

impl GlobalLightPass {
    pub fn new(
        ctx: &GpuContext,
        raycast_layout: &wgpu::BindGroupLayout,
        uniform_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let device = &ctx.device;
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let sampled = wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D3,
            multisampled: false,
        };
        let out_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox global light out"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba16Float,
                        view_dimension: wgpu::TextureViewDimension::D3,
                    },
                ),
                entry(1, sampled),
                entry(2, sampled),
                entry(3, sampled),
                entry(
                    4,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lumivox global light"),
            bind_group_layouts: &[
                Some(raycast_layout),
                Some(uniform_layout),
                Some(&out_layout),
            ],
            immediate_size: 0,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox global light uniforms"),
            size: std::mem::size_of::<GlobalUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            out_layout,
            layout,
            pipelines: Default::default(),
            uniforms,
            segments: None,
            svr: None,
            scatter: None,
            builds: GlobalBuilds::default(),
        }
    }

    /// Drops the caches (their last update was encoded but never submitted).
    pub fn forget(&mut self) {
        self.segments = None;
        self.svr = None;
        self.scatter = None;
    }

    pub fn progress(&self) -> Option<LaoProgress> {
        self.scatter.as_ref().map(|m| m.progress)
    }

    /// The in-scattering map the ray caster reads.
    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.scatter.as_ref().map(|m| &m.maps[m.current].view)
    }

    /// The segments, the SVR and the in-scattering map.
    pub fn textures(&self) -> [Option<&wgpu::Texture>; 3] {
        [
            self.segments.as_ref().map(|c| &c.texture._texture),
            self.svr.as_ref().map(|c| &c.texture._texture),
            self.scatter.as_ref().map(|m| &m.maps[m.current]._texture),
        ]
    }

    #[allow(clippy::too_many_arguments)]
    fn dispatch(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &GlobalInputs<'_>,
        kernel: lumivox_shaders::Kernel,
        views: [&wgpu::TextureView; 4],
        threads: [u32; 3],
    ) -> Result<(), RenderError> {
        self.pipelines
            .get(ctx, &self.layout, kernel, kernel.file, &[])?;
        let mut entries: Vec<wgpu::BindGroupEntry> = views
            .iter()
            .enumerate()
            .map(|(i, v)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: wgpu::BindingResource::TextureView(v),
            })
            .collect();
        entries.push(wgpu::BindGroupEntry {
            binding: 4,
            resource: self.uniforms.as_entire_binding(),
        });
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox global light out"),
            layout: &self.out_layout,
            entries: &entries,
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(kernel.entry_point),
            timestamp_writes: None,
        });
        pass.set_pipeline(self.pipelines.built(&kernel.file));
        pass.set_bind_group(0, inp.raycast_group, &[]);
        pass.set_bind_group(1, inp.uniform_group, &[]);
        pass.set_bind_group(2, &group, &[]);
        let w = kernel.workgroup_size;
        pass.dispatch_workgroups(
            threads[0].div_ceil(w[0]),
            threads[1].div_ceil(w[1]),
            threads[2].div_ceil(w[2]),
        );
        Ok(())
    }

    /// Brings the caches up to date for this frame: rebuilds the segments and the
    /// SVR if what they depend on changed, starts the in-scattering again if it or
    /// they changed, then adds the next direction (progressive) or all of them.
    /// Returns whether the map the ray caster reads changed.
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &GlobalInputs<'_>,
        dummy: &Texture,
    ) -> Result<bool, RenderError> {
        let key = ScatterKey::new(inp);
        let g = inp.global;
        let total = g.directions;
        let map_dims = g.map_dims(inp.geometry.dims);
        let svr_dims = g.svr_dims(inp.geometry.dims);
        let map_count = if g.progressive && total > 1 { 2 } else { 1 };
        let segments_current = self
            .segments
            .as_ref()
            .is_some_and(|c| c.key == key.svr.segments);
        let svr_current = segments_current && self.svr.as_ref().is_some_and(|c| c.key == key.svr);
        let reusable = svr_current
            && self
                .scatter
                .as_ref()
                .is_some_and(|m| m.key == key && m.maps.len() >= map_count);
        let first = match &self.scatter {
            Some(m) if reusable => m.progress.done,
            _ => 0,
        };
        if first >= total {
            return Ok(false);
        }
        let count = if g.progressive { 1 } else { total - first };
        let u = GlobalUniforms::new(g, inp.geometry, inp.table_step_voxels, first, count);
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));

        if !segments_current {
            self.segments = None;
            let out = texture(
                ctx,
                MAP_MEMORY,
                map_dims,
                wgpu::TextureDimension::D3,
                wgpu::TextureFormat::Rgba16Float,
            )?;
            let d = &dummy.view;
            self.dispatch(
                ctx,
                encoder,
                inp,
                lumivox_shaders::GLOBAL_LIGHT_SEGMENTS,
                [&out.view, d, d, d],
                map_dims,
            )?;
            self.segments = Some(Cached {
                key: key.svr.segments.clone(),
                texture: out,
            });
            self.builds.segments += 1;
        }
        if !svr_current {
            self.svr = None;
            let out = texture(
                ctx,
                "creating the global light's shadow volume representation (8 bytes per \
                 SVR voxel; raise global_light.svr_downsample)",
                svr_dims,
                wgpu::TextureDimension::D3,
                wgpu::TextureFormat::Rgba16Float,
            )?;
            let segments = self
                .segments
                .as_ref()
                .expect("built above")
                .texture
                .view
                .clone();
            let d = &dummy.view;
            self.dispatch(
                ctx,
                encoder,
                inp,
                lumivox_shaders::GLOBAL_LIGHT_SVR,
                [&out.view, &segments, d, d],
                svr_dims,
            )?;
            self.svr = Some(Cached {
                key: key.svr.clone(),
                texture: out,
            });
            self.builds.svr += 1;
        }
        if !reusable {
            self.scatter = None;
            let mut maps = Vec::new();
            for _ in 0..map_count {
                maps.push(texture(
                    ctx,
                    MAP_MEMORY,
                    map_dims,
                    wgpu::TextureDimension::D3,
                    wgpu::TextureFormat::Rgba16Float,
                )?);
            }
            self.scatter = Some(ScatterMap {
                key,
                maps,
                current: 0,
                progress: LaoProgress { done: 0, total },
            });
        }
        let map = self.scatter.as_ref().expect("made above");
        let (out, previous) = if first == 0 {
            (map.current, None)
        } else {
            (1 - map.current, Some(map.current))
        };
        let segments = self
            .segments
            .as_ref()
            .expect("built above")
            .texture
            .view
            .clone();
        let svr = self.svr.as_ref().expect("built above").texture.view.clone();
        let previous_view = previous.map_or(dummy.view.clone(), |i| map.maps[i].view.clone());
        let out_view = map.maps[out].view.clone();
        self.dispatch(
            ctx,
            encoder,
            inp,
            lumivox_shaders::GLOBAL_LIGHT_SCATTER,
            [&out_view, &segments, &svr, &previous_view],
            map_dims,
        )?;
        let map = self.scatter.as_mut().expect("made above");
        map.current = out;
        map.progress.done = first + count;
        self.builds.directions += u64::from(count);
        Ok(true)
    }
}
