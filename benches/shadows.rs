//! Light interaction on the embedded chest CT at 512², 0.5-voxel steps: unshaded
//! DVR, Blinn–Phong with on-the-fly and precomputed gradients, and every shadow mode
//! with a static light (caches reused) and, for the cached modes, a light that moves
//! every frame (caches rebuilt). `lumivox bench --suite shadows` prints the same
//! cases as JSON with the ratios. `LUMIVOX_BENCH_SMOKE=1` renders at 48² for a quick
//! check.

use criterion::{Criterion, criterion_group, criterion_main};
use lumivox::{
    GpuContext, GpuVolume, Light, Lighting, RenderSettings, RenderTarget, Renderer, Shading,
    ShadowMode,
};

fn shadows(c: &mut Criterion) {
    let smoke = std::env::var("LUMIVOX_BENCH_SMOKE").is_ok_and(|v| v == "1");
    let size = if smoke { 48 } else { 512 };
    let ctx = GpuContext::new().expect("a GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    let volume = lumivox::assets::default_volume().expect("the embedded chest CT");
    let scene = lumivox::assets::default_scene().expect("the default scene");
    let gv = GpuVolume::upload(&ctx, &volume).expect("upload");
    let mut renderer = Renderer::new(&ctx).expect("renderer");
    let mut target = RenderTarget::new(&ctx, size, size).expect("target");
    let camera = scene.camera();
    let tf = scene.transfer_function().expect("the default TF");
    let light = |k: u32| Light::directional([-0.4 + 0.03 * (k % 2) as f32, -1.0, -0.6]);
    let settings = |shading, precomputed, shadows| RenderSettings {
        jitter: false,
        lighting: Lighting {
            shading,
            precomputed_gradients: precomputed,
            shadows,
            lights: vec![light(0)],
            ..Lighting::default()
        },
        ..Default::default()
    };
    let mut cases = vec![
        ("unshaded", settings(Shading::None, false, ShadowMode::None)),
        (
            "phong_central",
            settings(Shading::Phong, false, ShadowMode::None),
        ),
        (
            "phong_precomputed",
            settings(Shading::Phong, true, ShadowMode::None),
        ),
    ];
    for mode in &ShadowMode::ALL[1..] {
        cases.push((mode.name(), settings(Shading::Phong, true, *mode)));
    }
    let mut group = c.benchmark_group(format!("chest_ct_lighting_{size}px"));
    group.sample_size(10);
    for (name, s) in &cases {
        group.bench_function(format!("{name}_static"), |b| {
            b.iter(|| {
                renderer
                    .render(&ctx, &gv, &tf, &camera, s, &mut target)
                    .expect("render");
                ctx.wait_idle().expect("wait");
            })
        });
        if s.lighting.shadows.is_cached() {
            let mut k = 0;
            group.bench_function(format!("{name}_moving"), |b| {
                b.iter(|| {
                    k += 1;
                    let mut moving = s.clone();
                    moving.lighting.lights = vec![light(k)];
                    renderer
                        .render(&ctx, &gv, &tf, &camera, &moving, &mut target)
                        .expect("render");
                    ctx.wait_idle().expect("wait");
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, shadows);
criterion_main!(benches);
