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
    /// Global light propagation of the first light (on/off): piecewise-integrated
    /// direct light and in-scattering light the samples, with or without
    /// --shading phong. It replaces the scene's cached shadows (volume, map, deep).
    #[arg(long, value_parser = crate::render::parse_on_off)]
    pub global_light: Option<bool>,
    /// Global light: local segment length L, in voxels of the finest axis.
    #[arg(long)]
    pub global_segment: Option<f32>,
    /// Global light: volume voxels per shadow-volume-representation voxel (1..=16).
    #[arg(long)]
    pub global_svr_downsample: Option<u32>,
    /// Global light: in-scattering directions J (1..=64).
    #[arg(long)]
    pub global_directions: Option<u32>,
    /// Global light: polyhedron of the in-scattering directions.
    #[arg(long)]
    pub global_polyhedron: Option<Polyhedron>,
    /// Global light: samples M per in-scattering direction (1..=64).
    #[arg(long)]
    pub global_samples: Option<u32>,
    /// Global light: in-scattering radius R_Ω, in voxels of the finest axis.
    #[arg(long)]
    pub global_radius: Option<f32>,
    /// Global light: Henyey–Greenstein g of the phase function (−0.9..=0.9).
    #[arg(long)]
    pub global_anisotropy: Option<f32>,
    /// Global light: I_bias, the least light (0..=1).
    #[arg(long)]
    pub global_bias: Option<f32>,
    /// Environment light: radiance scale.
    #[arg(long)]
    pub env_intensity: Option<f32>,
    /// Environment light: specular directions per sample and frame (0..=64).
    #[arg(long)]
    pub env_samples: Option<u32>,
    /// Environment light: specular sampling, lobe (importance) or cone (blend).
    #[arg(long)]
    pub env_sampling: Option<lumivox::environment::SpecularSampling>,
    /// Environment light: the lobe's exponent follows the gradient's confidence.
    #[arg(long, value_parser = crate::render::parse_on_off)]
    pub env_gradient_shininess: Option<bool>,
    /// Global light: segment and in-scattering maps at half resolution (on/off).
    #[arg(long, value_parser = crate::render::parse_on_off)]
    pub global_half: Option<bool>,
    /// Light map (--illumination lightmap): s, the share of light scattered
    /// forwards (0..=1; 0 is the plain shadow volume).
    #[arg(long)]
    pub light_map_scattering: Option<f32>,
    /// Light map: half-angle of the cone the scattered light spreads into, degrees.
    #[arg(long)]
    pub light_map_blur: Option<f32>,
}

fn parse_shading(s: &str) -> Result<Shading, String> {
    match s {
        "none" => Ok(Shading::None),
        "phong" => Ok(Shading::Phong),
        _ => Err(format!("unknown shading {s:?} (none, phong)")),
    }
}

pub fn parse_gradient(s: &str) -> Result<GradientFilter, String> {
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
            ($target:expr; $($field:ident => $member:ident),* $(,)?) => {
                $(if let Some(v) = self.$field { $target.$member = v; })*
            };
        }
        set!(l;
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
            ambient => ambient_occlusion,
        );
        set!(l.lao;
            lao_directions => directions,
            lao_polyhedron => polyhedron,
            lao_samples => samples,
            lao_radius => radius_voxels,
            lao_bias => bias,
            lao_contribution => contribution,
            lao_half => half_resolution,
        );
        set!(l.dao;
            dao_radius => radius_voxels,
            dao_grid_step => grid_step,
            dao_bins => bins,
            dao_clusters => clusters,
            dao_bias => bias,
            dao_bleeding => color_bleeding,
        );
        set!(l.global_light;
            global_light => enabled,
            global_segment => segment_voxels,
            global_svr_downsample => svr_downsample,
            global_directions => directions,
            global_polyhedron => polyhedron,
            global_samples => samples,
            global_radius => radius_voxels,
            global_anisotropy => anisotropy,
            global_bias => bias,
            global_half => half_resolution,
        );
        set!(l.environment;
            env_intensity => intensity,
            env_samples => samples,
            env_sampling => sampling,
            env_gradient_shininess => shininess_from_gradient,
        );
        set!(l.light_map;
            light_map_scattering => scattering,
            light_map_blur => blur_deg,
        );
        // Global light shadows the key light itself: --global-light on replaces a
        // cached shadow mode the scene asked for, unless --shadows names one (then
        // validation says they do not go together, as it does for a scene file
        // that asks for both).
        if self.global_light == Some(true) && self.shadows.is_none() && l.shadows.is_cached() {
            l.shadows = ShadowMode::None;
        }
    }
}
