//! Scattering on the embedded chest CT at 512², 0.5-voxel steps: a path-traced
//! frame (one sample per pixel) with single and with multiple scattering in the sky
//! beside an unshaded DVR frame; the light map's rebuild (after a light move) and a
//! frame reading it; a Monte-Carlo iso frame with 8 secondary rays.
//! `lumivox bench --suite scattering` prints the full cases on bonsai as JSON with
//! the ratios, the time to a noise level and the approximations' error table.
//! `LUMIVOX_BENCH_SMOKE=1` uses the 32³ shadow test scene at 48² for a quick check.

use criterion::{Criterion, criterion_group, criterion_main};
use lumivox::environment::PreparedEnvironment;
use lumivox::path_tracing::{Illumination, PathTracing};
use lumivox::{
    GpuContext, GpuVolume, IsoSurface, Light, Lighting, RenderMode, RenderSettings, RenderTarget,
    Renderer, Sky,
};

fn scattering(c: &mut Criterion) {
    let smoke = std::env::var("LUMIVOX_BENCH_SMOKE").is_ok_and(|v| v == "1");
    let size = if smoke { 48 } else { 512 };
    let ctx = GpuContext::new().expect("a GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    let scene = lumivox::assets::default_scene().expect("the default scene");
    let (volume, tf, iso) = if smoke {
        (
            lumivox::shadow_scene::volume(32),
            lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.9),
            0.5,
        )
    } else {
        (
            lumivox::assets::default_volume().expect("the embedded chest CT"),
            scene.transfer_function().expect("the default TF"),
            60.0,
        )
    };
    let gv = GpuVolume::upload(&ctx, &volume).expect("upload");
    let mut renderer = Renderer::new(&ctx).expect("renderer");
    let sky = PreparedEnvironment::new(&Sky::default().render(256, 128));
    renderer.set_environment(&ctx, &sky).expect("environment");
    let mut target = RenderTarget::new(&ctx, size, size).expect("target");
    let camera = scene.camera();
    let base = |light: [f32; 3]| RenderSettings {
        jitter: false,
        lighting: Lighting {
            lights: vec![Light::directional(light)],
            ..Lighting::default()
        },
        ..Default::default()
    };
    let path_traced = |max_bounces| {
        let mut s = base([1.0, 0.5, -1.0]);
        s.illumination = Illumination::Pathtrace;
        s.path_tracing = PathTracing {
            max_bounces,
            ..PathTracing::default()
        };
        s.lighting.environment.enabled = true;
        s
    };
    let light_map = |light| RenderSettings {
        illumination: Illumination::Lightmap,
        ..base(light)
    };
    let mut mc_iso = base([1.0, 0.5, -1.0]);
    mc_iso.mode = RenderMode::Iso;
    mc_iso.isosurfaces = vec![IsoSurface {
        value: iso,
        color: [0.9, 0.85, 0.8],
        opacity: 1.0,
    }];
    mc_iso.illumination = Illumination::McIso;
    mc_iso.lighting.environment.enabled = true;
    let mut frame = |renderer: &mut Renderer, s: &RenderSettings| {
        renderer
            .render(&ctx, &gv, &tf, &camera, s, &mut target)
            .expect("render");
        ctx.wait_idle().expect("wait");
    };
    let name = if smoke { "shadow_scene" } else { "chest_ct" };
    let mut group = c.benchmark_group(format!("{name}_scattering_{size}px"));
    group.sample_size(10);
    for (name, s) in [
        ("dvr_unshaded", base([1.0, 0.5, -1.0])),
        ("pathtrace_single_1spp", path_traced(1)),
        ("pathtrace_multiple_sky_1spp", path_traced(64)),
        ("light_map_frame", light_map([1.0, 0.5, -1.0])),
        ("mc_iso_8_secondary", mc_iso.clone()),
    ] {
        group.bench_function(name, |b| b.iter(|| frame(&mut renderer, &s)));
    }
    let mut k = 0u32;
    group.bench_function("light_map_move", |b| {
        b.iter(|| {
            k += 1;
            let x = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            frame(&mut renderer, &light_map([x, 0.5, -1.0]));
        })
    });
    group.finish();
}

criterion_group!(benches, scattering);
criterion_main!(benches);
