//! `lumivox bench --suite occlusion`: local ambient occlusion on a 256³ CT (the
//! dataset of the shadows suite), one JSON object per measurement:
//! - `lao_map`: the time to compute the whole map for K = 8 and 32 directions
//!   (M = 16, R_Ω = 16), full and half resolution: the frame that builds it minus
//!   the median frame that reuses it;
//! - `lao_progressive`: a progressive frame (one direction blended in, then the ray
//!   pass) and the direction's own cost over a frame that reuses the map;
//! - `dao`: dynamic ambient occlusion's local histograms (once per volume, CPU),
//!   then the environment update of a TF change (CPU, no pass over the volume) and
//!   the frames with and after it;
//! - `lao_render`: frames with a complete map against the same frames without LAO,
//!   interleaved: LAO alone against unshaded DVR, LAO's ambient term against
//!   Blinn–Phong (precomputed gradients, no shadows).

use std::time::Instant;

use anyhow::Result;
use lumivox::{
    AmbientOcclusion, GpuContext, GpuVolume, Lighting, LocalOcclusion, RenderSettings,
    RenderTarget, Renderer, Shading, TransferFunction,
};
use serde_json::json;

use crate::bench::{BenchArgs, median, ms};

/// A renderer, target and volume for timing whole frames (also the global suite's).
pub(crate) struct Bench<'a> {
    pub ctx: GpuContext,
    pub renderer: Renderer,
    pub target: RenderTarget,
    pub volume: GpuVolume,
    pub tf: &'a TransferFunction,
    pub camera: lumivox::Camera,
}

impl<'a> Bench<'a> {
    pub fn new(
        args: &BenchArgs,
        volume: &lumivox::Volume,
        tf: &'a TransferFunction,
    ) -> Result<Self> {
        let ctx = GpuContext::new()?;
        let mut renderer = Renderer::new(&ctx)?;
        renderer.prepare_all(&ctx)?;
        Ok(Self {
            renderer,
            target: RenderTarget::new(&ctx, args.size, args.size)?,
            volume: args.upload(&ctx, volume)?,
            tf,
            camera: lumivox::Scene::default().camera(),
            ctx,
        })
    }

    /// Prints each measurement as one JSON line, with the suite's common fields.
    pub fn printer(
        &self,
        suite: &str,
        dataset: &str,
        volume: &lumivox::Volume,
        args: &BenchArgs,
    ) -> impl Fn(serde_json::Value) + use<> {
        let common = json!({
            "suite": suite,
            "dataset": dataset,
            "dims": volume.dims(),
            "size": [args.size, args.size],
            "step_len_voxels": args.step,
            "adapter": self.ctx.adapter_summary(),
        });
        move |mut v: serde_json::Value| {
            let object = v.as_object_mut().expect("an object");
            for (k, x) in common.as_object().expect("an object") {
                object.insert(k.clone(), x.clone());
            }
            println!("{v}");
        }
    }

    /// Seconds for one frame, submitted and waited for.
    pub fn frame(&mut self, settings: &RenderSettings) -> Result<f64> {
        let t = Instant::now();
        self.renderer.render(
            &self.ctx,
            &self.volume,
            self.tf,
            &self.camera,
            settings,
            &mut self.target,
        )?;
        self.ctx.wait_idle()?;
        Ok(t.elapsed().as_secs_f64())
    }
}

fn lao_settings(step: f32, shading: Shading, lao: Option<LocalOcclusion>) -> RenderSettings {
    RenderSettings {
        step_len_voxels: step,
        jitter: false,
        lighting: Lighting {
            shading,
            ambient_occlusion: if lao.is_some() {
                AmbientOcclusion::Lao
            } else {
                AmbientOcclusion::None
            },
            lao: lao.unwrap_or_default(),
            ..Lighting::default()
        },
        ..Default::default()
    }
}

