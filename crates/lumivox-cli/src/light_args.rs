//! The lighting flags shared by `render` and `bench`: they override the scene's
//! `settings.lighting`.

use lumivox::{
    AmbientOcclusion, GradientFilter, Light, LightContribution, Lighting, Polyhedron, Shading,
    ShadowMode, ShadowVolumeBuild,
};

#[derive(Debug, Clone, Default, clap::Args)]
pub struct LightArgs {
    /// Local illumination: none (emission–absorption) or phong (Blinn–Phong with the
    /// lights). --shadows turns phong on.
    #[arg(long, value_parser = parse_shading)]
    pub shading: Option<Shading>,
    /// none, rays, rays-opaque, volume (3D texture cache), map (shadow map) or deep
    /// (deep shadow map).
    #[arg(long)]
    pub shadows: Option<ShadowMode>,
    /// A light: dir:X,Y,Z[:R,G,B[:INTENSITY[:ANGLE_DEG]]],
    /// point:X,Y,Z[:R,G,B[:INTENSITY[:RADIUS]]] (world mm) or
    /// headlight[:R,G,B[:INTENSITY]]. Repeat for up to 4; the first casts the cached
    /// shadows.
    #[arg(long = "light", value_parser = Light::parse, allow_hyphen_values = true)]
    pub lights: Vec<Light>,
    /// Gradient filter: central or sobel.
    #[arg(long, value_parser = parse_gradient)]
    pub gradient: Option<GradientFilter>,
    /// Gradients from a volume computed once (on, the default) or per sample (off).
    #[arg(long, value_parser = crate::render::parse_on_off)]
    pub precomputed_gradients: Option<bool>,
    /// Light back faces as front faces (on by default).
    #[arg(long, value_parser = crate::render::parse_on_off)]
    pub two_sided: Option<bool>,
    /// Light samples per shadow query for lights with a size (soft shadows).
    #[arg(long)]
    pub soft_samples: Option<u32>,
    /// 0 grey shadows … 1 light takes the colour of what it passes through.
    #[arg(long)]
    pub colored_shadows: Option<f32>,
    /// Step of shadow rays and cache construction, in voxels.
    #[arg(long)]
    pub shadow_step: Option<f32>,
    /// Shadow-volume voxels are this many voxels on a side: 1, 2 or 4.
    #[arg(long)]
    pub shadow_volume_downsample: Option<u32>,
    /// How the shadow volume is built: auto, sweep or rays.
    #[arg(long, value_parser = parse_build)]
    pub shadow_volume_build: Option<ShadowVolumeBuild>,
    /// Texels on a side of the (deep) shadow map.
    #[arg(long)]
    pub shadow_map_size: Option<u32>,
    /// Percentage-closer filtering radius in texels.
    #[arg(long)]
    pub pcf_radius: Option<u32>,
    /// Keys per deep-shadow-map texel (2..=16).
    #[arg(long)]
    pub dsm_keys: Option<u32>,
    /// Largest error of the deep shadow map's transmittance.
    #[arg(long)]
    pub dsm_epsilon: Option<f32>,
    /// Ambient light: none (constant), lao (local ambient occlusion) or dao (dynamic
    /// ambient occlusion from local histograms). Without --shading phong, the
    /// occlusion alone lights the samples.
    #[arg(long)]
    pub ambient: Option<AmbientOcclusion>,
    /// LAO directions K (1..=64).
    #[arg(long)]
    pub lao_directions: Option<u32>,
    /// Polyhedron whose subdivided faces give the LAO directions: tetrahedron,
    /// octahedron or icosahedron.
    #[arg(long)]
    pub lao_polyhedron: Option<Polyhedron>,
    /// LAO samples M per direction (1..=64).
    #[arg(long)]
    pub lao_samples: Option<u32>,
    /// LAO sphere radius R_Ω, in voxels of the finest axis.
    #[arg(long)]
    pub lao_radius: Option<f32>,
    /// I_bias, the least ambient light (0..=1).
    #[arg(long)]
    pub lao_bias: Option<f32>,
    /// Where light enters an LAO direction: samples (each sample point) or boundary.
    #[arg(long)]
    pub lao_contribution: Option<LightContribution>,
    /// The LAO map at half resolution (on/off).
    #[arg(long, value_parser = crate::render::parse_on_off)]
    pub lao_half: Option<bool>,
    /// DAO sphere radius r, in voxels of the finest axis.
    #[arg(long)]
    pub dao_radius: Option<f32>,
    /// DAO: voxels between histogram points.
    #[arg(long)]
    pub dao_grid_step: Option<u32>,
    /// DAO packed histogram bins j (2..=32).
    #[arg(long)]
    pub dao_bins: Option<u32>,
    /// DAO histogram clusters (1..=4096).
    #[arg(long)]
    pub dao_clusters: Option<u32>,
    /// DAO I_bias (0..=1).
    #[arg(long)]
    pub dao_bias: Option<f32>,
    /// DAO colour bleeding: the share of the environment's colour added (0..=1).
    #[arg(long)]
    pub dao_bleeding: Option<f32>,
}

