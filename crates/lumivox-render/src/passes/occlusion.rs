//! Ambient occlusion's GPU data.
//!
//! **Dynamic ambient occlusion** (Ropinski et al. 2008): the clustered local
//! histograms (`lumivox_scene::LocalHistograms`, computed once per volume on the
//! CPU) as an r32uint 3D texture of cluster ids and a storage buffer of one
//! environment per cluster, which a TF change recomputes on the CPU from the
//! cluster histograms alone and uploads (C × 16 bytes).
//!
//! **Local ambient occlusion**: the map (`shaders/lao_map.wgsl`; Hernell et al. 2007):
//! an rgba16float 3D texture at the volume's or half its resolution, rgb the light
//! emitted by the TF's emission channel, a the occlusion light of K directions.
//!
//! It is rebuilt when the volume, the TF (or its emission), the value range, the
//! cuts, the brick classification or the LAO settings change. With skipping on,
//! voxels that no visible sample reads (their brick two or more bricks from any
//! visible one) are not computed. Built all at once, one dispatch adds every
//! direction; progressive, each frame adds one, ping-ponging between two maps
//! (a read_write 3D storage texture would need an adapter-specific feature), until
//! all K are in.

use lumivox_scene::gpu_data::{ClassifyBy, LaoUniforms, RaycastUniforms};
use lumivox_scene::{
    LocalHistograms, LocalOcclusion, RenderSettings, TransferFunction, VolumeGeometry,
};

use super::lighting::{Texture, texture};
use crate::{GpuContext, RenderError};

/// How far a progressive LAO map has come.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaoProgress {
    /// Directions in the map.
    pub done: u32,
    /// K.
    pub total: u32,
}

impl LaoProgress {
    pub fn complete(&self) -> bool {
        self.done >= self.total
    }
}

/// What the map was built from (not I_bias, which the ray caster applies, nor
/// `progressive`, which only schedules the work).
#[derive(Debug, Clone, PartialEq)]
struct LaoKey {
    volume: u64,
    table: u64,
    table_step_voxels: f32,
    /// Skipped voxels follow the mode's brick classification.
    classify_by: ClassifyBy,
    lao: LocalOcclusion,
    emission: Vec<[f32; 2]>,
    bytes: Vec<u8>,
}

impl LaoKey {
    fn new(inp: &LaoInputs<'_>) -> Self {
        let u = inp.raycast_uniforms;
        let mut bytes = super::lighting::medium_bytes(u);
        // Skipped voxels also follow the brick classification.
        for part in [
            bytemuck::bytes_of(&u.skip),
            bytemuck::bytes_of(&u.iso_count),
            bytemuck::bytes_of(&u.iso_values),
        ] {
            bytes.extend_from_slice(part);
        }
        Self {
            volume: inp.volume_id,
            table: inp.table_bake,
            table_step_voxels: inp.table_step_voxels,
            classify_by: inp.classify_by,
            lao: LocalOcclusion {
                bias: 0.0,
                progressive: false,
                ..*inp.lao
            },
            emission: inp.tf.emission.clone(),
            bytes,
        }
    }
}

#[derive(Debug)]
struct LaoMap {
    key: LaoKey,
    /// The map the ray caster reads, and (progressive) the one the next direction
    /// is blended into.
    maps: Vec<Texture>,
    current: usize,
    progress: LaoProgress,
}

/// One frame's inputs to the LAO map.
pub(crate) struct LaoInputs<'a> {
    pub lao: &'a LocalOcclusion,
    pub tf: &'a TransferFunction,
    pub geometry: &'a VolumeGeometry,
    pub volume_id: u64,
    pub table_bake: u64,
    pub table_step_voxels: f32,
    pub classify_by: ClassifyBy,
    pub raycast_uniforms: &'a RaycastUniforms,
    pub raycast_group: &'a wgpu::BindGroup,
    pub uniform_group: &'a wgpu::BindGroup,
}

/// Dynamic ambient occlusion's histograms on the GPU.
#[derive(Debug)]
struct DaoData {
    volume: u64,
    histograms: LocalHistograms,
    _ids: wgpu::Texture,
    ids_view: wgpu::TextureView,
    /// One rgba32float texel per cluster.
    environment: wgpu::Texture,
    environment_view: wgpu::TextureView,
    /// The TF table bake the environments were computed for.
    environment_of: Option<u64>,
}

