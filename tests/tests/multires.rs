//! Multiresolution rendering: the GPU's multiresolution sampling against its CPU
//! twin, an unlimited budget against the full-resolution render, and the error as
//! the budget shrinks, with and without interblock interpolation.

use lumivox::glam::Vec3;
use lumivox::multires::{BlockInterpolation, MultiresVolume, plan_for_tf};
use lumivox::volume::ValueRange;
use lumivox::{
    Camera, GpuVolume, Projection, RenderSettings, RenderTarget, Scene, TransferFunction,
    VolumeGeometry,
};
use lumivox_tests::{gpu, renderer, workspace_root};

fn build(volume: &lumivox::Volume) -> MultiresVolume {
    MultiresVolume::build(volume, ValueRange::Data, &|_, _| {}).unwrap()
}

/// With precomputed central-difference gradients in every block.
fn build_with_gradients(volume: &lumivox::Volume) -> MultiresVolume {
    MultiresVolume::build_with_gradients(
        volume,
        ValueRange::Data,
        Some(lumivox::GradientFilter::Central),
        &|_, _| {},
    )
    .unwrap()
}

fn render(
    gv: &GpuVolume,
    scene: &Scene,
    tf: &TransferFunction,
    settings: &RenderSettings,
    size: u32,
) -> lumivox::Frame {
    let ctx = gpu();
    let mut target = RenderTarget::new(ctx, size, size).unwrap();
    renderer()
        .render_frame(ctx, gv, tf, &scene.camera(), settings, &mut target)
        .unwrap()
}

fn mean_delta_e(a: &lumivox::Frame, b: &lumivox::Frame) -> f32 {
    use lumivox::output::display_image;
    lumivox::compare::mean_delta_e(&display_image(a), &display_image(b))
}

fn save(frame: &lumivox::Frame, name: &str) {
    let dir = workspace_root().join("target/test-output/multires");
    std::fs::create_dir_all(&dir).unwrap();
    lumivox::output::save_png(frame, dir.join(name)).unwrap();
}

/// The embedded chest CT and its scene (lit, shadow volume), without jitter.
fn default_case() -> (lumivox::Volume, Scene, TransferFunction, RenderSettings) {
    let volume = lumivox::assets::default_volume().unwrap();
    let scene = lumivox::assets::default_scene().unwrap();
    let tf = scene.transfer_function().unwrap();
    let settings = RenderSettings {
        jitter: false,
        ..scene.settings.clone()
    };
    (volume, scene, tf, settings)
}

#[test]
fn an_unlimited_budget_renders_like_the_full_resolution_volume() {
    let (volume, scene, tf, settings) = default_case();
    let m = build(&volume);
    let plan = plan_for_tf(&m, &tf, settings.value_range(), u64::MAX, 4096).unwrap();
    let ctx = gpu();
    let full = render(
        &GpuVolume::upload(ctx, &volume).unwrap(),
        &scene,
        &tf,
        &settings,
        256,
    );
    let mr = render(
        &GpuVolume::upload_multires(ctx, &m, &plan).unwrap(),
        &scene,
        &tf,
        &settings,
        256,
    );
    save(&full, "full.png");
    save(&mr, "unlimited.png");
    let de = mean_delta_e(&full, &mr);
    println!(
        "unlimited budget: mean ΔE {de:.3}, reduction {:.2}",
        plan.selection.reduction()
    );
    assert!(de <= 0.5, "mean ΔE {de}");
}

/// Precomputed gradients in the blocks, lit from the gradient atlas: at an
/// unlimited budget the frame is the full-resolution volume's with its gradient
/// volume. Measured on llvmpipe (Mesa 22.3.6): mean ΔE 0.122 (on-the-fly
/// gradients 0.140; stored vs on the fly 0.052).
#[test]
fn stored_gradients_at_an_unlimited_budget_light_like_the_full_resolution_volume() {
    let (volume, scene, tf, settings) = default_case();
    assert!(settings.lighting.precomputed_gradients);
    assert_eq!(settings.lighting.shading, lumivox::Shading::Phong);
    let m = build_with_gradients(&volume);
    let plan = plan_for_tf(&m, &tf, settings.value_range(), u64::MAX, 4096).unwrap();
    assert!(plan.atlas.gradients.is_some());
    let ctx = gpu();
    let full = render(
        &GpuVolume::upload(ctx, &volume).unwrap(),
        &scene,
        &tf,
        &settings,
        256,
    );
    let gv = GpuVolume::upload_multires(ctx, &m, &plan).unwrap();
    assert_eq!(
        gv.multires_gradients(),
        Some(lumivox::GradientFilter::Central)
    );
    let stored = render(&gv, &scene, &tf, &settings, 256);
    // The same blocks lit with gradients taken on the fly, for comparison.
    let on_the_fly = RenderSettings {
        lighting: lumivox::Lighting {
            precomputed_gradients: false,
            ..settings.lighting.clone()
        },
        ..settings.clone()
    };
    let fly = render(&gv, &scene, &tf, &on_the_fly, 256);
    save(&stored, "unlimited_stored_gradients.png");
    let de = mean_delta_e(&full, &stored);
    let de_fly = mean_delta_e(&full, &fly);
    let apart = mean_delta_e(&stored, &fly);
    println!(
        "unlimited budget, stored gradients: mean ΔE {de:.3} vs full resolution \
         (on the fly {de_fly:.3}; stored vs on the fly {apart:.3})"
    );
    assert!(de <= 0.5, "mean ΔE {de}");
    // The atlas is what lit it: on-the-fly central differences of the clamped
    // window differ from the precomputed ones of the raw values.
    assert!(
        apart > 0.0,
        "stored and on-the-fly gradients gave the same frame"
    );
}

