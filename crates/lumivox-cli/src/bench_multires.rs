//! `lumivox bench --suite multires`: multiresolution volumes under a memory budget
//! (default: the embedded chest CT with its scene; `--volume` and `--tf` for
//! another), one JSON object per measurement:
//! - `blocking`: cutting the volume into 16³ blocks at five levels (parallel);
//! - `budget`: per budget (the full resolution's bytes over 1 … 128): the GPU
//!   bytes, the data reduction, the selection's estimated ΔE, the image's mean CIE
//!   ΔE*ab against the full-resolution render with interblock interpolation
//!   (maximum distance) and with intrablock sampling, and the median frame times
//!   of both beside the full-resolution frame (same lighting, gradients on the fly);
//!   each configuration is timed over consecutive frames after one warm-up frame,
//!   since switching volume or interpolation rebuilds the light caches;
//! - `adaptive`: at 16:1, frame time and ΔE with adaptive steps 1 and 4;
//! - `gradients`: per budget (1, 1/4, 1/16 of the full bytes), lit from gradients
//!   taken on the fly against precomputed gradients in the blocks (their gradient
//!   atlas counted in the same budget): reduction, frame time and image ΔE against
//!   the full-resolution frame with its gradient volume; `blocking_ms` with them;
//! - `reselect`: a TF change on a 512³ volume: the error estimate and selection
//!   (what a TF change reruns), median over alternating TFs.

use std::time::Instant;

use anyhow::Result;
use lumivox::multires::{BlockInterpolation, MultiresVolume, plan_for_tf};
use lumivox::{
    GpuContext, GpuVolume, RenderSettings, RenderTarget, Renderer, Scene, TransferFunction,
};
use serde_json::json;

use crate::bench::{BenchArgs, median, ms};

fn mean_delta_e(a: &lumivox::Frame, b: &lumivox::Frame) -> f64 {
    use lumivox::output::display_image;
    f64::from(lumivox::compare::mean_delta_e(
        &display_image(a),
        &display_image(b),
    ))
}

