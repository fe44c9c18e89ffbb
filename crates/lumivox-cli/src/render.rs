//! `lumivox render [SCENE.json | VOLUME] [--tf FILE|PRESET] [--size WxH] [--mode M]
//! [--iso V,..] [--skip on|off] [--clip P,N] [--crop BOX] [--shading phong]
//! [--shadows MODE] [--light L].. [--out F]`

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use lumivox::volume::LoadOptions;
use lumivox::{
    GpuContext, GpuVolume, GradientFilter, RenderMode, RenderTarget, Renderer, Scene,
    TransferFunctionSource, Volume,
};

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// A scene file (.json with a "volume" entry) or a volume: .nii(.gz), .nrrd, .nhdr, .mhd, .mha, .vti, .dcm, a DICOM folder, .raw(.gz) or a sidecar .json.
    pub input: Option<PathBuf>,
    /// Transfer function: a preset (ct-bone, ct-skin-bone, ct-soft-tissue, mr-brain, generic, grey-ramp) or a TF .json file.
    #[arg(long)]
    pub tf: Option<String>,
    /// Image size, e.g. 512x512.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<[u32; 2]>,
    #[arg(long)]
    pub mode: Option<RenderMode>,
    /// Step length in voxels.
    #[arg(long)]
    pub step: Option<f32>,
    /// Data values mapped to 0 and 1: LO,HI (e.g. -1024,3071), type, data, auto,
    /// pLO,HI (percentiles) or a CT window (brain, lung, bone, ...).
    #[arg(long, value_parser = lumivox::volume::ValueRange::parse, allow_hyphen_values = true)]
    pub range: Option<lumivox::volume::ValueRange>,
    #[command(flatten)]
    pub load: crate::load_args::LoadArgs,
    #[command(flatten)]
    pub light: crate::light_args::LightArgs,
    /// Disable ray-start jitter.
    #[arg(long)]
    pub no_jitter: bool,
    /// Empty-space skipping (on by default; it does not change the image).
    #[arg(long, value_parser = parse_on_off)]
    pub skip: Option<bool>,
    /// A clip plane through a world point (mm), keeping the side its normal points
    /// to: PX,PY,PZ,NX,NY,NZ. Repeat for up to 6 planes.
    #[arg(long, value_parser = parse_clip, allow_hyphen_values = true)]
    pub clip: Vec<lumivox::ClipPlane>,
    /// Isovalues in data units (e.g. HU): V[,V...]. Several nest, the highest opaque
    /// (hybrid: all at opacity 0.4). Without --mode this selects the iso mode.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub iso: Vec<f32>,
    /// A camera path (.json, see docs): render its frames as OUT_0000.png, OUT_0001.png, …
    /// instead of one image.
    #[arg(long)]
    pub path: Option<PathBuf>,
    /// Iso mode, adaptive sampling: parts each step is cut into inside bricks that hold
    /// a surface (1: off; default 4).
    #[arg(long)]
    pub iso_substeps: Option<u32>,
    /// Iso mode: shade the first hit in a separate pass (deferred shading).
    #[arg(long)]
    pub deferred: bool,
    /// With --deferred: colour the surface by mean curvature.
    #[arg(long)]
    pub curvature: bool,
    /// Keep only these voxels: X0:X1,Y0:Y1,Z0:Z1 (half-open, fractions allowed).
    #[arg(long, value_parser = parse_crop)]
    pub crop: Option<lumivox::CropBox>,
    /// Exposure of the display image, in stops (2^EV times the linear image; not
    /// applied to .exr output).
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<f32>,
    /// Tone mapping of the display image: clamp (default), reinhard or aces.
    #[arg(long)]
    pub tonemap: Option<lumivox::ToneMap>,
    /// Who lights the frame: raycast (the mode's ray casting, the default),
    /// pathtrace (Monte-Carlo path tracing of the TF's medium; DVR mode), lightmap
    /// (the key light from a translucent 3D light map; DVR or hybrid) or mc-iso
    /// (Monte-Carlo isosurface ray casting lit by --env; iso mode). Refine the
    /// stochastic ones with --spp.
    #[arg(long)]
    pub illumination: Option<lumivox::path_tracing::Illumination>,
    /// Path tracing: g of the Henyey–Greenstein phase function, in [−0.95, 0.95].
    #[arg(long, allow_hyphen_values = true)]
    pub phase_g: Option<f32>,
    /// Path tracing: most scattering events per path (1: single scattering).
    #[arg(long)]
    pub max_bounces: Option<u32>,
    /// Monte-Carlo iso (--illumination mc-iso): secondary rays per primary ray
    /// (per pixel and frame; --spp sets the primary rays).
    #[arg(long)]
    pub mc_secondary: Option<u32>,
    /// Monte-Carlo iso: k_t, the share of diffuse light that scatters inside (0..=1).
    #[arg(long)]
    pub mc_translucency: Option<f32>,
    /// Monte-Carlo iso: absorption a; light inside keeps c^(a·d) after d voxels.
    #[arg(long)]
    pub mc_absorption: Option<f32>,
    /// Monte-Carlo iso: Phong exponent of the transmissive scattering lobe.
    #[arg(long)]
    pub mc_lobe: Option<f32>,
    /// Monte-Carlo iso: scattering events on isosurfaces per path.
    #[arg(long)]
    pub mc_events: Option<u32>,
    /// Monte-Carlo iso: "absorption in = absorption out" (stop at the next surface
    /// and square the absorption) instead of tracing paths out (on/off).
    #[arg(long, value_parser = parse_on_off)]
    pub mc_squared: Option<bool>,
    /// Output image: .png (8-bit sRGB, exposed and tone-mapped) or .exr (linear
    /// float).
    #[arg(long, short, default_value = "lumivox.png")]
    pub out: PathBuf,
    /// Frames to render for timing (the first one is reported separately).
    #[arg(long, default_value_t = 3)]
    pub frames: u32,
    /// Samples per pixel of the written image: frames with new jitter, soft-shadow
    /// and environment directions, averaged (progressive refinement; single
    /// images, not --path).
    #[arg(long, default_value_t = 1)]
    pub spp: u32,
    /// Environment light for shaded samples: an equirectangular OpenEXR file, or
    /// `sky` for the generated sky with a sun (turns on lighting.environment).
    #[arg(long)]
    pub env: Option<String>,
    /// Render through the multiresolution path under this GPU memory budget (atlas,
    /// block index and skipping grid): bytes, or with KB, MB or GB (powers of 1024),
    /// e.g. 64MB. Block levels are chosen by the error the TF makes visible.
    #[arg(long, value_parser = parse_bytes)]
    pub budget: Option<u64>,
    /// Multiresolution sampling between blocks: maximum-distance (default),
    /// boundary-split, minimum-distance (interblock interpolation) or intrablock
    /// (the nearest block only; shows seams).
    #[arg(long)]
    pub block_interpolation: Option<lumivox::multires::BlockInterpolation>,
    /// Multiresolution DVR: the longest step in coarse blocks, in base steps
    /// (1: off; default 4).
    #[arg(long)]
    pub adaptive_steps: Option<u32>,
    /// With --budget: keep a layer of replicated samples around every block (the
    /// comparison for interblock interpolation: one fetch per sample, a larger
    /// atlas, fitted to the same budget with fewer fine blocks). Not with --stream.
    #[arg(long, conflicts_with = "stream", requires = "budget")]
    pub sample_replication: bool,
    /// With --budget, a volume in memory: precompute every block level's
    /// gradients (of --gradient's filter) and light from them, one fetch of the
    /// gradient atlas instead of six differences per lit sample; they take 8 of
    /// every 10 atlas bytes. (A brick store carries them if `convert --bricked
    /// --gradients` wrote them.)
    #[arg(long, requires = "budget", conflicts_with = "sample_replication")]
    pub multires_gradients: bool,
    /// A brick store with --budget: stream the selected blocks in the background
    /// while frames go on, coarse first (the first frame draws block means and
    /// reads nothing), until every selected level is shown; then the timed frames
    /// and the image.
    #[arg(long)]
    pub stream: bool,
    /// With --stream: also save the first frame (block means only) here.
    #[arg(long, requires = "stream")]
    pub stream_first: Option<PathBuf>,
}