/// The default scene seen straight down its z axis, orthographically, so that block
/// faces normal to x and y project to image columns and rows.
fn top_view(scene: &Scene) -> Scene {
    Scene {
        camera: Some(Camera {
            projection: Projection::Orthographic { height: 1.0 },
            eye: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            near: 0.1,
        }),
        ..scene.clone()
    }
}

type Pairs = Vec<(usize, usize)>;

/// Neighbouring pixel pairs of a `size`² top view over the volume: those whose rays
/// lie on either side of a block face normal to x (horizontal pairs) or y
/// (vertical pairs), and those inside one block.
fn face_pairs(geometry: &VolumeGeometry, size: u32) -> (Pairs, Pairs) {
    let tex_from_scene = geometry.tex_from_scene();
    let voxel = |px: u32, py: u32| {
        let scene = Vec3::new(
            -0.5 + (px as f32 + 0.5) / size as f32,
            0.5 - (py as f32 + 0.5) / size as f32,
            0.0,
        );
        let tex = tex_from_scene.transform_point3(scene);
        [
            tex.x * geometry.dims[0] as f32,
            tex.y * geometry.dims[1] as f32,
        ]
    };
    let block = |v: f32, a: usize| {
        (v >= 0.0 && v < geometry.dims[a] as f32).then(|| (v / 16.0).floor() as i32)
    };
    let (mut across, mut within) = (Vec::new(), Vec::new());
    for py in 0..size - 1 {
        for px in 0..size - 1 {
            let here = voxel(px, py);
            let at = (py * size + px) as usize;
            for (a, (qx, qy)) in [(0, (px + 1, py)), (1, (px, py + 1))] {
                let there = voxel(qx, qy);
                if let (Some(b0), Some(b1)) = (block(here[a], a), block(there[a], a)) {
                    let inside = block(here[1 - a], 1 - a).is_some();
                    if inside {
                        let pair = (at, (qy * size + qx) as usize);
                        if b0 != b1 {
                            across.push(pair)
                        } else {
                            within.push(pair)
                        }
                    }
                }
            }
        }
    }
    (across, within)
}

/// The mean CIE76 ΔE between the two pixels of each pair: the contrast an image
/// shows across block faces.
fn contrast(frame: &lumivox::Frame, pairs: &[(usize, usize)]) -> f32 {
    let lab = |i: usize| {
        let p = &frame.display[4 * i..4 * i + 3];
        lumivox::compare::srgb8_to_lab([p[0], p[1], p[2]])
    };
    let sum: f32 = pairs
        .iter()
        .map(|&(a, b)| {
            let (x, y) = (lab(a), lab(b));
            ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
        })
        .sum();
    sum / pairs.len().max(1) as f32
}