pub fn multires(args: &BenchArgs) -> Result<()> {
    let (volume, scene, name) = match &args.volume {
        Some(p) => {
            let scene = Scene {
                transfer_function: lumivox::TransferFunctionSource::Named(args.tf.clone()),
                ..Scene::default()
            };
            (lumivox::volume::load(p)?, scene, p.display().to_string())
        }
        None => (
            lumivox::assets::default_volume()?,
            lumivox::assets::default_scene()?,
            "lidc_chest_ct (embedded)".to_string(),
        ),
    };
    let tf = scene.transfer_function()?;
    let camera = scene.camera();
    let settings = RenderSettings {
        jitter: false,
        step_len_voxels: args.step,
        ..scene.settings.clone()
    };
    let range = settings.value_range();

    let t = Instant::now();
    let m = MultiresVolume::build(&volume, lumivox::volume::ValueRange::Data, &|_, _| {})?;
    println!(
        "{}",
        json!({"suite": "multires", "case": "blocking", "volume": name, "dims": volume.dims(),
               "blocks": m.blocks.len(), "ms": ms(t.elapsed().as_secs_f64()),
               "threads": rayon_threads()})
    );

    let ctx = GpuContext::new()?;
    let max_dim = ctx.device.limits().max_texture_dimension_3d;
    let mut renderer = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, args.size, args.size)?;
    let full_gv = GpuVolume::upload(&ctx, &volume)?;
    let on_the_fly = {
        let mut s = settings.clone();
        s.lighting.precomputed_gradients = false;
        s
    };
    let mut frame = |gv: &GpuVolume, s: &RenderSettings| -> Result<(lumivox::Frame, f64)> {
        let t = Instant::now();
        let f = renderer.render_frame(&ctx, gv, &tf, &camera, s, &mut target)?;
        Ok((f, t.elapsed().as_secs_f64()))
    };
    let (full, _) = frame(&full_gv, &on_the_fly)?;
    let frames = args.frames;
    // Median over `frames` consecutive frames after the warm-up; the warm-up's image.
    let mut timed = |gv: &GpuVolume, s: &RenderSettings| -> Result<(lumivox::Frame, f64)> {
        let (image, _) = frame(gv, s)?;
        let mut times = Vec::new();
        for _ in 0..frames {
            times.push(frame(gv, s)?.1);
        }
        Ok((image, ms(median(&mut times))))
    };
    let full_bytes = plan_for_tf(&m, &tf, range, u64::MAX, max_dim)?
        .selection
        .full_bytes;
    let with = |interpolation, adaptive_steps| {
        let mut s = settings.clone();
        s.multires.interpolation = interpolation;
        s.multires.adaptive_steps = adaptive_steps;
        s
    };
    let (inter, intra) = (
        with(BlockInterpolation::MaximumDistance, 4),
        with(BlockInterpolation::Intrablock, 4),
    );
    for ratio in [1u64, 2, 4, 8, 16, 32, 64, 128] {
        let budget = if ratio == 1 {
            u64::MAX
        } else {
            full_bytes / ratio
        };
        let plan = match plan_for_tf(&m, &tf, range, budget, max_dim) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("budget 1/{ratio}: {e}");
                continue;
            }
        };
        let gv = GpuVolume::upload_multires(&ctx, &m, &plan)?;
        let (inter_frame, a) = timed(&gv, &inter)?;
        let (intra_frame, b) = timed(&gv, &intra)?;
        let (_, c) = timed(&full_gv, &on_the_fly)?;
        let r = gv.multires.as_ref().expect("multires");
        println!(
            "{}",
            json!({"suite": "multires", "case": "budget", "budget_ratio": ratio,
                   "budget_bytes": (ratio > 1).then_some(budget), "gpu_bytes": r.gpu_bytes,
                   "full_bytes": full_bytes, "reduction": (r.reduction * 10.0).round() / 10.0,
                   "estimated_mean_delta_e": (r.mean_error * 100.0).round() / 100.0,
                   "image_delta_e_interblock": (mean_delta_e(&full, &inter_frame) * 100.0).round() / 100.0,
                   "image_delta_e_intrablock": (mean_delta_e(&full, &intra_frame) * 100.0).round() / 100.0,
                   "blocks_per_level": r.blocks_per_level, "empty_blocks": r.empty_blocks,
                   "select_ms": ms(plan.select_time.as_secs_f64()),
                   "interblock_ms": a, "intrablock_ms": b, "full_resolution_ms": c,
                   "size": args.size})
        );
        if ratio == 16 {
            let fixed = with(BlockInterpolation::MaximumDistance, 1);
            let (fixed_frame, f) = timed(&gv, &fixed)?;
            let (_, v) = timed(&gv, &inter)?;
            println!(
                "{}",
                json!({"suite": "multires", "case": "adaptive", "budget_ratio": ratio,
                       "steps_1_ms": f, "steps_4_ms": v, "speedup": (f / v * 100.0).round() / 100.0,
                       "delta_e_steps_1": (mean_delta_e(&full, &fixed_frame) * 100.0).round() / 100.0,
                       "delta_e_steps_4": (mean_delta_e(&full, &inter_frame) * 100.0).round() / 100.0})
            );
        }
    }
    gradients(GradientCase {
        ctx: &ctx,
        renderer: &mut renderer,
        target: &mut target,
        volume: &volume,
        m: &m,
        tf: &tf,
        camera: &camera,
        settings: &inter,
        full_gv: &full_gv,
        full_bytes,
        frames,
    })?;
    reselect()
}

struct GradientCase<'a> {
    ctx: &'a GpuContext,
    renderer: &'a mut Renderer,
    target: &'a mut RenderTarget,
    volume: &'a lumivox::Volume,
    m: &'a MultiresVolume,
    tf: &'a TransferFunction,
    camera: &'a lumivox::Camera,
    settings: &'a RenderSettings,
    full_gv: &'a GpuVolume,
    full_bytes: u64,
    frames: usize,
}