pub fn occlusion(args: &BenchArgs) -> Result<()> {
    let (name, volume, tf) = crate::bench_light::ct_dataset(args)?;
    // DAO's TF changes alternate between the TF and one of half its opacity.
    let mut other_tf = tf.clone();
    for p in &mut other_tf.points {
        p[4] *= 0.5;
    }
    let mut b = Bench::new(args, &volume, &tf)?;
    let print = b.printer("occlusion", &name, &volume, args);
    let reuse_frames = args.frames.clamp(3, 10);

    // The whole map at once: the building frame minus reusing frames.
    for half in [false, true] {
        for k in [8, 32] {
            let lao = LocalOcclusion {
                directions: k,
                half_resolution: half,
                ..LocalOcclusion::default()
            };
            let settings = lao_settings(args.step, Shading::None, Some(lao));
            let before = b.renderer.cache_builds().lao_directions;
            let build = b.frame(&settings)?;
            let computed = b.renderer.cache_builds().lao_directions - before;
            let mut reuse: Vec<f64> = (0..reuse_frames)
                .map(|_| b.frame(&settings))
                .collect::<Result<_>>()?;
            let reuse = median(&mut reuse);
            print(json!({
                "case": "lao_map",
                "directions": k,
                "samples": lao.samples,
                "radius_voxels": lao.radius_voxels,
                "half_resolution": half,
                "map_dims": lao.map_dims(volume.dims()),
                "map_ms": ms(build - reuse),
                "build_frame_ms": ms(build),
                "reuse_frame_ms": ms(reuse),
                "directions_computed": computed,
            }));
        }
    }

    // Progressive: one direction per frame.
    let lao = LocalOcclusion {
        directions: 32,
        progressive: true,
        ..LocalOcclusion::default()
    };
    let settings = lao_settings(args.step, Shading::None, Some(lao));
    let mut progressive = Vec::new();
    for j in 0..lao.directions {
        let t = b.frame(&settings)?;
        // The first frame also allocates and builds the pipeline.
        if j > 0 && progressive.len() < args.frames.max(3) {
            progressive.push(t);
        }
    }
    while !b.renderer.lao_progress().is_some_and(|p| p.complete()) {
        b.frame(&settings)?;
    }
    let mut reuse: Vec<f64> = (0..reuse_frames)
        .map(|_| b.frame(&settings))
        .collect::<Result<_>>()?;
    let (frame, reuse) = (median(&mut progressive), median(&mut reuse));
    print(json!({
        "case": "lao_progressive",
        "directions": lao.directions,
        "frame_ms": ms(frame),
        "direction_ms": ms(frame - reuse),
        "reuse_frame_ms": ms(reuse),
    }));

    // Dynamic ambient occlusion: the histograms once, then TF changes.
    let dao = lumivox::DynamicOcclusion::default();
    let t = Instant::now();
    let histograms = lumivox::LocalHistograms::compute(&volume, Default::default(), &dao)?;
    let histograms_ms = t.elapsed().as_secs_f64();
    let clusters = histograms.cluster_count();
    let bins = histograms.bins();
    b.renderer
        .set_local_histograms(&b.ctx, &b.volume, histograms)?;
    let mut dao_settings = lao_settings(args.step, Shading::None, None);
    dao_settings.lighting.ambient_occlusion = AmbientOcclusion::Dao;
    dao_settings.lighting.dao = dao;
    let tfs = [&tf, &other_tf];
    let (mut updates, mut change_frames, mut still_frames) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..args.frames.max(3) + 1 {
        b.tf = tfs[k % 2];
        let changed = b.frame(&dao_settings)?;
        let still = b.frame(&dao_settings)?;
        if k > 0 {
            updates.push(
                b.renderer
                    .dao_update_time()
                    .map_or(0.0, |d| d.as_secs_f64()),
            );
            change_frames.push(changed);
            still_frames.push(still);
        }
    }
    b.tf = &tf;
    let update = median(&mut updates);
    print(json!({
        "case": "dao",
        "clusters": clusters,
        "bins": bins,
        "radius_voxels": dao.radius_voxels,
        "grid_step": dao.grid_step,
        "histograms_ms": ms(histograms_ms),
        "tf_change_update_ms": (update * 1e6).round() / 1e3,
        "tf_change_frame_ms": ms(median(&mut change_frames)),
        "frame_ms": ms(median(&mut still_frames)),
    }));

    // Rendering with a complete map against the same frames without LAO.
    let lao = LocalOcclusion::default();
    let pairs = [
        (
            "lao_vs_unshaded",
            lao_settings(args.step, Shading::None, Some(lao)),
            lao_settings(args.step, Shading::None, None),
        ),
        (
            "lao_phong_vs_phong",
            lao_settings(args.step, Shading::Phong, Some(lao)),
            lao_settings(args.step, Shading::Phong, None),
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
            "case": "lao_render",
            "comparison": case,
            "with_ms": ms(w),
            "without_ms": ms(wo),
            "ratio": (w / wo * 100.0).round() / 100.0,
            "frames": args.frames,
        }));
    }
    Ok(())
}
