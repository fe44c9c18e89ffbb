//! Renders of the embedded chest CT at 128², compared with committed references by
//! mean CIE ΔE*ab. Bless with `LUMIVOX_BLESS=1 cargo test -p lumivox-tests --test image_references`.

use lumivox::{Frame, GpuVolume, Preset, RenderMode, RenderTarget, TransferFunction};
use lumivox_tests::{Tolerance, gpu, image_check, renderer};

/// Set on llvmpipe (Mesa 22.3.6, LLVM 15), where a rerun is bit-identical (ΔE 0).
/// The slack covers other drivers' texture-filtering precision (8-bit filter
/// weights on most GPUs move edges of thin bone by a pixel).
const TOLERANCE: Tolerance = Tolerance {
    mean_delta_e: 1.0,
    outlier_fraction: 0.01,
    outlier_delta_e: 10.0,
};

/// The default scene's settings without its lighting: the unshaded pipelines.
fn unlit_settings() -> lumivox::RenderSettings {
    lumivox::RenderSettings {
        lighting: lumivox::Lighting::default(),
        ..lumivox::assets::default_scene()
            .expect("default scene")
            .settings
    }
}

fn render_default(mode: RenderMode, tf: TransferFunction) -> Frame {
    render_default_with(mode, tf, Vec::new())
}

fn render_default_with(
    mode: RenderMode,
    tf: TransferFunction,
    isosurfaces: Vec<lumivox::IsoSurface>,
) -> Frame {
    render_default_settings(
        lumivox::RenderSettings {
            mode,
            isosurfaces,
            ..unlit_settings()
        },
        tf,
    )
}

fn render_default_settings(settings: lumivox::RenderSettings, tf: TransferFunction) -> Frame {
    let ctx = gpu();
    let scene = lumivox::assets::default_scene().expect("default scene");
    let volume = lumivox::assets::default_volume().expect("default volume");
    let gv = GpuVolume::upload(ctx, &volume).expect("upload");
    let mut target = RenderTarget::new(ctx, 128, 128).expect("target");
    renderer()
        .render_frame(ctx, &gv, &tf, &scene.camera(), &settings, &mut target)
        .expect("render")
}

fn check(name: &str, frame: &Frame) {
    let img = lumivox::output::display_image(frame);
    // A black or background-only picture must never pass as a match.
    let lit = frame
        .linear
        .iter()
        .filter(|p| p[0] + p[1] + p[2] > 0.2)
        .count();
    assert!(
        lit > frame.linear.len() / 20,
        "{name}: only {lit} lit pixels; the render is (nearly) empty"
    );
    image_check(name, &img, TOLERANCE);
}

#[test]
fn chest_dvr_skin_bone() {
    check(
        "chest_dvr_skin_bone",
        &render_default(RenderMode::Dvr, Preset::CtSkinBone.transfer_function()),
    );
}

#[test]
fn chest_dvr_bone() {
    check(
        "chest_dvr_bone",
        &render_default(RenderMode::Dvr, Preset::CtBone.transfer_function()),
    );
}

#[test]
fn chest_mip() {
    check(
        "chest_mip",
        &render_default(RenderMode::Mip, Preset::GreyRamp.transfer_function()),
    );
}

#[test]
fn chest_iso_nested() {
    check(
        "chest_iso_nested",
        &render_default_with(
            RenderMode::Iso,
            Preset::Generic.transfer_function(),
            lumivox::IsoSurface::nested(&[60.0, 150.0]),
        ),
    );
}

#[test]
fn chest_hybrid() {
    check(
        "chest_hybrid",
        &render_default_with(
            RenderMode::Hybrid,
            Preset::CtBone.transfer_function(),
            vec![lumivox::IsoSurface {
                value: 60.0,
                color: [0.9, 0.7, 0.6],
                opacity: 0.4,
            }],
        ),
    );
}

#[test]
fn chest_iso_deferred_curvature() {
    let settings = lumivox::RenderSettings {
        mode: RenderMode::Iso,
        isosurfaces: lumivox::IsoSurface::nested(&[150.0]),
        deferred_shading: true,
        curvature_color: true,
        ..unlit_settings()
    };
    check(
        "chest_iso_deferred_curvature",
        &render_default_settings(settings, Preset::Generic.transfer_function()),
    );
}

#[test]
fn chest_dvr_clipped() {
    let ctx = gpu();
    let scene = lumivox::assets::default_scene().expect("default scene");
    let volume = lumivox::assets::default_volume().expect("default volume");
    let gv = GpuVolume::upload(ctx, &volume).expect("upload");
    let mut target = RenderTarget::new(ctx, 128, 128).expect("target");
    let settings = lumivox::RenderSettings {
        clip_planes: vec![lumivox::ClipPlane {
            point: [0.0, 200.0, 0.0],
            normal: [0.0, 1.0, 0.0],
        }],
        crop: Some(lumivox::CropBox {
            min: [0.0, 0.0, 10.0],
            max: [256.0, 256.0, 120.0],
        }),
        ..unlit_settings()
    };
    let frame = renderer()
        .render_frame(
            ctx,
            &gv,
            &Preset::CtSkinBone.transfer_function(),
            &scene.camera(),
            &settings,
            &mut target,
        )
        .expect("render");
    check("chest_dvr_clipped", &frame);
}

/// The default scene as the README's first command renders it: Blinn–Phong with a
/// key light and a headlight, the key light's shadows from the shadow volume.
#[test]
fn chest_dvr_phong_shadow_volume() {
    let scene = lumivox::assets::default_scene().expect("default scene");
    check(
        "chest_dvr_phong_shadow_volume",
        &render_default_settings(scene.settings.clone(), scene.transfer_function().unwrap()),
    );
}

#[test]
fn chest_dvr_phong_deep_shadows() {
    let scene = lumivox::assets::default_scene().expect("default scene");
    let mut settings = scene.settings.clone();
    settings.lighting.shadows = lumivox::ShadowMode::Deep;
    check(
        "chest_dvr_phong_deep_shadows",
        &render_default_settings(settings, Preset::CtBone.transfer_function()),
    );
}

#[test]
fn chest_iso_phong_shadow_rays() {
    let mut settings = lumivox::RenderSettings {
        mode: RenderMode::Iso,
        isosurfaces: lumivox::IsoSurface::nested(&[150.0]),
        ..lumivox::assets::default_scene()
            .expect("default scene")
            .settings
    };
    settings.lighting.shadows = lumivox::ShadowMode::Rays;
    check(
        "chest_iso_phong_shadow_rays",
        &render_default_settings(settings, Preset::CtBone.transfer_function()),
    );
}

#[test]
fn a_different_picture_fails_the_check() {
    // The harness itself must be able to fail: bone vs skin+bone is far apart.
    let bone = lumivox::output::display_image(&render_default(
        RenderMode::Dvr,
        Preset::CtBone.transfer_function(),
    ));
    let skin = lumivox::output::display_image(&render_default(
        RenderMode::Dvr,
        Preset::CtSkinBone.transfer_function(),
    ));
    let de = lumivox_tests::delta_e(&bone, &skin);
    let mean = de.iter().sum::<f32>() / de.len() as f32;
    assert!(
        mean > TOLERANCE.mean_delta_e,
        "two different presets differ by only ΔE {mean}"
    );
}
