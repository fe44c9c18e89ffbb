//! `lumivox bench --suite global`: global light propagation on a 256³ CT (the
//! dataset of the shadows suite), one JSON object per measurement:
//! - `global_update`: the tutorial's segment-length table, the time to bring the
//!   light up to date after the light moves (local segments and SVR), for segment
//!   lengths 4–32 voxels and SVRs of 32³–256³: the faster of two frames after a
//!   light move minus the faster of two after a phase-function change (which
//!   restarts only the in-scattering, here one direction of one sample);
//! - `global_progressive`: a progressive frame (one in-scattering direction blended
//!   in, then the ray pass) and the direction's own cost;
//! - `global_render`: frames with complete maps against the same frames without
//!   global light, interleaved: gradient-free global light against Blinn–Phong
//!   (the tutorial's comparison) and against unshaded DVR, and Phong with global
//!   light against Phong with the shadow volume.

use anyhow::Result;
use lumivox::{GlobalLight, Light, Lighting, RenderSettings, Shading, ShadowMode};
use serde_json::json;

use crate::bench::{BenchArgs, median, ms};
use crate::bench_occlusion::Bench;

fn settings(
    step: f32,
    shading: Shading,
    global: Option<GlobalLight>,
    light: [f32; 3],
) -> RenderSettings {
    RenderSettings {
        step_len_voxels: step,
        jitter: false,
        lighting: Lighting {
            shading,
            lights: vec![Light::directional(light)],
            global_light: global.unwrap_or_default(),
            ..Lighting::default()
        },
        ..Default::default()
    }
}

/// Two light directions to move between.
const LIGHTS: [[f32; 3]; 2] = [[1.0, 0.5, -1.0], [-1.0, 0.4, -1.0]];

pub fn global(args: &BenchArgs) -> Result<()> {
    let (name, volume, tf) = crate::bench_light::ct_dataset(args)?;
    let mut b = Bench::new(args, &volume, &tf)?;
    let print = b.printer("global", &name, &volume, args);
    let max_dim = volume.dims().into_iter().max().unwrap_or(1);

    for segment_voxels in [4.0, 8.0, 16.0, 32.0] {
        for svr_size in [32, 64, 128, 256] {
            // One in-scattering direction of one sample: the in-scattering's cost
            // (the same for every row) stays small next to what is measured.
            let global = GlobalLight {
                enabled: true,
                segment_voxels,
                svr_downsample: (max_dim / svr_size).clamp(1, 16),
                directions: 1,
                samples: 1,
                ..GlobalLight::default()
            };
            let (mut moved, mut restarted) = (Vec::new(), Vec::new());
            for light in LIGHTS {
                let mut s = settings(args.step, Shading::None, Some(global), light);
                moved.push(b.frame(&s)?);
                s.lighting.global_light.anisotropy += 0.01;
                restarted.push(b.frame(&s)?);
            }
            // The first pair of all also builds the pipelines: take the faster.
            let fastest = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
            let (moved, restarted) = (fastest(&moved), fastest(&restarted));
            print(json!({
                "case": "global_update",
                "segment_voxels": segment_voxels,
                "svr_dims": global.svr_dims(volume.dims()),
                "map_dims": global.map_dims(volume.dims()),
                "update_ms": ms(moved - restarted),
                "move_frame_ms": ms(moved),
                "restart_frame_ms": ms(restarted),
            }));
        }
    }

    // Progressive in-scattering: one direction per frame.
    let global = GlobalLight {
        enabled: true,
        progressive: true,
        ..GlobalLight::default()
    };
    let s = settings(args.step, Shading::None, Some(global), LIGHTS[0]);
    let mut progressive = Vec::new();
    for j in 0..global.directions {
        let t = b.frame(&s)?;
        // The first frame also builds the segments and the SVR.
        if j > 0 {
            progressive.push(t);
        }
    }
    let reuse_frames = args.frames.clamp(3, 10);
    let mut reuse: Vec<f64> = (0..reuse_frames)
        .map(|_| b.frame(&s))
        .collect::<Result<_>>()?;
    let (frame, reuse) = (median(&mut progressive), median(&mut reuse));
    print(json!({
        "case": "global_progressive",
        "directions": global.directions,
        "samples": global.samples,
        "radius_voxels": global.radius_voxels,
        "frame_ms": ms(frame),
        "direction_ms": ms(frame - reuse),
        "reuse_frame_ms": ms(reuse),
    }));

    // Rendering with complete maps against the same frames without global light.
    let global = GlobalLight {
        enabled: true,
        ..GlobalLight::default()
    };
    let mut phong_shadowed = settings(args.step, Shading::Phong, None, LIGHTS[0]);
    phong_shadowed.lighting.shadows = ShadowMode::Volume;
    let pairs = [
        (
            "global_vs_phong",
            settings(args.step, Shading::None, Some(global), LIGHTS[0]),
            settings(args.step, Shading::Phong, None, LIGHTS[0]),
        ),
        (
            "global_vs_unshaded",
            settings(args.step, Shading::None, Some(global), LIGHTS[0]),
            settings(args.step, Shading::None, None, LIGHTS[0]),
        ),
        (
            "global_phong_vs_phong_shadow_volume",
            settings(args.step, Shading::Phong, Some(global), LIGHTS[0]),
            phong_shadowed,
        ),
    ];
    for (case, with, without) in pairs {
        b.frame(&with)?;
        b.frame(&without)?;
        let (mut t_with, mut t_without) = (Vec::new(), Vec::new());
        for _ in 0..args.frames {
            t_with.push(b.frame(&with)?);
            t_without.push(b.frame(&without)?);
        }
        let (w, wo) = (median(&mut t_with), median(&mut t_without));
        print(json!({
            "case": "global_render",
            "comparison": case,
            "with_ms": ms(w),
            "without_ms": ms(wo),
            "ratio": (w / wo * 100.0).round() / 100.0,
            "frames": args.frames,
        }));
    }
    Ok(())
}
