//! Empty-space skipping on vs off, and iso shading forward vs deferred, on the
//! embedded chest CT (`ct-bone`, isovalue 150) at 512², 0.5-voxel steps, ERT 0.99.
//! `lumivox bench --suite skipping` and `--suite shading` print the same cases as
//! JSON with the ratios. `LUMIVOX_BENCH_SMOKE=1` renders at 48² for a quick check.

use criterion::{Criterion, criterion_group, criterion_main};
use lumivox::{
    GpuContext, GpuVolume, IsoSurface, Preset, RenderMode, RenderSettings, RenderTarget, Renderer,
    Scene,
};

fn skipping(c: &mut Criterion) {
    let smoke = std::env::var("LUMIVOX_BENCH_SMOKE").is_ok_and(|v| v == "1");
    let size = if smoke { 48 } else { 512 };
    let ctx = GpuContext::new().expect("a GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    let volume = lumivox::assets::default_volume().expect("the embedded chest CT");
    let gv = GpuVolume::upload(&ctx, &volume).expect("upload");
    let mut renderer = Renderer::new(&ctx).expect("renderer");
    renderer.prepare_all(&ctx).expect("pipelines");
    let mut target = RenderTarget::new(&ctx, size, size).expect("target");
    let camera = Scene::default().camera();
    let tf = Preset::CtBone.transfer_function();
    let dvr = |skip| RenderSettings {
        jitter: false,
        skip,
        ..Default::default()
    };
    let iso = |deferred| RenderSettings {
        mode: RenderMode::Iso,
        isosurfaces: IsoSurface::nested(&[150.0]),
        deferred_shading: deferred,
        ..dvr(true)
    };
    let cases = [
        ("dvr_skip_on", dvr(true)),
        ("dvr_skip_off", dvr(false)),
        ("iso_forward", iso(false)),
        ("iso_deferred", iso(true)),
    ];
    let mut group = c.benchmark_group(format!("chest_ct_{size}px"));
    group.sample_size(10);
    for (name, settings) in &cases {
        group.bench_function(*name, |b| {
            b.iter(|| {
                renderer
                    .render(&ctx, &gv, &tf, &camera, settings, &mut target)
                    .expect("render");
                ctx.wait_idle().expect("wait");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, skipping);
criterion_main!(benches);
