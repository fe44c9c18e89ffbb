//! `lumivox bench --suite shadows`: the tutorial's DSM performance table on our
//! hardware. One JSON object per mode, on a 256³ CT (bonsai from `--data`, else the
//! embedded chest CT, or `--volume`), the cases interleaved frame by frame:
//! - `static_ms`: a light that stays put (caches built once, then reused);
//! - `moving_ms`: a light that moves every frame (caches rebuilt every frame);
//! - `vs_unshaded`, `vs_phong`: `static_ms` over unshaded DVR's and over Blinn–Phong
//!   with precomputed gradients and no shadows;
//! - `builds`: caches built during the moving frames.
//!
//! Modes: unshaded DVR, Phong with on-the-fly central differences, Sobel, precomputed
//! gradients, then each shadow mode with precomputed gradients.

use std::time::Instant;

use anyhow::Result;
use lumivox::{
    GpuContext, GradientFilter, Light, Lighting, Preset, RenderSettings, RenderTarget, Renderer,
    Shading, ShadowMode,
};
use serde_json::json;

use crate::bench::{BenchArgs, median, ms};

struct Mode {
    name: String,
    lighting: Lighting,
}

fn modes() -> Vec<Mode> {
    let phong = |gradient, precomputed, shadows| Lighting {
        shading: Shading::Phong,
        gradient,
        precomputed_gradients: precomputed,
        shadows,
        ..Lighting::default()
    };
    let mut modes = vec![
        Mode {
            name: "unshaded".into(),
            lighting: Lighting::default(),
        },
        Mode {
            name: "phong_central".into(),
            lighting: phong(GradientFilter::Central, false, ShadowMode::None),
        },
        Mode {
            name: "phong_sobel".into(),
            lighting: phong(GradientFilter::Sobel, false, ShadowMode::None),
        },
        Mode {
            name: "phong_precomputed".into(),
            lighting: phong(GradientFilter::Central, true, ShadowMode::None),
        },
    ];
    for shadows in &ShadowMode::ALL[1..] {
        modes.push(Mode {
            name: format!("shadows_{}", shadows.name()),
            lighting: phong(GradientFilter::Central, true, *shadows),
        });
    }
    modes
}

/// The light suites' dataset: `--volume` with `--tf`, else bonsai (a 256³ CT) from
/// `--data` with `generic`, else the embedded chest CT with `ct-skin-bone`.
pub(crate) fn ct_dataset(
    args: &BenchArgs,
) -> Result<(String, lumivox::Volume, lumivox::TransferFunction)> {
    Ok(match &args.volume {
        Some(p) => (
            p.display().to_string(),
            lumivox::volume::load(p)?,
            Preset::from_name(&args.tf)?.transfer_function(),
        ),
        None => {
            let bonsai = args.data.join("bonsai_256x256x256_uint8.nii.gz");
            match lumivox::volume::load(&bonsai) {
                Ok(v) => (
                    "bonsai_256x256x256_uint8.nii.gz".to_string(),
                    v,
                    Preset::Generic.transfer_function(),
                ),
                Err(e) => {
                    eprintln!("bonsai not found ({e}); using the embedded chest CT");
                    (
                        "lidc_chest_ct (embedded)".to_string(),
                        lumivox::assets::default_volume()?,
                        Preset::CtSkinBone.transfer_function(),
                    )
                }
            }
        }
    })
}

pub fn shadows(args: &BenchArgs) -> Result<()> {
    let (name, volume, tf) = ct_dataset(args)?;
    let ctx = GpuContext::new()?;
    // One renderer keeps the static light's caches, the other rebuilds its own.
    let mut still = Renderer::new(&ctx)?;
    let mut moving = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, args.size, args.size)?;
    let camera = lumivox::Scene::default().camera();
    let gv = args.upload(&ctx, &volume)?;
    let light = |k: usize| {
        // Two directions 2° apart, alternating: every moving frame has a new light.
        let a = if k.is_multiple_of(2) {
            0.0f32
        } else {
            2f32.to_radians()
        };
        Light::directional([-0.4 + a.sin(), -1.0, -0.6])
    };
    let settings = |m: &Mode, k: usize| RenderSettings {
        step_len_voxels: args.step,
        jitter: false,
        lighting: Lighting {
            lights: vec![light(k)],
            ..m.lighting.clone()
        },
        ..Default::default()
    };
    let modes = modes();
    let mut times = vec![(Vec::new(), Vec::new()); modes.len()];
    let mut builds = vec![0u64; modes.len()];
    for round in 0..args.frames + 2 {
        for (k, mode) in modes.iter().enumerate() {
            let t = Instant::now();
            still.render(&ctx, &gv, &tf, &camera, &settings(mode, 0), &mut target)?;
            ctx.wait_idle()?;
            let t_still = t.elapsed().as_secs_f64();
            let before = moving.cache_builds();
            let t = Instant::now();
            moving.render(&ctx, &gv, &tf, &camera, &settings(mode, round), &mut target)?;
            ctx.wait_idle()?;
            let t_moving = t.elapsed().as_secs_f64();
            let after = moving.cache_builds();
            if round >= 2 {
                times[k].0.push(t_still);
                times[k].1.push(t_moving);
                builds[k] += (after.shadow_volume - before.shadow_volume)
                    + (after.shadow_map - before.shadow_map)
                    + (after.deep_shadow_map - before.deep_shadow_map);
            }
        }
    }
    let medians: Vec<(f64, f64)> = times
        .into_iter()
        .map(|(mut s, mut m)| (median(&mut s), median(&mut m)))
        .collect();
    let unshaded = medians[0].0;
    let phong = medians[3].0;
    for ((mode, (s, m)), b) in modes.iter().zip(&medians).zip(builds) {
        println!(
            "{}",
            json!({
                "suite": "shadows",
                "dataset": name,
                "mode": mode.name,
                "static_ms": ms(*s),
                "moving_ms": ms(*m),
                "vs_unshaded": (s / unshaded * 100.0).round() / 100.0,
                "vs_phong": (s / phong * 100.0).round() / 100.0,
                "builds": b,
                "dims": volume.dims(),
                "size": [args.size, args.size],
                "frames": args.frames,
                "step_len_voxels": args.step,
                "shadow_step_voxels": mode.lighting.shadow_step_voxels,
                "adapter": ctx.adapter_summary(),
            })
        );
    }
    Ok(())
}