/// A byte count: digits, optionally with a fraction, then B, KB, MB or GB (also
/// KiB, MiB, GiB; all powers of 1024), case-insensitive.
pub(crate) fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .parse()
        .map_err(|_| format!("{s:?}: expected a size such as 512MB or 2GB"))?;
    let scale = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1u64,
        "k" | "kb" | "kib" => 1 << 10,
        "m" | "mb" | "mib" => 1 << 20,
        "g" | "gb" | "gib" => 1 << 30,
        other => return Err(format!("{s:?}: unknown unit {other:?} (B, KB, MB or GB)")),
    };
    let bytes = value * scale as f64;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("{s:?}: a budget must be at least one byte"));
    }
    Ok(bytes as u64)
}

pub(crate) fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" | "true" | "1" => Ok(true),
        "off" | "false" | "0" => Ok(false),
        _ => Err(format!("{s:?}: expected on or off")),
    }
}

fn numbers(s: &str, separator: char, count: usize) -> Result<Vec<f32>, String> {
    let values: Vec<f32> = s
        .split(separator)
        .map(|v| {
            v.trim()
                .parse::<f32>()
                .map_err(|_| format!("{v:?} is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != count {
        return Err(format!("{s:?}: expected {count} numbers"));
    }
    Ok(values)
}

fn parse_clip(s: &str) -> Result<lumivox::ClipPlane, String> {
    let v = numbers(s, ',', 6)?;
    Ok(lumivox::ClipPlane {
        point: [v[0], v[1], v[2]],
        normal: [v[3], v[4], v[5]],
    })
}

fn parse_crop(s: &str) -> Result<lumivox::CropBox, String> {
    let axes: Vec<&str> = s.split(',').collect();
    if axes.len() != 3 {
        return Err("expected X0:X1,Y0:Y1,Z0:Z1".into());
    }
    let mut crop = lumivox::CropBox {
        min: [0.0; 3],
        max: [0.0; 3],
    };
    for (a, axis) in axes.iter().enumerate() {
        let v = numbers(axis, ':', 2)?;
        if v[1] <= v[0] {
            return Err(format!("{axis:?}: END must exceed START"));
        }
        (crop.min[a], crop.max[a]) = (v[0], v[1]);
    }
    Ok(crop)
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 512x512")?;
    Ok([
        w.parse().map_err(|e| format!("width: {e}"))?,
        h.parse().map_err(|e| format!("height: {e}"))?,
    ])
}

/// A `.json` is a volume sidecar if it has "dims", else a scene.
fn is_scene_file(path: &Path) -> Result<bool> {
    if path.extension().and_then(|e| e.to_str()) != Some("json") {
        return Ok(false);
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    Ok(value.get("dims").is_none())
}

/// The scene and volume the arguments describe.
pub fn resolve(input: Option<&Path>, options: &LoadOptions) -> Result<(Scene, Volume, String)> {
    match input {
        None => Ok((
            lumivox::assets::default_scene()?,
            lumivox::assets::default_volume()?,
            lumivox::assets::DEFAULT_VOLUME_NAME.into(),
        )),
        Some(path) if is_scene_file(path)? => {
            let scene = Scene::load(path)?;
            match scene.volume.clone() {
                Some(volume_path) => {
                    let volume = lumivox::volume::load_with(&volume_path, options)?;
                    Ok((scene, volume, volume_path.display().to_string()))
                }
                // A scene without a volume (the explorer saves the embedded dataset's
                // views so) is a scene of the embedded dataset.
                None => Ok((
                    scene,
                    lumivox::assets::default_volume()?,
                    lumivox::assets::DEFAULT_VOLUME_NAME.into(),
                )),
            }
        }
        Some(path) => Ok((
            Scene::default(),
            lumivox::volume::load(path)?,
            path.display().to_string(),
        )),
    }
}

/// What `render` draws: a volume in memory, or a brick store on disk.
enum Source {
    Memory(Volume),
    Store(
        Box<(
            lumivox::multires::MultiresVolume,
            Arc<lumivox::multires::store::BrickStore>,
        )>,
    ),
}

pub fn run(args: RenderArgs) -> Result<()> {
    let open_store = |path: &Path| -> Result<Source> {
        let (m, store) = lumivox::multires::store::BrickStore::open(path)?;
        Ok(Source::Store(Box::new((m, Arc::new(store)))))
    };
    let is_store = lumivox::multires::store::is_store;
    // A scene whose volume is a brick store.
    let scene_of_store = match args.input.as_deref() {
        Some(path) if is_scene_file(path)? => {
            let scene = Scene::load(path)?;
            scene
                .volume
                .clone()
                .filter(|v| is_store(v))
                .map(|v| (scene, v))
        }
        _ => None,
    };
    let (mut scene, source, name) = match (args.input.as_deref(), scene_of_store) {
        (_, Some((scene, store))) => (scene, open_store(&store)?, store.display().to_string()),
        (Some(path), None) if is_store(path) => (
            Scene::default(),
            open_store(path)?,
            path.display().to_string(),
        ),
        (input, None) => {
            let (scene, volume, name) = resolve(input, &args.load.options())?;
            (scene, Source::Memory(volume), name)
        }
    };
    if let Some(tf) = args.tf {
        scene.transfer_function = TransferFunctionSource::Named(tf);
    }
    if let Some(size) = args.size {
        scene.size = size;
    }
    let s = &mut scene.settings;
    if !args.iso.is_empty() {
        s.isosurfaces = lumivox::IsoSurface::nested(&args.iso);
        s.mode = RenderMode::Iso;
    }
    if let Some(mode) = args.mode {
        s.mode = mode;
    }
    if s.mode == RenderMode::Hybrid && !args.iso.is_empty() {
        // The surface is a veil over the volume behind it.
        for iso in &mut s.isosurfaces {
            iso.opacity = iso.opacity.min(0.4);
        }
    }
    if let Some(step) = args.step {
        s.step_len_voxels = step;
    }
    if let Some(range) = args.range {
        s.value_range = range;
    }
    if args.no_jitter {
        s.jitter = false;
    }
    if let Some(skip) = args.skip {
        s.skip = skip;
    }
    if !args.clip.is_empty() {
        s.clip_planes = args.clip;
    }
    if let Some(crop) = args.crop {
        s.crop = Some(crop);
    }
    if let Some(n) = args.iso_substeps {
        s.iso_substeps = n;
    }
    s.deferred_shading |= args.deferred || args.curvature;
    s.curvature_color |= args.curvature;
    if let Some(ev) = args.exposure {
        s.exposure_stops = ev;
    }
    if let Some(t) = args.tonemap {
        s.tone_map = t;
    }
    if let Some(i) = args.illumination {
        s.illumination = i;
    }
    if let Some(g) = args.phase_g {
        s.path_tracing.anisotropy = g;
    }
    if let Some(n) = args.max_bounces {
        s.path_tracing.max_bounces = n;
    }
    let mc = &mut s.mc_iso;
    if let Some(n) = args.mc_secondary {
        mc.secondary = n;
    }
    if let Some(v) = args.mc_translucency {
        mc.translucency = v;
    }
    if let Some(v) = args.mc_absorption {
        mc.absorption = v;
    }
    if let Some(v) = args.mc_lobe {
        mc.lobe_exponent = v;
    }
    if let Some(n) = args.mc_events {
        mc.max_events = n;
    }
    if let Some(b) = args.mc_squared {
        mc.squared_absorption = b;
    }
    if let Some(m) = args.block_interpolation {
        s.multires.interpolation = m;
    }
    if let Some(n) = args.adaptive_steps {
        s.multires.adaptive_steps = n;
    }
    args.light.apply(&mut s.lighting);
    if args.env.is_some() {
        s.lighting.environment.enabled = true;
    }
    s.validate()?;
    let tf = scene.transfer_function()?;
    let camera = scene.camera();
    let mut source = source;
    if let Source::Store(stored) = &mut source {
        if args.multires_gradients {
            anyhow::bail!(
                "--multires-gradients builds the gradients of a volume in memory; a brick \
                 store carries them if `lumivox convert --bricked --gradients central` wrote it"
            );
        }
        use_store_gradients(&mut stored.0, &scene.settings);
    }

    let ctx = GpuContext::new()?;
    println!("adapter: {}", ctx.adapter_summary());
    if args.stream && !matches!((&source, args.budget), (Source::Store(..), Some(_))) {
        anyhow::bail!(
            "--stream reads a brick store under a budget: give a store and --budget SIZE"
        );
    }
    let mut stream = None;
    let mut gpu_volume = match (&source, args.budget) {
        (Source::Memory(volume), budget) => {
            let [nx, ny, nz] = volume.dims();
            println!(
                "volume: {name}: {nx}x{ny}x{nz} {}",
                volume.voxel_type().name()
            );
            match budget {
                Some(budget) => upload_multires(
                    &ctx,
                    volume,
                    &tf,
                    &scene.settings,
                    budget,
                    args.sample_replication,
                    args.multires_gradients,
                )?,
                None => {
                    let t = Instant::now();
                    let gpu_volume = GpuVolume::upload(&ctx, volume)?;
                    ctx.wait_idle()?;
                    println!(
                        "upload: {:.1} ms ({:?}, {:?})",
                        ms(t),
                        gpu_volume.format,
                        gpu_volume.layout
                    );
                    gpu_volume
                }
            }
        }
        (Source::Store(stored), Some(budget)) if args.stream => {
            let (m, store) = &**stored;
            let [nx, ny, nz] = m.dims;
            println!(
                "brick store: {name}: {nx}x{ny}x{nz}, {} blocks, streamed",
                m.blocks.len()
            );
            let (gpu_volume, s) = GpuVolume::stream_multires(
                &ctx,
                m,
                store.clone(),
                budget,
                lumivox::multires::stream::StreamConfig::default(),
            )?;
            stream = Some(s);
            gpu_volume
        }
        (Source::Store(..), Some(_)) if args.sample_replication => anyhow::bail!(
            "--sample-replication renders volumes in memory; a brick store streams or packs \
             its blocks without replicated samples"
        ),
        (Source::Store(stored), Some(budget)) => {
            let (m, store) = &**stored;
            let [nx, ny, nz] = m.dims;
            println!(
                "brick store: {name}: {nx}x{ny}x{nz}, {} blocks",
                m.blocks.len()
            );
            let max_dim = ctx.device.limits().max_texture_dimension_3d;
            let plan = lumivox::multires::plan_for_tf_from(
                m,
                &**store,
                &tf,
                scene.settings.value_range(),
                budget,
                max_dim,
            )?;
            let read = plan.pack_time.as_secs_f64().max(1e-9);
            let selected = plan.selection.levels.iter().flatten().count();
            println!(
                "read {:.1} MB of selected blocks from disk while packing: {:.1} ms, {:.0} MB/s, \
                 {:.0} blocks/s",
                store.bytes_read() as f64 / 1048576.0,
                read * 1e3,
                store.bytes_read() as f64 / 1048576.0 / read,
                selected as f64 / read
            );
            upload_plan(&ctx, m, &plan, budget)?
        }
        (Source::Store(..), None) => anyhow::bail!(
            "{name} is a brick store: it renders through the multiresolution path; give the GPU \
             memory budget with --budget SIZE (e.g. --budget 256MB)"
        ),
    };

    let mut renderer = Renderer::new(&ctx)?;
    if scene.settings.lighting.ambient_occlusion == lumivox::AmbientOcclusion::Dao {
        let Source::Memory(volume) = &source else {
            anyhow::bail!(
                "dynamic ambient occlusion needs the volume in memory, not a brick store"
            );
        };
        let t = Instant::now();
        let histograms = lumivox::LocalHistograms::compute(
            volume,
            scene.settings.value_range(),
            &scene.settings.lighting.dao,
        )?;
        println!(
            "local histograms: {:.1} ms ({} points, {} clusters of {} bins)",
            ms(t),
            histograms.cluster_of.len(),
            histograms.cluster_count(),
            histograms.bins()
        );
        renderer.set_local_histograms(&ctx, &gpu_volume, histograms)?;
    }
    if let Some(env) = &args.env {
        scene.settings.lighting.environment.enabled = true;
        scene.settings.validate()?;
        let t = Instant::now();
        let map = if env == "sky" {
            lumivox::Sky::default().render(1024, 512)
        } else {
            lumivox::environment::load_exr(env)?
        };
        let max = ctx.device.limits().max_texture_dimension_2d;
        if map.width.max(map.height) > max {
            anyhow::bail!(
                "{env}: {}x{} texels, more than this GPU's 2D texture limit of {max}; \
                 resample the map smaller",
                map.width,
                map.height
            );
        }
        let prepared = lumivox::environment::PreparedEnvironment::new(&map);
        renderer.set_environment(&ctx, &prepared)?;
        println!(
            "environment: {env} ({}x{}), irradiance map filtered in {:.1} ms",
            map.width,
            map.height,
            ms(t)
        );
    } else if scene.settings.lighting.environment.enabled {
        anyhow::bail!("lighting.environment is on: give its map with --env FILE.exr or --env sky");
    }
    let mut target = RenderTarget::new(&ctx, scene.size[0], scene.size[1])?;
    if let (Some(stream), Source::Store(stored)) = (&mut stream, &source) {
        let (m, store) = &**stored;
        stream_until_complete(
            &ctx,
            &mut renderer,
            &mut gpu_volume,
            stream,
            m,
            store,
            &tf,
            &camera,
            &scene.settings,
            &mut target,
            args.stream_first.as_deref(),
        )?;
    }
    if let Some(path_file) = &args.path {
        let text = std::fs::read_to_string(path_file)
            .with_context(|| format!("reading the camera path {}", path_file.display()))?;
        let path = lumivox::CameraPath::from_json(&text)
            .with_context(|| format!("{}", path_file.display()))?;
        return fly_through(
            &ctx,
            &mut renderer,
            &gpu_volume,
            &tf,
            &scene,
            &path,
            &mut target,
            &args.out,
        );
    }
    let mut frame_ms = Vec::new();
    for i in 0..args.frames.max(1) {
        let t = Instant::now();
        renderer.render(
            &ctx,
            &gpu_volume,
            &tf,
            &camera,
            &scene.settings,
            &mut target,
        )?;
        ctx.wait_idle()?;
        let elapsed = ms(t);
        if i == 0 {
            if stream.is_some() {
                println!("first timed frame: {elapsed:.1} ms");
            } else {
                println!("first frame: {elapsed:.1} ms (includes pipeline build)");
            }
        } else {
            frame_ms.push(elapsed);
        }
    }
    if !frame_ms.is_empty() {
        frame_ms.sort_by(f64::total_cmp);
        let list = frame_ms
            .iter()
            .map(|t| format!("{t:.1}"))
            .collect::<Vec<_>>()
            .join(", ");
        println!(
            "frame: median {:.1} ms over {} frames [{list}]",
            frame_ms[frame_ms.len() / 2],
            frame_ms.len()
        );
    }
    for _ in 1..args.spp.max(1) {
        renderer.refine(
            &ctx,
            &gpu_volume,
            &tf,
            &camera,
            &scene.settings,
            &mut target,
        )?;
    }
    if args.spp > 1 {
        ctx.wait_idle()?;
        let c = target.read_convergence(&ctx)?;
        println!(
            "samples per pixel: {} (noise estimate: RMS standard error {:.2e}, {:.2} % of the mean)",
            target.samples(),
            c.rms_error,
            100.0 * c.relative_error
        );
    }
    let frame = target.read_frame(&ctx)?;
    lumivox::output::save(&frame, &args.out)?;
    println!(
        "wrote {} ({}x{}, {}, tf {})",
        args.out.display(),
        frame.width,
        frame.height,
        scene.settings.mode.name(),
        tf.name.as_deref().unwrap_or("custom")
    );
    Ok(())
}

/// `dir/name.ext` → `dir/name_0042.ext`.
fn numbered(out: &Path, index: u32) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frame".into());
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    out.with_file_name(format!("{stem}_{index:04}.{ext}"))
}

#[allow(clippy::too_many_arguments)]
fn fly_through(
    ctx: &GpuContext,
    renderer: &mut Renderer,
    volume: &GpuVolume,
    tf: &lumivox::TransferFunction,
    scene: &Scene,
    path: &lumivox::CameraPath,
    target: &mut RenderTarget,
    out: &Path,
) -> Result<()> {
    let bar = indicatif::ProgressBar::new(u64::from(path.frames)).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames, {elapsed} ({eta} left)",
        )
        .expect("a valid template"),
    );
    let t = Instant::now();
    for i in 0..path.frames {
        let camera = path.camera(i, Some(&volume.geometry))?;
        let frame = renderer.render_frame(ctx, volume, tf, &camera, &scene.settings, target)?;
        let file = numbered(out, i);
        lumivox::output::save(&frame, &file)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "wrote {} frames {} .. {} ({:.1} s, {}x{}, {})",
        path.frames,
        numbered(out, 0).display(),
        numbered(out, path.frames - 1).display(),
        ms(t) / 1000.0,
        target.width,
        target.height,
        scene.settings.mode.name()
    );
    Ok(())
}

/// Renders frames while `stream` brings in the levels selected for `tf`, until
/// every one is shown, and prints how fast the blocks came.
#[allow(clippy::too_many_arguments)]
fn stream_until_complete(
    ctx: &GpuContext,
    renderer: &mut Renderer,
    gpu_volume: &mut GpuVolume,
    stream: &mut lumivox::VolumeStream,
    m: &lumivox::multires::MultiresVolume,
    store: &lumivox::multires::store::BrickStore,
    tf: &lumivox::TransferFunction,
    camera: &lumivox::Camera,
    settings: &lumivox::RenderSettings,
    target: &mut RenderTarget,
    first_out: Option<&Path>,
) -> Result<()> {
    let started = Instant::now();
    let selection = stream.retarget_tf(gpu_volume, m, tf, settings.value_range())?;
    let r = gpu_volume
        .multires
        .as_ref()
        .expect("a multiresolution volume");
    let [ax, ay, az] = r.atlas_dims;
    println!(
        "multires selection: {:.1} ms; {:.1} MB on the GPU, atlas {ax}x{ay}x{az} ({} pages), \
         reduction {:.1}:1, estimated mean ΔE {:.2}; blocks per level 16³..1³ {:?}, empty {}",
        stream.select_time().as_secs_f64() * 1e3,
        r.gpu_bytes as f64 / 1048576.0,
        stream.capacity_pages(),
        selection.reduction(),
        selection.mean_error,
        r.blocks_per_level,
        r.empty_blocks
    );
    let bar = indicatif::ProgressBar::new(0).with_style(
        indicatif::ProgressStyle::with_template("streaming {bar:30} {pos}/{len} blocks shown")
            .expect("a valid template"),
    );
    let mut unmet_total = None::<usize>;
    let mut frame_ms = Vec::new();
    let mut upload_ms = Vec::new();
    loop {
        let t = Instant::now();
        renderer.render(ctx, gpu_volume, tf, camera, settings, target)?;
        ctx.wait_idle()?;
        frame_ms.push(ms(t));
        if frame_ms.len() == 1 {
            println!(
                "first frame (block means, nothing read): {:.1} ms after the selection",
                ms(started)
            );
            if let Some(path) = first_out {
                lumivox::output::save(&target.read_frame(ctx)?, path)?;
                println!("wrote {}", path.display());
            }
        }
        if stream.is_complete() {
            break;
        }
        let t = Instant::now();
        let frame = stream.update(ctx, gpu_volume)?;
        ctx.wait_idle()?;
        upload_ms.push(ms(t));
        let total = *unmet_total.get_or_insert(frame.unmet + frame.blocks_uploaded);
        bar.set_length(total as u64);
        bar.set_position(total.saturating_sub(frame.unmet) as u64);
    }
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64().max(1e-9);
    let stats = stream.stats();
    let mb = |b: u64| b as f64 / 1048576.0;
    let median_and_max = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2)
            .map_or((0.0, 0.0), |m| (*m, v[v.len() - 1]))
    };
    let (frame_median, frame_max) = median_and_max(&frame_ms);
    let (upload_median, upload_max) = median_and_max(&upload_ms);
    println!(
        "streamed {} levels in {:.2} s over {} frames: {:.1} MB read from disk ({:.0} MB/s), \
         {:.1} MB of texels uploaded, {:.0} blocks/s; frames while streaming: median {:.1} ms, \
         longest {:.1} ms; updates (upload included): median {:.1} ms, longest {:.1} ms; \
         evictions {}",
        stats.blocks_uploaded,
        seconds,
        frame_ms.len(),
        mb(store.bytes_read()),
        mb(store.bytes_read()) / seconds,
        mb(stats.bytes_loaded),
        stats.blocks_uploaded as f64 / seconds,
        frame_median,
        frame_max,
        upload_median,
        upload_max,
        stats.evictions
    );
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Whether the frame lights from precomputed gradients of `filter`.
fn lights_from_precomputed(settings: &lumivox::RenderSettings, filter: GradientFilter) -> bool {
    let variant = lumivox::passes::raycast::RaycastVariant::lighting(settings);
    variant.shading == 1 && variant.gradient == 2 && settings.lighting.gradient == filter
}