/// At 16:1, intrablock sampling leaves seams along block faces that interblock
/// interpolation removes. The seam measure is how much more neighbouring pixels
/// differ (ΔE) across a block face than inside blocks, less the same in the
/// full-resolution render (what the data itself has there). Measured on
/// llvmpipe (Mesa 22.3.6), default chest, 256² top view: intrablock +2.06,
/// minimum distance +0.69, boundary split +0.30, maximum distance +0.06; sample
/// replication of the same blocks +1.23 with a 2.37× larger atlas.
#[test]
fn interblock_interpolation_removes_the_seams_of_intrablock_sampling() {
    let volume = lumivox::assets::default_volume().unwrap();
    let scene = top_view(&lumivox::assets::default_scene().unwrap());
    let tf = scene.transfer_function().unwrap();
    let base = RenderSettings {
        jitter: false,
        ..scene.settings.clone()
    };
    let m = build(&volume);
    let full_bytes = plan_for_tf(&m, &tf, base.value_range(), u64::MAX, 4096)
        .unwrap()
        .selection
        .full_bytes;
    let plan = plan_for_tf(&m, &tf, base.value_range(), full_bytes / 16, 4096).unwrap();
    let ctx = gpu();
    let size = 256;
    let full = render(
        &GpuVolume::upload(ctx, &volume).unwrap(),
        &scene,
        &tf,
        &base,
        size,
    );
    save(&full, "top_full.png");
    let gv = GpuVolume::upload_multires(ctx, &m, &plan).unwrap();
    let (across, within) = face_pairs(&gv.geometry, size);
    assert!(across.len() > 1000 && within.len() > 10 * across.len());
    let face_contrast = |f: &lumivox::Frame| contrast(f, &across) - contrast(f, &within);
    let data_contrast = face_contrast(&full);
    let mut seams = Vec::new();
    for mode in BlockInterpolation::ALL {
        let mut settings = base.clone();
        settings.multires.interpolation = mode;
        let frame = render(&gv, &scene, &tf, &settings, size);
        save(&frame, &format!("top_16to1_{}.png", mode.name()));
        let seam = face_contrast(&frame) - data_contrast;
        println!(
            "{:>16}: reduction {:.1}:1, mean ΔE {:.2}, seams {seam:+.2} (data {data_contrast:+.2})",
            mode.name(),
            plan.selection.reduction(),
            mean_delta_e(&full, &frame),
        );
        seams.push(seam);
    }
    // Sample replication of the same blocks: one fetch, a larger atlas.
    let mut replicated = plan.clone();
    replicated.atlas = plan.atlas.replicated(4096).unwrap();
    let frame = render(
        &GpuVolume::upload_multires(ctx, &m, &replicated).unwrap(),
        &scene,
        &tf,
        &base,
        size,
    );
    save(&frame, "top_16to1_sample-replication.png");
    let replicated_seam = face_contrast(&frame) - data_contrast;
    println!(
        "sample replication: atlas {:.2}× the packed one's bytes, mean ΔE {:.2}, seams {replicated_seam:+.2}",
        replicated.atlas.bytes() as f64 / plan.atlas.bytes() as f64,
        mean_delta_e(&full, &frame),
    );
    assert!(seams[0] > 1.0, "intrablock sampling shows seams: {seams:?}");
    for (mode, seam) in BlockInterpolation::ALL.iter().zip(&seams).skip(1) {
        assert!(*seam < 0.5 * seams[0], "{mode:?} leaves seams: {seams:?}");
    }
    // Between levels the replicated layers of the two sides disagree: fewer seams
    // than intrablock sampling, more than interblock interpolation.
    assert!(
        replicated_seam < 0.8 * seams[0] && replicated_seam > seams[3],
        "replication: {replicated_seam} vs {seams:?}"
    );
    assert!(replicated.atlas.bytes() > plan.atlas.bytes());
}

/// The mean ΔE against the full-resolution render grows steadily as the budget
/// shrinks (interblock interpolation, adaptive steps on).
/// Measured on llvmpipe (Mesa 22.3.6): 0.62, 1.22, 1.66, 2.00, 2.32, 3.56 at 1/2 …
/// 1/64; the bounds allow a fall of 0.1 between budgets (rounding) and ask for a
/// rise of at least 0.5 overall.
#[test]
fn the_error_grows_smoothly_as_the_budget_shrinks() {
    let (volume, scene, tf, settings) = default_case();
    let m = build(&volume);
    let full_bytes = plan_for_tf(&m, &tf, settings.value_range(), u64::MAX, 4096)
        .unwrap()
        .selection
        .full_bytes;
    let ctx = gpu();
    let size = 192;
    let full = render(
        &GpuVolume::upload(ctx, &volume).unwrap(),
        &scene,
        &tf,
        &settings,
        size,
    );
    let mut errors = Vec::new();
    for ratio in [2u64, 4, 8, 16, 32, 64] {
        let plan = plan_for_tf(&m, &tf, settings.value_range(), full_bytes / ratio, 4096).unwrap();
        let gv = GpuVolume::upload_multires(ctx, &m, &plan).unwrap();
        assert!(gv.multires.as_ref().unwrap().gpu_bytes <= full_bytes / ratio);
        let frame = render(&gv, &scene, &tf, &settings, size);
        save(&frame, &format!("budget_1_{ratio}.png"));
        let de = mean_delta_e(&full, &frame);
        println!(
            "budget 1/{ratio}: reduction {:.1}:1, mean ΔE {de:.2}",
            plan.selection.reduction()
        );
        errors.push(de);
    }
    for w in errors.windows(2) {
        assert!(
            w[1] >= w[0] - 0.1,
            "error falls as the budget shrinks: {errors:?}"
        );
    }
    assert!(errors[5] > errors[0] + 0.5, "{errors:?}");
}

