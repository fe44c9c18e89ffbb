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
//!
//! All `basic` cases run with empty-space skipping off, so that DVR and the
//! ceiling take the same samples.
//!
//! Suite `shading`: iso shading forward vs deferred at step lengths 0.25 to 2 voxels
//! on the chest CT (or `--volume`, `--iso`), one object per step: `forward_ms`,
//! `deferred_ms`, `gbuffer_ms` (the deferred ray pass alone,
//! `Renderer::render_surface_hits`) and `reshade_ms` (the deferred shading and display
//! passes alone over that G-buffer, `Renderer::reshade`): the cost of shading, which
//! should not depend on the step.
//!
//! Suite `shadows`: see `bench_light` (per lighting and shadow mode, static and
//! moving light).
//!
//! Suite `scattering`: see `bench_scattering` (path tracer, light map, Monte-Carlo
//! iso, and the approximations' ΔE against the path tracer).
//!
//! Suite `multires`: see `bench_multires` (reduction vs error, frame time vs
//! budget, adaptive steps, re-selection on a TF change at 512³).
//!
//! Suite `streaming`: see `bench_stream` (a brick store streamed into a fixed
//! atlas: first frame, throughput, the LRU cache over a TF change).
//!
//! Suites `occlusion` and `global`: see `bench_occlusion` (LAO, DAO) and
//! `bench_global` (global light propagation).
//!
//! Suite `skipping`, one object per dataset (bonsai and engine from `--data`, the
//! embedded chest CT, or `--volume`), with its preset, ERT at 0.99 as by default:
//! - `skip_on_ms`, `skip_off_ms`, `skip_speedup`: DVR frame times, the cases
//!   interleaved frame by frame;
//! - `occupied_fraction`: occupied bricks / all bricks;
//! - `sample_fraction`: samples in the segments the DVR loop walks (occupied bricks
//!   and the narrow gaps between them) / all samples (CPU twin count, without early
//!   termination): 1 / the speed-up skipping could give on its own;
//! - `classify_ms`: median wall time of reclassifying the bricks after a TF change
//!   (submit and wait), alternating between the preset and a shifted copy;
//! - `iso_ms`, `iso_vs_dvr`: the iso mode at the dataset's isovalue (skipping on),
//!   and its time over DVR's with skipping on.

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
    /// Where the `skipping` suite finds bonsai and engine (missing ones are left out).
    #[arg(long, default_value = "../shared/data")]
    pub data: std::path::PathBuf,
    /// Voxels per brick edge (empty-space skipping).
    #[arg(long, default_value_t = lumivox::bricks::DEFAULT_BRICK_SIZE)]
    pub brick_size: u32,
    /// Isovalue (data units) for `--volume` in the `skipping` suite; default: mid-range.
    #[arg(long)]
    pub iso: Option<f32>,
    /// Transfer-function preset for `--volume` in the `skipping` and `shadows` suites.
    #[arg(long, default_value = "generic")]
    pub tf: String,
    /// How plain volumes are stored: the device's preferred layout, a 3D texture,
    /// or slice pairs (docs/performance.md).
    #[arg(long, value_enum, default_value_t = LayoutArg::Preferred)]
    pub volume_layout: LayoutArg,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum LayoutArg {
    Preferred,
    Texture3d,
    SlicePairs,
}

impl BenchArgs {
    /// Uploads `volume` with the bench's brick size and volume layout.
    pub fn upload(&self, ctx: &GpuContext, volume: &lumivox::Volume) -> Result<GpuVolume> {
        let layout = match self.volume_layout {
            LayoutArg::Preferred => lumivox::VolumeLayout::preferred(ctx, volume.dims()),
            LayoutArg::Texture3d => lumivox::VolumeLayout::Texture3d,
            LayoutArg::SlicePairs => lumivox::VolumeLayout::SlicePairs,
        };
        Ok(GpuVolume::upload_with_layout(
            ctx,
            volume,
            self.brick_size,
            layout,
        )?)
    }
}

struct Case {
    name: &'static str,
    mode: RenderMode,
    ceiling: bool,
    ert: f32,
}

pub fn run(args: BenchArgs) -> Result<()> {
    match args.suite.as_str() {
        "basic" => basic(&args),
        "skipping" => skipping(&args),
        "shading" => shading(&args),
        "shadows" => crate::bench_light::shadows(&args),
        "occlusion" => crate::bench_occlusion::occlusion(&args),
        "global" => crate::bench_global::global(&args),
        "scattering" => crate::bench_scattering::scattering(&args),
        "multires" => crate::bench_multires::multires(&args),
        "streaming" => crate::bench_stream::streaming(&args),
        other => bail!(
            "unknown suite {other:?} (available: basic, skipping, shading, shadows, occlusion, \
             global, scattering, multires, streaming)"
        ),
    }
}

