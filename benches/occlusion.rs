//! Local ambient occlusion on the embedded chest CT at 512², 0.5-voxel steps: the
//! whole half-resolution map for K = 8 (rebuilt every iteration), a progressive
//! frame (one direction of a map blended in, then the frame), and frames reading a
//! complete map against the same frames without it. Global light propagation: the
//! update after a light move (half-resolution segments and SVR, one in-scattering
//! direction), and frames reading complete maps. `lumivox bench --suite occlusion`
//! and `--suite global` print the full-resolution cases on bonsai as JSON with the
//! ratios.
//! `LUMIVOX_BENCH_SMOKE=1` uses the 32³ shadow test scene at 48² for a quick check.

use criterion::{Criterion, criterion_group, criterion_main};
use lumivox::{
    AmbientOcclusion, GlobalLight, GpuContext, GpuVolume, Light, Lighting, LocalOcclusion,
    RenderSettings, RenderTarget, Renderer, Shading,
};

fn occlusion(c: &mut Criterion) {
    let smoke = std::env::var("LUMIVOX_BENCH_SMOKE").is_ok_and(|v| v == "1");
    let size = if smoke { 48 } else { 512 };
    let ctx = GpuContext::new().expect("a GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    let scene = lumivox::assets::default_scene().expect("the default scene");
    let (volume, tf) = if smoke {
        (
            lumivox::shadow_scene::volume(32),
            lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.9),
        )
    } else {
        (
            lumivox::assets::default_volume().expect("the embedded chest CT"),
            scene.transfer_function().expect("the default TF"),
        )
    };
    let gv = GpuVolume::upload(&ctx, &volume).expect("upload");
    let mut renderer = Renderer::new(&ctx).expect("renderer");
    let mut target = RenderTarget::new(&ctx, size, size).expect("target");
    let camera = scene.camera();
    let settings = |shading, lao: Option<LocalOcclusion>| RenderSettings {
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
    };
    let half = LocalOcclusion {
        directions: 8,
        half_resolution: true,
        ..LocalOcclusion::default()
    };
    let mut frame = |renderer: &mut Renderer, s: &RenderSettings| {
        renderer
            .render(&ctx, &gv, &tf, &camera, s, &mut target)
            .expect("render");
        ctx.wait_idle().expect("wait");
    };
    let name = if smoke { "shadow_scene" } else { "chest_ct" };
    let mut group = c.benchmark_group(format!("{name}_occlusion_{size}px"));
    group.sample_size(10);
    let mut k = 0u32;
    group.bench_function("lao_map_k8_half_build", |b| {
        b.iter(|| {
            // A new radius each time: the map is rebuilt.
            k += 1;
            let lao = LocalOcclusion {
                radius_voxels: 16.0 + 0.01 * (k % 2) as f32,
                ..half
            };
            frame(&mut renderer, &settings(Shading::None, Some(lao)));
        })
    });
    group.bench_function("lao_progressive_frame", |b| {
        b.iter(|| {
            // A 64-direction progressive map, one direction per frame; restarted
            // (with another radius) when complete.
            let complete = renderer.lao_progress().is_some_and(|p| p.complete());
            if complete {
                k += 1;
            }
            let lao = LocalOcclusion {
                directions: 64,
                progressive: true,
                radius_voxels: 16.0 + 0.01 * (k % 2) as f32,
                ..half
            };
            frame(&mut renderer, &settings(Shading::None, Some(lao)));
        })
    });
    for (name, s) in [
        ("unshaded", settings(Shading::None, None)),
        ("lao_static", settings(Shading::None, Some(half))),
        ("phong", settings(Shading::Phong, None)),
        ("phong_lao_static", settings(Shading::Phong, Some(half))),
    ] {
        group.bench_function(name, |b| b.iter(|| frame(&mut renderer, &s)));
    }
    let global_settings = |light: [f32; 3], global: GlobalLight| {
        let mut s = settings(Shading::None, None);
        s.lighting.lights = vec![Light::directional(light)];
        s.lighting.global_light = global;
        s
    };
    let global = GlobalLight {
        enabled: true,
        half_resolution: true,
        directions: 1,
        ..GlobalLight::default()
    };
    group.bench_function("global_light_move_half", |b| {
        b.iter(|| {
            // The light alternates between two directions: everything is rebuilt.
            k += 1;
            let x = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            frame(&mut renderer, &global_settings([x, -0.6, -1.0], global));
        })
    });
    let static_global = global_settings([1.0, -0.6, -1.0], global);
    group.bench_function("global_light_static_half", |b| {
        b.iter(|| frame(&mut renderer, &static_global))
    });
    group.finish();
}

criterion_group!(benches, occlusion);
criterion_main!(benches);