/// A lobed ball at mixed levels (a sixth of its full-resolution bytes), a TF that
/// shows its inside, and the twin's inputs for it.
struct TwinCase {
    tf: TransferFunction,
    camera: Camera,
    multires: MultiresVolume,
    plan: lumivox::multires::Plan,
    gv: GpuVolume,
}

fn twin_case() -> TwinCase {
    twin_case_with(false)
}

fn twin_case_with(replicated: bool) -> TwinCase {
    twin_case_of(replicated, build)
}

fn twin_case_of(replicated: bool, build: fn(&lumivox::Volume) -> MultiresVolume) -> TwinCase {
    let volume = lumivox::volume::synthetic::lobed_ball(64);
    let tf = TransferFunction::from_json(
        r#"{"points": [[0, 0,0,0,0], [0.2, 0.2,0.5,1,0], [0.5, 1,0.8,0.3,0.3], [1, 1,1,1,0.9]]}"#,
    )
    .unwrap();
    let multires = build(&volume);
    let range = ValueRange::Default;
    let full = plan_for_tf(&multires, &tf, range, u64::MAX, 4096).unwrap();
    let mut plan = plan_for_tf(&multires, &tf, range, full.selection.full_bytes / 6, 4096).unwrap();
    if replicated {
        plan.atlas = plan.atlas.replicated(4096).unwrap();
    }
    let levels = &plan.selection.levels;
    assert!(
        (0..4).filter(|l| levels.contains(&Some(*l))).count() >= 2,
        "mixed levels: {levels:?}"
    );
    let gv = GpuVolume::upload_multires(gpu(), &multires, &plan).unwrap();
    TwinCase {
        tf,
        camera: Camera::framing_unit_volume(),
        multires,
        plan,
        gv,
    }
}