/// Median of `times` (sorted in place).
pub(crate) fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

pub(crate) fn ms(seconds: f64) -> f64 {
    (seconds * 1e4).round() / 10.0
}

fn skipping(args: &BenchArgs) -> Result<()> {
    // (name, volume, preset, isovalue in data units)
    let mut datasets: Vec<(String, lumivox::Volume, Preset, f32)> = Vec::new();
    if let Some(p) = &args.volume {
        let volume = lumivox::volume::load(p)?;
        let [lo, hi] = volume.data_range();
        datasets.push((
            p.display().to_string(),
            volume,
            Preset::from_name(&args.tf)?,
            args.iso.unwrap_or((0.5 * (lo + hi)) as f32),
        ));
    } else {
        for (file, preset, iso) in [
            ("bonsai_256x256x256_uint8.nii.gz", Preset::Generic, 60.0),
            ("engine_256x256x128_uint8.nii.gz", Preset::Generic, 140.0),
        ] {
            let path = args.data.join(file);
            match lumivox::volume::load(&path) {
                Ok(v) => datasets.push((file.into(), v, preset, iso)),
                Err(e) => eprintln!("leaving out {file}: {e}"),
            }
        }
        datasets.push((
            "lidc_chest_ct (embedded)".into(),
            lumivox::assets::default_volume()?,
            Preset::CtBone,
            150.0,
        ));
    }
    let ctx = GpuContext::new()?;
    let mut renderer = Renderer::new(&ctx)?;
    renderer.prepare_all(&ctx)?;
    let mut target = RenderTarget::new(&ctx, args.size, args.size)?;
    let camera = lumivox::Scene::default().camera();
    for (name, volume, preset, isovalue) in datasets {
        let gv = args.upload(&ctx, &volume)?;
        let tf = preset.transfer_function();
        let settings = |skip| RenderSettings {
            step_len_voxels: args.step,
            jitter: false,
            skip,
            ..Default::default()
        };
        let (on, off) = (settings(true), settings(false));
        let iso = RenderSettings {
            mode: RenderMode::Iso,
            isosurfaces: lumivox::IsoSurface::nested(&[isovalue]),
            ..settings(true)
        };
        let mut times = [Vec::new(), Vec::new(), Vec::new()];
        for round in 0..args.frames + 2 {
            for (k, s) in [&on, &off, &iso].into_iter().enumerate() {
                let t = Instant::now();
                renderer.render(&ctx, &gv, &tf, &camera, s, &mut target)?;
                ctx.wait_idle()?;
                if round >= 2 {
                    times[k].push(t.elapsed().as_secs_f64());
                }
            }
        }
        let [mut t_on, mut t_off, mut t_iso] = times;
        let (t_on, t_off, t_iso) = (median(&mut t_on), median(&mut t_off), median(&mut t_iso));

        renderer.classify_bricks(&ctx, &gv, &tf, &on)?;
        let occupancy = gv.bricks.read_occupancy(&ctx)?;
        let distance = gv.bricks.read_distance(&ctx)?;
        let occupied = occupancy.iter().filter(|&&o| o != 0).count();
        let uniforms = Renderer::uniforms(&gv, &camera, &on, [args.size, args.size])?;
        let texels = lumivox::texels::Texels::encode(&volume, gv.format);
        let table = Renderer::transfer_table(&tf, &on);
        let inputs = lumivox_reference::raycast::Inputs {
            multires: None,
            texels: &texels,
            tf_table: &table,
            u: &uniforms,
            brick_distance: &distance,
            geometry: None,
            light: None,
        };
        let all = lumivox_reference::raycast::count_samples(&uniforms);
        let taken = lumivox_reference::raycast::count_samples_skipping(&inputs);

        // A TF change: the preset shifted by 0.01 in value, alternating with the preset.
        let mut shifted = tf.clone();
        for p in &mut shifted.points[1..] {
            p[0] = (p[0] + 0.01).min(1.0);
        }
        let mut classify = Vec::new();
        for k in 0..args.frames.max(5) {
            let t = Instant::now();
            let ran = renderer.classify_bricks(
                &ctx,
                &gv,
                if k % 2 == 0 { &shifted } else { &tf },
                &on,
            )?;
            classify.push(t.elapsed().as_secs_f64());
            debug_assert!(ran);
        }
        println!(
            "{}",
            json!({
                "suite": "skipping",
                "dataset": name,
                "preset": preset.name(),
                "dims": volume.dims(),
                "brick_size": gv.bricks.layout.size,
                "volume_layout": format!("{:?}", gv.layout),
                "bricks": occupancy.len(),
                "occupied_fraction": (occupied as f64 / occupancy.len() as f64 * 1000.0).round() / 1000.0,
                "sample_fraction": (taken as f64 / all as f64 * 1000.0).round() / 1000.0,
                "skip_on_ms": ms(t_on),
                "skip_off_ms": ms(t_off),
                "skip_speedup": (t_off / t_on * 100.0).round() / 100.0,
                "classify_ms": ms(median(&mut classify)),
                "isovalue": isovalue,
                "iso_ms": ms(t_iso),
                "iso_vs_dvr": (t_iso / t_on * 100.0).round() / 100.0,
                "size": [args.size, args.size],
                "frames": args.frames,
                "step_len_voxels": args.step,
                "adapter": ctx.adapter_summary(),
            })
        );
    }
    Ok(())
}