fn parse_shading(s: &str) -> Result<Shading, String> {
    match s {
        "none" => Ok(Shading::None),
        "phong" => Ok(Shading::Phong),
        _ => Err(format!("unknown shading {s:?} (none, phong)")),
    }
}

fn parse_gradient(s: &str) -> Result<GradientFilter, String> {
    match s {
        "central" => Ok(GradientFilter::Central),
        "sobel" => Ok(GradientFilter::Sobel),
        _ => Err(format!("unknown gradient filter {s:?} (central, sobel)")),
    }
}

fn parse_build(s: &str) -> Result<ShadowVolumeBuild, String> {
    match s {
        "auto" => Ok(ShadowVolumeBuild::Auto),
        "sweep" => Ok(ShadowVolumeBuild::Sweep),
        "rays" => Ok(ShadowVolumeBuild::Rays),
        _ => Err(format!(
            "unknown shadow-volume build {s:?} (auto, sweep, rays)"
        )),
    }
}

impl LightArgs {
    pub fn apply(&self, l: &mut Lighting) {
        if let Some(shadows) = self.shadows {
            l.shadows = shadows;
            if shadows != ShadowMode::None {
                l.shading = Shading::Phong;
            }
        }
        if let Some(shading) = self.shading {
            l.shading = shading;
        }
        if !self.lights.is_empty() {
            l.lights = self.lights.clone();
        }
        if let Some(g) = self.gradient {
            l.gradient = g;
        }
        macro_rules! set {
            ($($field:ident => $target:ident),*) => {
                $(if let Some(v) = self.$field { l.$target = v; })*
            };
        }
        set!(
            precomputed_gradients => precomputed_gradients,
            two_sided => two_sided,
            soft_samples => soft_samples,
            colored_shadows => colored_shadows,
            shadow_step => shadow_step_voxels,
            shadow_volume_downsample => shadow_volume_downsample,
            shadow_volume_build => shadow_volume_build,
            shadow_map_size => shadow_map_size,
            pcf_radius => pcf_radius,
            dsm_keys => dsm_keys,
            dsm_epsilon => dsm_epsilon,
            ambient => ambient_occlusion
        );
        let lao = &mut l.lao;
        if let Some(v) = self.lao_directions {
            lao.directions = v;
        }
        if let Some(v) = self.lao_polyhedron {
            lao.polyhedron = v;
        }
        if let Some(v) = self.lao_samples {
            lao.samples = v;
        }
        if let Some(v) = self.lao_radius {
            lao.radius_voxels = v;
        }
        if let Some(v) = self.lao_bias {
            lao.bias = v;
        }
        if let Some(v) = self.lao_contribution {
            lao.contribution = v;
        }
        if let Some(v) = self.lao_half {
            lao.half_resolution = v;
        }
        let dao = &mut l.dao;
        if let Some(v) = self.dao_radius {
            dao.radius_voxels = v;
        }
        if let Some(v) = self.dao_grid_step {
            dao.grid_step = v;
        }
        if let Some(v) = self.dao_bins {
            dao.bins = v;
        }
        if let Some(v) = self.dao_clusters {
            dao.clusters = v;
        }
        if let Some(v) = self.dao_bias {
            dao.bias = v;
        }
        if let Some(v) = self.dao_bleeding {
            dao.color_bleeding = v;
        }
    }
}