impl TwinCase {
    fn with_twin<R>(
        &self,
        settings: &RenderSettings,
        size: u32,
        f: impl FnOnce(&lumivox_reference::raycast::Inputs<'_>) -> R,
    ) -> R {
        use lumivox::texels::{TexelFormat, Texels};
        let atlas = &self.plan.atlas;
        let [lo, hi] = self.multires.value_range;
        let texels = Texels {
            format: TexelFormat::R16Unorm,
            dims: atlas.dims,
            bytes: std::borrow::Cow::Owned(lumivox::bytemuck::cast_slice(&atlas.texels).to_vec()),
            data_scale: hi - lo,
            data_offset: lo,
        };
        let table = lumivox::Renderer::transfer_table(&self.tf, settings);
        let u =
            lumivox::Renderer::uniforms(&self.gv, &self.camera, settings, [size, size]).unwrap();
        // Lit frames: Blinn–Phong with the frame's lights, no shadows or ambient
        // caches, gradients as the settings say.
        let variant = lumivox::passes::raycast::RaycastVariant::lighting(settings);
        let l = lumivox::Renderer::lighting_uniforms(
            &self.gv,
            &self.tf,
            &self.camera,
            settings,
            [size, size],
        )
        .unwrap();
        let light = (variant.shading == 1).then(|| {
            assert_eq!(
                (variant.shadows, variant.ambient, variant.global),
                (0, 0, 0)
            );
            lumivox_reference::lighting::LightInputs {
                l: &l,
                shading: variant.shading,
                gradient: variant.gradient,
                shadows: 0,
                gradients: None,
                shadow_volume: None,
                shadow_map: None,
                deep_shadow_map: None,
                ambient: 0,
                ambient_source: None,
                global: 0,
                global_map: None,
                environment: variant.environment,
                environment_maps: None,
                light_map: 0,
                light_map_data: None,
            }
        });
        f(&lumivox_reference::raycast::Inputs {
            texels: &texels,
            tf_table: &table,
            u: &u,
            brick_distance: &[],
            geometry: None,
            light,
            multires: Some(lumivox_reference::raycast::MultiresInputs {
                atlas,
                sampling: settings.multires,
            }),
        })
    }

    fn gpu(&self, settings: &RenderSettings, size: u32) -> lumivox::Frame {
        let ctx = gpu();
        let mut target = RenderTarget::new(ctx, size, size).unwrap();
        renderer()
            .render_frame(ctx, &self.gv, &self.tf, &self.camera, settings, &mut target)
            .unwrap()
    }
}

/// DVR of a multiresolution volume, every interpolation, adaptive steps on and
/// off, against the twin (lumivox_multires::Atlas::sample and the twin's
/// adaptive march). Measured on llvmpipe (Mesa 22.3.6): see the printout.
#[test]
fn gpu_multires_dvr_equals_the_twin() {
    let case = twin_case();
    let size = 40;
    for mode in BlockInterpolation::ALL {
        for adaptive_steps in [1, 4] {
            let settings = RenderSettings {
                jitter: false,
                skip: false,
                background: [0.0; 4],
                multires: lumivox::multires::MultiresSampling {
                    interpolation: mode,
                    adaptive_steps,
                },
                ..Default::default()
            };
            let gpu = case.gpu(&settings, size);
            let cpu = case.with_twin(&settings, size, |inp| {
                lumivox_reference::raycast::render(inp, lumivox::RenderMode::Dvr)
            });
            let max = lumivox_tests::max_abs_diff(&gpu.linear, &cpu);
            let covered = cpu.iter().filter(|p| p[3] > 0.05).count();
            println!(
                "{mode:?} adaptive {adaptive_steps}: max |GPU − twin| {max:.2e}, {covered} pixels covered"
            );
            assert!((100..1500).contains(&covered), "{covered} of 1600");
            assert!(max < 2e-3, "{mode:?} adaptive {adaptive_steps}: {max}");
        }
    }
}

/// Lit DVR of a multiresolution volume whose blocks carry precomputed gradients:
/// the GPU reads the gradient atlas (intrablock and interblock, as the values)
/// against the twin's lumivox_multires::Atlas::sample_gradient. Measured on
/// llvmpipe (Mesa 22.3.6): 1.0e-6 intrablock, 1.6e-6 maximum distance (the bound
/// is the unlit twin test's); on-the-fly gradients differ by 0.18 and 0.084.
#[test]
fn gpu_lit_multires_with_stored_gradients_equals_the_twin() {
    let case = twin_case_of(false, build_with_gradients);
    assert!(case.plan.atlas.gradients.is_some());
    assert!(case.gv.multires_gradients().is_some());
    let size = 40;
    for mode in [
        BlockInterpolation::Intrablock,
        BlockInterpolation::MaximumDistance,
    ] {
        let mut settings = RenderSettings {
            jitter: false,
            skip: false,
            background: [0.0; 4],
            multires: lumivox::multires::MultiresSampling {
                interpolation: mode,
                adaptive_steps: 1,
            },
            ..Default::default()
        };
        settings.lighting.shading = lumivox::Shading::Phong;
        settings.lighting.precomputed_gradients = true;
        let variant = lumivox::passes::raycast::RaycastVariant::lighting(&settings);
        assert_eq!(variant.gradient, 2, "the precomputed-gradient kernel");
        let gpu = case.gpu(&settings, size);
        let cpu = case.with_twin(&settings, size, |inp| {
            lumivox_reference::raycast::render(inp, lumivox::RenderMode::Dvr)
        });
        let max = lumivox_tests::max_abs_diff(&gpu.linear, &cpu);
        // The same frame with on-the-fly gradients differs: the atlas lit it.
        settings.lighting.precomputed_gradients = false;
        let fly = case.gpu(&settings, size);
        let apart = lumivox_tests::max_abs_diff(&gpu.linear, &fly.linear);
        println!(
            "{mode:?} with stored gradients: max |GPU − twin| {max:.2e}; \
             stored vs on the fly {apart:.2e}"
        );
        assert!(max < 2e-3, "{mode:?}: {max}");
        assert!(apart > 1e-2, "{mode:?}: {apart}");
    }
}

/// DVR of an atlas with replicated samples (one fetch, whatever the interpolation
/// setting) against the twin (lumivox_multires::Atlas::sample of that atlas).
/// Measured on llvmpipe (Mesa 22.3.6): 1.9e-6; the bound 2e-3 is the one of the
/// packed atlas's twin test (16-bit texels, hardware filtering).
#[test]
fn gpu_replicated_multires_dvr_equals_the_twin() {
    let case = twin_case_with(true);
    assert!(case.gv.multires.as_ref().unwrap().replicated_samples);
    let settings = RenderSettings {
        jitter: false,
        skip: false,
        background: [0.0; 4],
        ..Default::default()
    };
    let size = 40;
    let gpu = case.gpu(&settings, size);
    let cpu = case.with_twin(&settings, size, |inp| {
        lumivox_reference::raycast::render(inp, lumivox::RenderMode::Dvr)
    });
    let max = lumivox_tests::max_abs_diff(&gpu.linear, &cpu);
    let covered = cpu.iter().filter(|p| p[3] > 0.05).count();
    println!("replicated samples: max |GPU − twin| {max:.2e}, {covered} pixels covered");
    assert!((100..1500).contains(&covered), "{covered} of 1600");
    assert!(max < 2e-3, "{max}");
}

/// The local-ambient-occlusion map built from a multiresolution volume against the
/// twin's, built from the same atlas.
#[test]
fn lao_map_of_a_multires_volume_equals_the_twin() {
    use lumivox::{AmbientOcclusion, Lighting, LocalOcclusion, Shading};
    let case = twin_case();
    let lao = LocalOcclusion {
        directions: 8,
        samples: 8,
        radius_voxels: 6.0,
        ..LocalOcclusion::default()
    };
    let settings = RenderSettings {
        jitter: false,
        skip: false,
        lighting: Lighting {
            shading: Shading::None,
            ambient_occlusion: AmbientOcclusion::Lao,
            lao,
            ..Lighting::default()
        },
        ..Default::default()
    };
    let frame = case.gpu(&settings, 32);
    assert!(frame.linear.iter().any(|p| p[3] > 0.1));
    let gpu_map = renderer().read_lao_map(gpu()).unwrap();
    let u = lumivox::Renderer::lao_uniforms(&case.gv, &case.tf, &settings, 0, lao.directions);
    let cpu_map = case.with_twin(&settings, 32, |inp| {
        lumivox_reference::occlusion::lao_map(inp, &u, None)
    });
    let max = lumivox_tests::max_abs_diff(&gpu_map, &cpu_map);
    println!("LAO map on multires: max |GPU − twin| {max:.2e}");
    assert!(max < 2e-3, "{max}");
}

/// A brick store of the procedural volume, 4160 voxels along x (more than
/// llvmpipe's 3D texture limit of 4096), written block by block and read back only
/// at the levels a 1 MB budget selects: it renders within the budget and equals the
/// twin sampling the same atlas.
#[test]
fn a_brick_store_wider_than_the_texture_limit_renders_within_its_budget() {
    use lumivox::multires::store::{BrickStore, Compression, write_procedural};
    let dims = [4160, 32, 32];
    let dir = std::env::temp_dir().join(format!("lumivox-wide-store-{}", std::process::id()));
    write_procedural(
        &dir,
        dims,
        &|x, y, z| lumivox::volume::synthetic::fine_detail(dims, x, y, z),
        Compression::Lz4,
        &|_, _| {},
    )
    .unwrap();
    let (multires, store) = BrickStore::open(&dir).unwrap();
    let ctx = gpu();
    let max_dim = ctx.device.limits().max_texture_dimension_3d;
    if max_dim < dims[0] {
        let plain = lumivox_tests::volume_from_fn(dims, |x, y, z| {
            lumivox::volume::synthetic::fine_detail(dims, x, y, z) as f32
        });
        // As a 3D texture the plain volume is refused with the limit in the
        // message (slice pairs, a 2D array, take it within the 2D limit).
        let e = GpuVolume::upload_with_layout(
            ctx,
            &plain,
            lumivox::bricks::DEFAULT_BRICK_SIZE,
            lumivox::VolumeLayout::Texture3d,
        )
        .unwrap_err();
        assert!(e.to_string().contains(&max_dim.to_string()), "{e}");
    }
    let tf = TransferFunction::from_json(
        r#"{"points": [[0, 0,0,0,0], [0.25, 0.2,0.5,1,0], [0.5, 1,0.8,0.3,0.4], [1, 1,1,1,0.9]]}"#,
    )
    .unwrap();
    let budget = 1 << 20;
    let plan = lumivox::multires::plan_for_tf_from(
        &multires,
        &store,
        &tf,
        ValueRange::Data,
        budget,
        max_dim,
    )
    .unwrap();
    assert!(store.bytes_read() > 0 && store.bytes_read() < budget);
    let gv = GpuVolume::upload_multires(ctx, &multires, &plan).unwrap();
    assert!(gv.multires.as_ref().unwrap().gpu_bytes <= budget);
    std::fs::remove_dir_all(&dir).unwrap();
    // Orthographic, down z, onto a stretch of 80 voxels at the middle of x.
    let case = TwinCase {
        tf,
        camera: Camera {
            projection: Projection::Orthographic { height: 0.012 },
            eye: Vec3::new(0.0, 0.0, 1.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            near: 0.1,
        },
        multires,
        plan,
        gv,
    };
    let settings = RenderSettings {
        jitter: false,
        skip: false,
        background: [0.0; 4],
        ..Default::default()
    };
    let size = 48;
    let gpu_frame = case.gpu(&settings, size);
    let cpu = case.with_twin(&settings, size, |inp| {
        lumivox_reference::raycast::render(inp, lumivox::RenderMode::Dvr)
    });
    let covered = cpu.iter().filter(|p| p[3] > 0.05).count();
    let max = lumivox_tests::max_abs_diff(&gpu_frame.linear, &cpu);
    println!("store {dims:?} at 1 MB: {covered} pixels covered, max |GPU − twin| {max:.2e}");
    assert!((150..2000).contains(&covered), "{covered} of 2304");
    save(&gpu_frame, "wide_store.png");
    assert!(max < 2e-3, "{max}");
}

/// Streamed in small updates, the lit chest's first frame is the all-means atlas's
/// and its complete frame the packed plan's: the same samples at other atlas
/// positions. Measured on llvmpipe (Mesa 22.3.6): 1.2e-7 (bound 1e-4) and 5.1e-4 (bound:
/// twice one TF entry step, 4.9e-3, as the nearest entry flips where a scalar rounds
/// the other way);
/// first vs complete mean ΔE 3.48 (bound > 1); with light caches left stale the
/// complete frame differs by 0.43.
#[test]
fn a_streamed_volume_starts_at_block_means_and_ends_equal_to_the_packed_plan() {
    let volume = lumivox::assets::default_volume().unwrap();
    stream_against_packed(build(&volume), "stream");
}

/// The same with precomputed gradients in the blocks: they stream with the
/// values into the gradient atlas, which lights every frame. Measured on llvmpipe
/// (Mesa 22.3.6): 0 and 2.7e-4 (same bounds as without gradients).
#[test]
fn stored_gradients_stream_with_their_blocks() {
    let volume = lumivox::assets::default_volume().unwrap();
    stream_against_packed(build_with_gradients(&volume), "stream_gradients");
}

fn stream_against_packed(m: MultiresVolume, name: &str) {
    use lumivox::multires::stream::StreamConfig;
    use lumivox::multires::{Atlas, Plan, Selection};
    // The lit default scene: its light caches must follow the arriving blocks.
    let (_, scene, tf, settings) = default_case();
    let full = plan_for_tf(&m, &tf, settings.value_range(), u64::MAX, 4096).unwrap();
    let plan = plan_for_tf(
        &m,
        &tf,
        settings.value_range(),
        full.selection.full_bytes / 8,
        4096,
    )
    .unwrap();
    let packed = |selection: Selection| {
        let atlas = Atlas::pack(&m, &selection, 4096).unwrap();
        let plan = Plan {
            selection,
            atlas,
            select_time: Default::default(),
            pack_time: Default::default(),
        };
        GpuVolume::upload_multires(gpu(), &m, &plan).unwrap()
    };
    let means = Selection {
        levels: plan.selection.levels.iter().map(|l| l.map(|_| 4)).collect(),
        ..plan.selection.clone()
    };
    let size = 160;
    let coarse_reference = render(&packed(means), &scene, &tf, &settings, size);
    let fine_reference = render(
        &packed(plan.selection.clone()),
        &scene,
        &tf,
        &settings,
        size,
    );

    let ctx = gpu();
    // Small updates, so that the volume arrives over several frames.
    let config = StreamConfig {
        upload_bytes_per_update: 256 << 10,
        ..Default::default()
    };
    let (mut gv, mut stream) = GpuVolume::stream_multires(
        ctx,
        &m,
        std::sync::Arc::new(m.clone()),
        plan.gpu_bytes() * 2,
        config,
    )
    .unwrap();
    assert!(gv.multires.as_ref().unwrap().gpu_bytes <= plan.gpu_bytes() * 2);
    assert_eq!(gv.multires_gradients(), m.gradients);
    stream.retarget(&mut gv, &plan.selection);
    let first = render(&gv, &scene, &tf, &settings, size);
    save(&first, &format!("{name}_first.png"));
    let mut frames = 1;
    let mut last = first.clone();
    while !stream.is_complete() {
        stream.update(ctx, &mut gv).unwrap();
        last = render(&gv, &scene, &tf, &settings, size);
        frames += 1;
        assert!(frames < 10_000, "the stream does not finish");
        if frames == 3 {
            save(&last, &format!("{name}_partial.png"));
        }
    }
    save(&last, &format!("{name}_complete.png"));
    let coarse = lumivox_tests::max_abs_diff(&first.linear, &coarse_reference.linear);
    let fine = lumivox_tests::max_abs_diff(&last.linear, &fine_reference.linear);
    let apart = mean_delta_e(&first, &last);
    println!(
        "{name}: streamed in {frames} frames ({:?}): first frame vs block means {coarse:.2e}, \
         complete vs packed {fine:.2e}; first vs complete mean ΔE {apart:.2}",
        stream.stats()
    );
    // The complete frame: the same samples at other atlas positions, equal but for
    // scalars that round to the neighbouring TF entry (a flip changes a·c by at most
    // twice one step). The first frame reads the same block means in both.
    let bound = 2.0 * lumivox_tests::tf_entry_step(&tf, &settings);
    assert!(frames > 3, "{frames}");
    assert!(coarse < 1e-4, "{coarse}");
    assert!(fine < bound, "{fine} (bound {bound})");
    assert!(
        apart > 1.0,
        "the means alone look like the selection: {apart}"
    );
}

/// Measured on llvmpipe (Mesa 22.3.6): max |streamed − packed| 1.9e-4 at 2 MB
/// (bound 4.9e-3, as for the in-memory stream).
#[test]
fn a_zarr_image_bricked_slab_by_slab_streams_like_the_volume_in_memory() {
    use lumivox::multires::BlockSource;
    use lumivox::multires::store::{BrickStore, Compression};
    use lumivox::multires::stream::StreamConfig;
    // The chest CT (a real scan) as OME-Zarr, bricked a slab at a time. OME-Zarr
    // has scale and translation only: the scan's axes flips are left out.
    let scan = lumivox::assets::default_volume().unwrap();
    let w = scan.world_from_voxel();
    let spacing = Vec3::new(
        w.x_axis.truncate().length(),
        w.y_axis.truncate().length(),
        w.z_axis.truncate().length(),
    );
    let volume = scan
        .with_world_from_voxel(lumivox::glam::Mat4::from_scale(spacing))
        .unwrap();
    let base = std::env::temp_dir().join(format!("lumivox-zarr-bricks-{}", std::process::id()));
    let (zarr, bricks) = (base.join("chest.zarr"), base.join("chest.bricks"));
    std::fs::create_dir_all(&base).unwrap();
    lumivox::volume::save(&volume, &zarr).unwrap();
    let written = lumivox::multires::zarr_to_store(
        &zarr,
        &Default::default(),
        &bricks,
        Compression::Zstd,
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(written.dims, volume.dims());
    let (stored, store) = BrickStore::open(&bricks).unwrap();
    let m = build(&volume);
    assert_eq!(stored.value_range, m.value_range);
    assert_eq!(stored.world_from_voxel, m.world_from_voxel);
    for (i, (a, b)) in stored.blocks.iter().zip(&m.blocks).enumerate() {
        assert_eq!(
            (a.mean, a.histogram, a.shown),
            (b.mean, b.histogram, b.shown),
            "block {i}"
        );
        if i % 97 == 0 {
            assert_eq!(
                store.level_values(i, 0).unwrap(),
                m.level_values(i, 0).unwrap()
            );
        }
    }
    // Streamed from the store: the complete frame equals the packed plan's.
    let scene = lumivox::assets::default_scene().unwrap();
    let tf = scene.transfer_function().unwrap();
    let settings = RenderSettings {
        jitter: false,
        ..scene.settings.clone()
    };
    let ctx = gpu();
    let budget = 2 << 20;
    let (mut gv, mut stream) = GpuVolume::stream_multires(
        ctx,
        &stored,
        std::sync::Arc::new(store),
        budget,
        StreamConfig::default(),
    )
    .unwrap();
    let selection = stream
        .retarget_tf(&mut gv, &stored, &tf, settings.value_range())
        .unwrap();
    assert!(gv.multires.as_ref().unwrap().gpu_bytes <= budget);
    while !stream.is_complete() {
        stream.update(ctx, &mut gv).unwrap();
        std::thread::yield_now();
    }
    let atlas = lumivox::multires::Atlas::pack(&m, &selection, 4096).unwrap();
    let plan = lumivox::multires::Plan {
        selection,
        atlas,
        select_time: Default::default(),
        pack_time: Default::default(),
    };
    let size = 128;
    let streamed = render(&gv, &scene, &tf, &settings, size);
    let packed = render(
        &GpuVolume::upload_multires(ctx, &m, &plan).unwrap(),
        &scene,
        &tf,
        &settings,
        size,
    );
    save(&streamed, "zarr_streamed_2MB.png");
    let max = lumivox_tests::max_abs_diff(&streamed.linear, &packed.linear);
    println!(
        "chest via Zarr at 2 MB: {:?}, reduction {:.1}:1, max |streamed − packed| {max:.2e}",
        stream.stats(),
        plan.selection.reduction()
    );
    // As in stream_against_packed: equal but for TF-entry roundings.
    let bound = 2.0 * lumivox_tests::tf_entry_step(&tf, &settings);
    assert!(max < bound, "{max} (bound {bound})");
    std::fs::remove_dir_all(&base).unwrap();
}
