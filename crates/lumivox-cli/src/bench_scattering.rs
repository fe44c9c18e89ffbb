//! `lumivox bench --suite scattering`: the path tracer, the light map and
//! Monte-Carlo iso ray casting on a CT (the shadows suite's dataset), one JSON object
//! per measurement:
//! - `pathtrace_frame`: one path per pixel (one sample per pixel) with single and
//!   multiple scattering, with and without the environment: milliseconds, samples
//!   per pixel per second and paths per second, beside an unshaded DVR frame of the
//!   same view, interleaved;
//! - `pathtrace_convergence`: refining until the estimated relative noise falls
//!   below 5 % (at most 64 samples per pixel): samples, seconds and the estimate;
//! - `light_map`: the light map's build (a frame after the light moved minus a
//!   frame with it unchanged) and a frame with it, beside the shadow volume's;
//! - `mc_iso`: Monte-Carlo iso frames with S = 1, 8 and 64 secondary rays (the
//!   tutorial's budgets are 64 × 1, 8 × 8 and 1 × 64 of them);
//! - `error_table`: the mean CIE ΔE*ab of each approximation (shadow volume, deep
//!   shadow map, LAO, global light, light map, single scattering) against the path
//!   tracer with multiple scattering on the same scene (a key light and a uniform
//!   environment whose radiance is the ambient term), at half the image size, over
//!   all pixels and over those that show the volume in either image.

use std::time::Instant;

use anyhow::Result;
use lumivox::environment::{EnvironmentLight, EnvironmentMap, PreparedEnvironment};
use lumivox::path_tracing::{Illumination, PathTracing};
use lumivox::{
    AmbientOcclusion, GlobalLight, IsoSurface, Light, Lighting, RenderMode, RenderSettings,
    RenderTarget, Shading, ShadowMode,
};
use serde_json::json;

use crate::bench::{BenchArgs, median, ms};
use crate::bench_occlusion::Bench;

/// The key light, travelling down and into the view.
const KEY: [f32; 3] = [1.0, 0.5, -1.0];
const AMBIENT: f32 = 0.2;
/// Samples per pixel of the error table's reference.
const REFERENCE_SPP: u32 = 256;

fn base(step: f32) -> RenderSettings {
    RenderSettings {
        step_len_voxels: step,
        jitter: false,
        lighting: Lighting {
            lights: vec![Light::directional(KEY)],
            ambient: AMBIENT,
            diffuse: 1.0,
            specular: 0.0,
            ..Lighting::default()
        },
        ..Default::default()
    }
}

fn path_traced(step: f32, max_bounces: u32, environment: bool) -> RenderSettings {
    let mut s = base(step);
    s.jitter = true;
    s.illumination = Illumination::Pathtrace;
    s.path_tracing = PathTracing {
        max_bounces,
        ..PathTracing::default()
    };
    s.lighting.environment = EnvironmentLight {
        enabled: environment,
        intensity: 1.0,
        ..EnvironmentLight::default()
    };
    s
}

/// Renders `frames` frames of `settings` into `target` (one, then refinements);
/// seconds.
fn accumulate(
    b: &mut Bench<'_>,
    target: &mut RenderTarget,
    settings: &RenderSettings,
    frames: u32,
) -> Result<f64> {
    let t = Instant::now();
    b.renderer
        .render(&b.ctx, &b.volume, b.tf, &b.camera, settings, target)?;
    for _ in 1..frames {
        b.renderer
            .refine(&b.ctx, &b.volume, b.tf, &b.camera, settings, target)?;
    }
    b.ctx.wait_idle()?;
    Ok(t.elapsed().as_secs_f64())
}