/// A brick store's precomputed gradients light the frame when it asks for
/// precomputed gradients of their filter; else they stay on disk, and the budget
/// they would take goes to finer blocks.
fn use_store_gradients(
    m: &mut lumivox::multires::MultiresVolume,
    settings: &lumivox::RenderSettings,
) {
    let Some(filter) = m.gradients else {
        return;
    };
    if lights_from_precomputed(settings, filter) {
        println!("gradients: the store's precomputed {filter:?} gradients (gradient atlas)");
    } else {
        println!(
            "gradients: the store's precomputed {filter:?} gradients are not used by this \
             frame (unlit, another filter, or --precomputed-gradients off); left on disk"
        );
        m.gradients = None;
    }
}

/// Blocks `volume` (with a progress bar, and every level's gradients if
/// `gradients`), selects its levels for `tf` under `budget` bytes and uploads the
/// atlas.
fn upload_multires(
    ctx: &GpuContext,
    volume: &lumivox::Volume,
    tf: &lumivox::TransferFunction,
    settings: &lumivox::RenderSettings,
    budget: u64,
    sample_replication: bool,
    gradients: bool,
) -> anyhow::Result<GpuVolume> {
    use lumivox::multires::{MultiresVolume, plan_for_tf, plan_replicated_for_tf};
    let t = Instant::now();
    let bar = indicatif::ProgressBar::new(0).with_style(
        indicatif::ProgressStyle::with_template("blocking {bar:30} {pos}/{len} blocks")
            .expect("a valid template"),
    );
    let filter = settings.lighting.gradient;
    if gradients && !lights_from_precomputed(settings, filter) {
        anyhow::bail!(
            "--multires-gradients lights from precomputed gradients: the frame must be shaded \
             (--shading phong) with --precomputed-gradients on"
        );
    }
    let multires = MultiresVolume::build_with_gradients(
        volume,
        lumivox::volume::ValueRange::Data,
        gradients.then_some(filter),
        &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        },
    )?;
    bar.finish_and_clear();
    println!(
        "multires blocking: {:.1} ms ({} blocks of 16³ at 5 levels{})",
        ms(t),
        multires.blocks.len(),
        if gradients {
            format!(", with {filter:?} gradients")
        } else {
            String::new()
        }
    );
    let max_dim = ctx.device.limits().max_texture_dimension_3d;
    let plan = if sample_replication {
        plan_replicated_for_tf(&multires, tf, settings.value_range(), budget, max_dim)?
    } else {
        plan_for_tf(&multires, tf, settings.value_range(), budget, max_dim)?
    };
    upload_plan(ctx, &multires, &plan, budget)
}