/// On-the-fly gradients against the blocks' precomputed ones, at equal budgets.
fn gradients(c: GradientCase<'_>) -> Result<()> {
    let GradientCase {
        ctx,
        renderer,
        target,
        ..
    } = c;
    // Median over consecutive frames after a warm-up; the warm-up's image.
    let mut timed = |gv: &GpuVolume, s: &RenderSettings| -> Result<(lumivox::Frame, f64)> {
        let image = renderer.render_frame(ctx, gv, c.tf, c.camera, s, target)?;
        let mut times = Vec::new();
        for _ in 0..c.frames {
            let t = Instant::now();
            renderer.render_frame(ctx, gv, c.tf, c.camera, s, target)?;
            times.push(t.elapsed().as_secs_f64());
        }
        Ok((image, ms(median(&mut times))))
    };
    let precomputed = {
        let mut s = c.settings.clone();
        s.lighting.precomputed_gradients = true;
        s
    };
    let on_the_fly = {
        let mut s = c.settings.clone();
        s.lighting.precomputed_gradients = false;
        s
    };
    let t = Instant::now();
    let with_gradients = MultiresVolume::build_with_gradients(
        c.volume,
        lumivox::volume::ValueRange::Data,
        Some(precomputed.lighting.gradient),
        &|_, _| {},
    )?;
    let blocking = t.elapsed().as_secs_f64();
    let (full, _) = timed(c.full_gv, &precomputed)?;
    let max_dim = ctx.device.limits().max_texture_dimension_3d;
    let range = c.settings.value_range();
    for ratio in [1u64, 4, 16] {
        let budget = if ratio == 1 {
            u64::MAX
        } else {
            c.full_bytes / ratio
        };
        let fly_plan = plan_for_tf(c.m, c.tf, range, budget, max_dim)?;
        let fly_gv = GpuVolume::upload_multires(ctx, c.m, &fly_plan)?;
        let (fly_frame, fly_ms) = timed(&fly_gv, &on_the_fly)?;
        let stored_plan = plan_for_tf(&with_gradients, c.tf, range, budget, max_dim)?;
        let stored_gv = GpuVolume::upload_multires(ctx, &with_gradients, &stored_plan)?;
        let (stored_frame, stored_ms) = timed(&stored_gv, &precomputed)?;
        let round = |x: f64| (x * 100.0).round() / 100.0;
        println!(
            "{}",
            json!({"suite": "multires", "case": "gradients", "budget_ratio": ratio,
                   "blocking_ms": ms(blocking),
                   "reduction_on_the_fly": round(fly_plan.selection.reduction()),
                   "reduction_stored": round(stored_plan.selection.reduction()),
                   "gpu_bytes_on_the_fly": fly_plan.gpu_bytes(),
                   "gpu_bytes_stored": stored_plan.gpu_bytes(),
                   "delta_e_on_the_fly": round(mean_delta_e(&full, &fly_frame)),
                   "delta_e_stored": round(mean_delta_e(&full, &stored_frame)),
                   "on_the_fly_ms": fly_ms, "stored_ms": stored_ms,
                   "speedup": round(fly_ms / stored_ms)})
        );
    }
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A TF change on a 512³ volume: estimate and select again, alternating two TFs.
fn reselect() -> Result<()> {
    let volume = lumivox::volume::synthetic::lobed_ball(512);
    let t = Instant::now();
    let m = MultiresVolume::build(&volume, lumivox::volume::ValueRange::Data, &|_, _| {})?;
    let blocking = t.elapsed().as_secs_f64();
    drop(volume);
    let tfs = [
        TransferFunction::from_json(
            r#"{"points": [[0, 0,0,0,0], [0.2, 1,0.5,0.2,0], [0.5, 1,1,1,0.4], [1, 1,1,1,1]]}"#,
        )?,
        TransferFunction::from_json(
            r#"{"points": [[0, 0,0,0,0], [0.4, 0.3,0.5,1,0], [0.6, 1,1,1,0.8], [1, 1,1,1,1]]}"#,
        )?,
    ];
    let budget = 64 << 20;
    let mut times = Vec::new();
    for k in 0..6 {
        let plan = plan_for_tf(
            &m,
            &tfs[k % 2],
            lumivox::volume::ValueRange::Data,
            budget,
            4096,
        )?;
        times.push(plan.select_time.as_secs_f64());
    }
    println!(
        "{}",
        json!({"suite": "multires", "case": "reselect", "dims": [512, 512, 512],
               "blocks": m.blocks.len(), "blocking_ms": ms(blocking), "budget_bytes": budget,
               "select_ms": ms(median(&mut times)), "threads": rayon_threads()})
    );
    Ok(())
}