pub fn scattering(args: &BenchArgs) -> Result<()> {
    let (name, volume, tf) = crate::bench_light::ct_dataset(args)?;
    let mut b = Bench::new(args, &volume, &tf)?;
    let print = b.printer("scattering", &name, &volume, args);
    // The environment: a uniform radiance equal to the ambient term.
    let env = PreparedEnvironment::new(&EnvironmentMap::uniform([AMBIENT; 3]));
    b.renderer.set_environment(&b.ctx, &env)?;
    let paths = f64::from(args.size) * f64::from(args.size);

    for (max_bounces, environment) in [(1, false), (64, false), (64, true)] {
        let pt = path_traced(args.step, max_bounces, environment);
        let dvr = base(args.step);
        b.frame(&pt)?;
        b.frame(&dvr)?;
        let (mut t_pt, mut t_dvr) = (Vec::new(), Vec::new());
        for _ in 0..args.frames.clamp(2, 5) {
            t_pt.push(b.frame(&pt)?);
            t_dvr.push(b.frame(&dvr)?);
        }
        let (t_pt, t_dvr) = (median(&mut t_pt), median(&mut t_dvr));
        print(json!({
            "case": "pathtrace_frame",
            "max_bounces": max_bounces,
            "environment": environment,
            "frame_ms": ms(t_pt),
            "spp_per_s": 1.0 / t_pt,
            "mpaths_per_s": paths / t_pt / 1e6,
            "dvr_frame_ms": ms(t_dvr),
            "vs_dvr": t_pt / t_dvr,
        }));
    }

    // Time to a stated noise level.
    let target_noise = 0.05;
    let pt = path_traced(args.step, 64, true);
    let t = Instant::now();
    b.renderer
        .render(&b.ctx, &b.volume, b.tf, &b.camera, &pt, &mut b.target)?;
    let mut reached = None;
    let mut noise = f32::INFINITY;
    while b.target.samples() < 64 {
        b.renderer
            .refine(&b.ctx, &b.volume, b.tf, &b.camera, &pt, &mut b.target)?;
        if b.target.samples().is_power_of_two() {
            noise = b.target.read_convergence(&b.ctx)?.relative_error;
            if noise < target_noise {
                reached = Some(t.elapsed().as_secs_f64());
                break;
            }
        }
    }
    print(json!({
        "case": "pathtrace_convergence",
        "target_relative_error": target_noise,
        "spp": b.target.samples(),
        "relative_error": noise,
        "seconds": t.elapsed().as_secs_f64(),
        "seconds_to_target": reached,
    }));

    // Light map: build and render, beside the shadow volume.
    let mut lm = base(args.step);
    lm.illumination = Illumination::Lightmap;
    let mut sv = base(args.step);
    sv.lighting.shading = Shading::Phong;
    sv.lighting.shadows = ShadowMode::Volume;
    let mut builds = Vec::new();
    for key in [KEY, [-1.0, 0.4, -1.0], KEY] {
        lm.lighting.lights = vec![Light::directional(key)];
        let moved = b.frame(&lm)?;
        let kept = b.frame(&lm)?;
        builds.push(moved - kept);
    }
    let (mut t_lm, mut t_sv) = (Vec::new(), Vec::new());
    b.frame(&sv)?;
    for _ in 0..args.frames.clamp(2, 5) {
        t_lm.push(b.frame(&lm)?);
        t_sv.push(b.frame(&sv)?);
    }
    print(json!({
        "case": "light_map",
        "shadow_volume_dims": lumivox::gpu_data::LightingUniforms::new(
            &lm, &b.volume.geometry, &b.camera.basis(args.size, args.size)?, args.step)?
            .shadow_volume_dims,
        "build_ms": ms(median(&mut builds)),
        "frame_ms": ms(median(&mut t_lm)),
        "shadow_volume_frame_ms": ms(median(&mut t_sv)),
    }));

    // Monte-Carlo iso ray casting.
    for secondary in [1u32, 8, 64] {
        let mut s = base(args.step);
        s.mode = RenderMode::Iso;
        s.isosurfaces = vec![IsoSurface {
            value: args.iso.unwrap_or(60.0),
            color: [0.9, 0.85, 0.8],
            opacity: 1.0,
        }];
        s.illumination = Illumination::McIso;
        s.mc_iso.secondary = secondary;
        s.lighting.environment.enabled = true;
        b.frame(&s)?;
        let mut t = Vec::new();
        for _ in 0..args.frames.clamp(2, 3) {
            t.push(b.frame(&s)?);
        }
        let t = median(&mut t);
        print(json!({
            "case": "mc_iso",
            "secondary": secondary,
            "frame_ms": ms(t),
            "budget": format!("{} x {secondary}", 64 / secondary),
            "budget_seconds": t * f64::from(64 / secondary),
        }));
    }

    // The approximations against the path tracer.
    let half = (args.size / 2).max(16);
    let mut target = RenderTarget::new(&b.ctx, half, half)?;
    // Over a transparent background, so that alpha tells which pixels show the
    // volume.
    let clear = |mut s: RenderSettings| {
        s.background = [0.0; 4];
        s
    };
    let reference_s = clear(path_traced(args.step, 64, true));
    let t = Instant::now();
    accumulate(&mut b, &mut target, &reference_s, REFERENCE_SPP)?;
    let reference_noise = target.read_convergence(&b.ctx)?.relative_error;
    let reference = lumivox::output::display_image(&target.read_frame(&b.ctx)?);
    let reference_seconds = t.elapsed().as_secs_f64();
    let phong = |shadows, ambient_occlusion| {
        let mut s = base(args.step);
        s.lighting.shading = Shading::Phong;
        s.lighting.shadows = shadows;
        s.lighting.ambient_occlusion = ambient_occlusion;
        s
    };
    let mut global = base(args.step);
    global.lighting.global_light = GlobalLight {
        enabled: true,
        ..GlobalLight::default()
    };
    let mut light_map = base(args.step);
    light_map.illumination = Illumination::Lightmap;
    let cases: [(&str, RenderSettings, u32); 7] = [
        (
            "phong, no shadows",
            phong(ShadowMode::None, AmbientOcclusion::None),
            1,
        ),
        (
            "phong + shadow volume",
            phong(ShadowMode::Volume, AmbientOcclusion::None),
            1,
        ),
        (
            "phong + deep shadow map",
            phong(ShadowMode::Deep, AmbientOcclusion::None),
            1,
        ),
        (
            "phong + shadow volume + LAO",
            phong(ShadowMode::Volume, AmbientOcclusion::Lao),
            1,
        ),
        ("global light (unshaded)", global, 1),
        ("light map (unshaded)", light_map, 1),
        (
            "path traced, single scattering",
            path_traced(args.step, 1, true),
            REFERENCE_SPP / 4,
        ),
    ];
    for (label, settings, frames) in cases {
        let seconds = accumulate(&mut b, &mut target, &clear(settings), frames)?;
        let image = lumivox::output::display_image(&target.read_frame(&b.ctx)?);
        print(json!({
            "case": "error_table",
            "approximation": label,
            "mean_delta_e": lumivox::compare::mean_delta_e(&image, &reference),
            "mean_delta_e_covered": lumivox::compare::mean_delta_e_covered(&image, &reference),
            "seconds_with_cache_builds": seconds,
            "table_size": [half, half],
            "reference_spp": REFERENCE_SPP,
            "reference_relative_error": reference_noise,
            "reference_seconds": reference_seconds,
        }));
    }
    Ok(())
}