/// Uploads a multiresolution volume's plan and prints what it keeps.
fn upload_plan(
    ctx: &GpuContext,
    multires: &lumivox::multires::MultiresVolume,
    plan: &lumivox::multires::Plan,
    budget: u64,
) -> anyhow::Result<GpuVolume> {
    let t = Instant::now();
    let gpu_volume = GpuVolume::upload_multires(ctx, multires, plan)?;
    ctx.wait_idle()?;
    let r = gpu_volume
        .multires
        .as_ref()
        .expect("a multiresolution volume");
    let [ax, ay, az] = r.atlas_dims;
    println!(
        "multires selection: {:.1} ms, packing {:.1} ms, upload {:.1} ms",
        plan.select_time.as_secs_f64() * 1e3,
        plan.pack_time.as_secs_f64() * 1e3,
        ms(t)
    );
    println!(
        "multires: {:.1} MB on the GPU of a {:.1} MB budget, atlas {ax}x{ay}x{az}, \
         reduction {:.1}:1, estimated mean ΔE {:.2}; blocks per level 16³..1³ {:?}, empty {}{}",
        r.gpu_bytes as f64 / 1048576.0,
        budget as f64 / 1048576.0,
        r.reduction,
        r.mean_error,
        r.blocks_per_level,
        r.empty_blocks,
        match (r.replicated_samples, gpu_volume.multires_gradients()) {
            (true, _) => "; replicated samples".to_string(),
            (false, Some(g)) => format!("; {g:?} gradient atlas"),
            (false, None) => String::new(),
        }
    );
    Ok(gpu_volume)
}

#[cfg(test)]
mod tests {
    use super::parse_bytes;

    #[test]
    fn budgets_parse_with_units() {
        assert_eq!(parse_bytes("4096").unwrap(), 4096);
        assert_eq!(parse_bytes("64MB").unwrap(), 64 << 20);
        assert_eq!(parse_bytes("1.5gb").unwrap(), 3 << 29);
        assert_eq!(parse_bytes("512 KiB").unwrap(), 512 << 10);
        assert!(
            parse_bytes("12 parsecs")
                .unwrap_err()
                .contains("unknown unit")
        );
        assert!(parse_bytes("MB").is_err());
        assert!(parse_bytes("0").is_err());
    }
}
