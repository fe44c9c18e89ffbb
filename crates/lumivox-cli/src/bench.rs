//! `lumivox bench [--suite basic] [--size 512] [--frames 10] [--volume PATH]`
//!
//! Prints one JSON object per case. Frame times are wall-clock per frame (submit
//! and wait), the median of `--frames` after two warm-up rounds; the cases take
//! turns frame by frame. Samples per frame
//! come from the CPU twin's ray setup (`lumivox_reference::raycast::count_samples`),
//! identical to the kernels' step counts, with early termination off so that DVR and
//! the fetch-only ceiling take exactly the same samples.
//!
//! Suite `basic`:
//! - `dvr`: emission–absorption DVR, ERT off;
//! - `fetch_ceiling`: same rays and trilinear fetches, nothing else;
//! - `dvr_ert`: DVR with early ray termination at 0.99 (samples/s counted as if
//!   every sample were taken: the effective rate);
//! - `mip`: maximum intensity projection.

use std::time::Instant;

use anyhow::{Result, bail};
use lumivox::{
    Camera, GpuContext, GpuVolume, Preset, RenderMode, RenderSettings, RenderTarget, Renderer,
};
use serde_json::json;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[arg(long, default_value = "basic")]
    pub suite: String,
    /// Square image size.
    #[arg(long, default_value_t = 512)]
    pub size: u32,
    /// Timed frames per case (after 2 warm-up frames).
    #[arg(long, default_value_t = 10)]
    pub frames: usize,
    /// Volume to render; default: a synthetic volume of --dims³ voxels.
    #[arg(long)]
    pub volume: Option<std::path::PathBuf>,
    /// Edge length of the synthetic volume.
    #[arg(long, default_value_t = 256)]
    pub dims: u32,
    #[arg(long, default_value_t = 0.5)]
    pub step: f32,
}

struct Case {
    name: &'static str,
    mode: RenderMode,
    ceiling: bool,
    ert: f32,
}

pub fn run(args: BenchArgs) -> Result<()> {
    if args.suite != "basic" {
        bail!("unknown suite {:?} (available: basic)", args.suite);
    }
    let (volume, volume_name) = match &args.volume {
        Some(p) => (lumivox::volume::load(p)?, p.display().to_string()),
        None => (
            lumivox::volume::synthetic::lobed_ball(args.dims),
            format!("synthetic lobed ball {}^3 u8", args.dims),
        ),
    };
    let ctx = GpuContext::new()?;
    let gpu_volume = GpuVolume::upload(&ctx, &volume)?;
    let mut renderer = Renderer::new(&ctx)?;
    renderer.prepare_all(&ctx)?;
    let mut target = RenderTarget::new(&ctx, args.size, args.size)?;
    let camera = Camera::framing_unit_volume();
    let tf = Preset::Generic.transfer_function();
    let cases = [
        Case {
            name: "dvr",
            mode: RenderMode::Dvr,
            ceiling: false,
            ert: 2.0,
        },
        Case {
            name: "fetch_ceiling",
            mode: RenderMode::Dvr,
            ceiling: true,
            ert: 2.0,
        },
        Case {
            name: "dvr_ert",
            mode: RenderMode::Dvr,
            ceiling: false,
            ert: 0.99,
        },
        Case {
            name: "mip",
            mode: RenderMode::Mip,
            ceiling: false,
            ert: 2.0,
        },
    ];
    // Frames of all cases are interleaved round by round, so that machine noise
    // hits every case alike and the ratios stay meaningful.
    let mut prepared = Vec::new();
    for case in &cases {
        let settings = RenderSettings {
            mode: case.mode,
            step_len_voxels: args.step,
            ert_threshold: case.ert,
            jitter: false,
            ..Default::default()
        };
        let uniforms = Renderer::uniforms(&gpu_volume, &camera, &settings, [args.size, args.size])?;
        let samples = lumivox_reference::raycast::count_samples(&uniforms);
        prepared.push((case, settings, samples, Vec::with_capacity(args.frames)));
    }
    for round in 0..args.frames + 2 {
        for (case, settings, _, times) in &mut prepared {
            let t = Instant::now();
            if case.ceiling {
                renderer.render_fetch_ceiling(&ctx, &gpu_volume, &camera, settings, &mut target)?;
            } else {
                renderer.render(&ctx, &gpu_volume, &tf, &camera, settings, &mut target)?;
            }
            ctx.wait_idle()?;
            if round >= 2 {
                times.push(t.elapsed().as_secs_f64());
            }
        }
    }
    let results: Vec<(&str, f64, u64)> = prepared
        .into_iter()
        .map(|(case, _, samples, mut times)| {
            times.sort_by(f64::total_cmp);
            (case.name, times[times.len() / 2], samples)
        })
        .collect();
    let ceiling_rate = results
        .iter()
        .find(|r| r.0 == "fetch_ceiling")
        .map(|r| r.2 as f64 / r.1);
    for (name, median, samples) in &results {
        let rate = *samples as f64 / median;
        let mut obj = json!({
            "case": name,
            "samples_per_s": rate.round(),
            "median_ms": (median * 1e4).round() / 10.0,
            "samples": samples,
            "frames": args.frames,
            "size": [args.size, args.size],
            "dims": volume.dims(),
            "volume": volume_name,
            "step_len_voxels": args.step,
            "adapter": ctx.adapter_summary(),
        });
        if name.starts_with("dvr")
            && let Some(c) = ceiling_rate
        {
            obj["ratio_to_ceiling"] = json!((rate / c * 1000.0).round() / 1000.0);
        }
        println!("{obj}");
    }
    Ok(())
}