fn shading(args: &BenchArgs) -> Result<()> {
    let (name, volume, isovalue) = match &args.volume {
        Some(p) => {
            let volume = lumivox::volume::load(p)?;
            let [lo, hi] = volume.data_range();
            let iso = args.iso.unwrap_or((0.5 * (lo + hi)) as f32);
            (p.display().to_string(), volume, iso)
        }
        None => (
            "lidc_chest_ct (embedded)".to_string(),
            lumivox::assets::default_volume()?,
            args.iso.unwrap_or(150.0),
        ),
    };
    let ctx = GpuContext::new()?;
    let mut renderer = Renderer::new(&ctx)?;
    renderer.prepare_all(&ctx)?;
    let mut target = RenderTarget::new(&ctx, args.size, args.size)?;
    let camera = lumivox::Scene::default().camera();
    let gv = args.upload(&ctx, &volume)?;
    let tf = Preset::Generic.transfer_function();
    for step in [0.25f32, 0.5, 1.0, 2.0] {
        let settings = |deferred| RenderSettings {
            mode: RenderMode::Iso,
            isosurfaces: lumivox::IsoSurface::nested(&[isovalue]),
            deferred_shading: deferred,
            step_len_voxels: step,
            jitter: false,
            ..Default::default()
        };
        let (forward, deferred) = (settings(false), settings(true));
        let mut times = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for round in 0..args.frames + 2 {
            for (k, times) in times.iter_mut().enumerate() {
                let t = Instant::now();
                match k {
                    0 => renderer.render(&ctx, &gv, &tf, &camera, &forward, &mut target)?,
                    1 => renderer.render(&ctx, &gv, &tf, &camera, &deferred, &mut target)?,
                    2 => {
                        renderer.render_surface_hits(&ctx, &gv, &camera, &deferred, &mut target)?
                    }
                    // Shading alone, over the G-buffer the previous case left.
                    _ => renderer.reshade(&ctx, &gv, &camera, &deferred, &mut target)?,
                };
                ctx.wait_idle()?;
                if round >= 2 {
                    times.push(t.elapsed().as_secs_f64());
                }
            }
        }
        let [mut f, mut d, mut g, mut r] = times;
        let (f, d, g, r) = (
            median(&mut f),
            median(&mut d),
            median(&mut g),
            median(&mut r),
        );
        println!(
            "{}",
            json!({
                "suite": "shading",
                "dataset": name,
                "isovalue": isovalue,
                "step_len_voxels": step,
                "forward_ms": ms(f),
                "deferred_ms": ms(d),
                "gbuffer_ms": ms(g),
                "reshade_ms": ms(r),
                "size": [args.size, args.size],
                "frames": args.frames,
                "adapter": ctx.adapter_summary(),
            })
        );
    }
    Ok(())
}

fn basic(args: &BenchArgs) -> Result<()> {
    let (volume, volume_name) = match &args.volume {
        Some(p) => (lumivox::volume::load(p)?, p.display().to_string()),
        None => (
            lumivox::volume::synthetic::lobed_ball(args.dims),
            format!("synthetic lobed ball {}^3 u8", args.dims),
        ),
    };
    let ctx = GpuContext::new()?;
    let gpu_volume = args.upload(&ctx, &volume)?;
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
            skip: false,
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
            "volume_layout": format!("{:?}", gpu_volume.layout),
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