#[derive(Debug)]
pub(crate) struct OcclusionPass {
    dao: Option<DaoData>,
    /// How long the last environment update took (CPU computation and upload).
    pub(crate) dao_update: Option<std::time::Duration>,
    /// Environment updates, over all histograms.
    pub(crate) dao_updates: u64,
    out_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pub(crate) pipeline: super::Pipelines<()>,
    uniforms: wgpu::Buffer,
    map: Option<LaoMap>,
    /// Directions computed, over all maps: to check reuse and to time them.
    pub(crate) directions_computed: u64,
}

impl OcclusionPass {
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
        let out_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lumivox lao out"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba16Float,
                        view_dimension: wgpu::TextureViewDimension::D3,
                    },
                ),
                entry(
                    1,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D3,
                        multisampled: false,
                    },
                ),
                entry(
                    2,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lumivox lao"),
            bind_group_layouts: &[
                Some(raycast_layout),
                Some(uniform_layout),
                Some(&out_layout),
            ],
            immediate_size: 0,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox lao uniforms"),
            size: std::mem::size_of::<LaoUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            dao: None,
            dao_update: None,
            dao_updates: 0,
            out_layout,
            layout,
            pipeline: Default::default(),
            uniforms,
            map: None,
            directions_computed: 0,
        }
    }

    /// Uploads the clustered local histograms of the volume `volume_id`.
    pub fn set_histograms(
        &mut self,
        ctx: &GpuContext,
        volume_id: u64,
        histograms: LocalHistograms,
    ) -> Result<(), RenderError> {
        let limits = ctx.device.limits();
        let [x, y, z] = histograms.grid_dims;
        let max = limits.max_texture_dimension_3d;
        if x.max(y).max(z) > max {
            return Err(RenderError::Unsupported(format!(
                "the DAO histogram grid of {x} × {y} × {z} points exceeds this GPU's 3D \
                 texture limit of {max}: raise dao.grid_step"
            )));
        }
        let bins = histograms.bin_edges.len().saturating_sub(1);
        let clusters = histograms.clusters.len().checked_div(bins).unwrap_or(0);
        let consistent = bins > 0
            && clusters > 0
            && histograms.clusters.len() == clusters * bins
            && histograms.cluster_of.len() == (x as usize) * (y as usize) * (z as usize)
            && histograms
                .cluster_of
                .iter()
                .all(|&c| (c as usize) < clusters);
        if !consistent {
            return Err(RenderError::UnsupportedVolume(
                "local histograms whose bins, clusters and cluster ids do not agree \
                 (make them with LocalHistograms::compute)"
                    .into(),
            ));
        }
        let max_1d = limits.max_texture_dimension_1d;
        if clusters > max_1d as usize {
            return Err(RenderError::Unsupported(format!(
                "{clusters} DAO clusters exceed this GPU's 1D texture limit of {max_1d}: \
                 lower dao.clusters"
            )));
        }
        let ids = ctx.scoped(
            "creating the DAO cluster ids (4 bytes per histogram point)",
            |d| {
                d.create_texture(&wgpu::TextureDescriptor {
                    label: Some("lumivox dao clusters"),
                    size: wgpu::Extent3d {
                        width: x,
                        height: y,
                        depth_or_array_layers: z,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D3,
                    format: wgpu::TextureFormat::R32Uint,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                })
            },
        )?;
        ctx.queue.write_texture(
            ids.as_image_copy(),
            bytemuck::cast_slice(&histograms.cluster_of),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * x),
                rows_per_image: Some(y),
            },
            ids.size(),
        );
        let environment = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("lumivox dao environment"),
            size: wgpu::Extent3d {
                width: clusters as u32,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D1,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let environment_view = environment.create_view(&Default::default());
        let ids_view = ids.create_view(&Default::default());
        self.dao = Some(DaoData {
            volume: volume_id,
            histograms,
            _ids: ids,
            ids_view,
            environment,
            environment_view,
            environment_of: None,
        });
        Ok(())
    }

    /// Brings the clusters' environments up to date with the frame's TF: on a TF
    /// change, `LocalHistograms::environment` (no pass over the volume) and an
    /// upload.
    pub fn update_dao(
        &mut self,
        ctx: &GpuContext,
        volume_id: u64,
        settings: &RenderSettings,
        tf: &TransferFunction,
        table_bake: u64,
    ) -> Result<(), RenderError> {
        let dao = &settings.lighting.dao;
        let Some(data) = self
            .dao
            .as_mut()
            .filter(|d| d.volume == volume_id && d.histograms.matches(dao, settings.value_range()))
        else {
            return Err(RenderError::Scene(lumivox_scene::SceneError::Settings(
                "dynamic ambient occlusion needs the volume's local histograms for these \
                 dao settings and value range: compute them with \
                 lumivox::LocalHistograms::compute and pass them to \
                 Renderer::set_local_histograms"
                    .into(),
            )));
        };
        if data.environment_of == Some(table_bake) {
            return Ok(());
        }
        let started = std::time::Instant::now();
        let environment = data.histograms.environment(tf);
        ctx.queue.write_texture(
            data.environment.as_image_copy(),
            bytemuck::cast_slice(&environment),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: None,
                rows_per_image: None,
            },
            data.environment.size(),
        );
        data.environment_of = Some(table_bake);
        self.dao_update = Some(started.elapsed());
        self.dao_updates += 1;
        Ok(())
    }

    /// The cluster ids and the environments, once histograms are set.
    pub fn dao_resources(&self) -> Option<(&wgpu::TextureView, &wgpu::TextureView)> {
        self.dao
            .as_ref()
            .map(|d| (&d.ids_view, &d.environment_view))
    }

    /// Drops the map (its last update was encoded but never submitted).
    pub fn forget(&mut self) {
        self.map = None;
    }

    pub fn progress(&self) -> Option<LaoProgress> {
        self.map.as_ref().map(|m| m.progress)
    }

    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.map.as_ref().map(|m| &m.maps[m.current].view)
    }

    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.map.as_ref().map(|m| &m.maps[m.current]._texture)
    }

    /// Brings the map up to date for this frame: starts it again if what it depends
    /// on changed, then adds the next direction (progressive) or all of them.
    /// Returns whether the map the ray caster reads changed.
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        inp: &LaoInputs<'_>,
        dummy: &Texture,
    ) -> Result<bool, RenderError> {
        let key = LaoKey::new(inp);
        let total = inp.lao.directions;
        let map_count = if inp.lao.progressive && total > 1 {
            2
        } else {
            1
        };
        let reusable = self
            .map
            .as_ref()
            .is_some_and(|m| m.key == key && m.maps.len() >= map_count);
        if !reusable {
            self.map = None;
            let dims = inp.lao.map_dims(inp.geometry.dims);
            let mut maps = Vec::new();
            for _ in 0..map_count {
                maps.push(texture(
                    ctx,
                    "creating the LAO map (8 bytes per map voxel, twice when progressive; \
                     set lao.half_resolution if the GPU has too little memory)",
                    dims,
                    wgpu::TextureDimension::D3,
                    wgpu::TextureFormat::Rgba16Float,
                )?);
            }
            self.map = Some(LaoMap {
                key,
                maps,
                current: 0,
                progress: LaoProgress { done: 0, total },
            });
        }
        let map = self.map.as_mut().expect("made above");
        if map.progress.complete() {
            return Ok(!reusable);
        }
        let first = map.progress.done;
        let count = if inp.lao.progressive {
            1
        } else {
            total - first
        };
        let u = LaoUniforms::new(
            inp.lao,
            inp.tf,
            inp.geometry,
            inp.table_step_voxels,
            first,
            count,
        );
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
        let (out, previous) = if first == 0 {
            (map.current, None)
        } else {
            (1 - map.current, Some(map.current))
        };
        let previous_view = previous.map_or(&dummy.view, |i| &map.maps[i].view);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lumivox lao out"),
            layout: &self.out_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&map.maps[out].view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(previous_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: self.uniforms.as_entire_binding(),
                },
            ],
        });
        self.pipeline
            .get(ctx, &self.layout, lumivox_shaders::LAO_MAP, (), &[])?;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox lao map"),
            timestamp_writes: None,
        });
        pass.set_pipeline(self.pipeline.built(&()));
        pass.set_bind_group(0, inp.raycast_group, &[]);
        pass.set_bind_group(1, inp.uniform_group, &[]);
        pass.set_bind_group(2, &group, &[]);
        let w = lumivox_shaders::LAO_MAP.workgroup_size;
        let dims = u.map_dims;
        pass.dispatch_workgroups(
            dims[0].div_ceil(w[0]),
            dims[1].div_ceil(w[1]),
            dims[2].div_ceil(w[2]),
        );
        drop(pass);
        map.current = out;
        map.progress.done = first + count;
        self.directions_computed += u64::from(count);
        Ok(true)
    }
}
