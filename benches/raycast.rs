//! Ray casting throughput: DVR vs the fetch-only ceiling, dispatch plus wait.
//!
//! `cargo bench -p lumivox-benches` renders a 256³ synthetic volume at 512²,
//! 0.5-voxel steps, early termination and skipping off (so both kernels take the
//! same samples).
//! `LUMIVOX_BENCH_SMOKE=1` shrinks it to 48³ at 48² for a quick check.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lumivox::{
    Camera, GpuContext, GpuVolume, Preset, RenderMode, RenderSettings, RenderTarget, Renderer,
};

fn raycast(c: &mut Criterion) {
    let smoke = std::env::var("LUMIVOX_BENCH_SMOKE").is_ok_and(|v| v == "1");
    let (dims, size) = if smoke { (48, 48) } else { (256, 512) };
    let ctx = GpuContext::new().expect("a GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    let volume = lumivox::volume::synthetic::lobed_ball(dims);
    let gv = GpuVolume::upload(&ctx, &volume).expect("upload");
    let mut renderer = Renderer::new(&ctx).expect("renderer");
    renderer.prepare_all(&ctx).expect("pipelines");
    let mut target = RenderTarget::new(&ctx, size, size).expect("target");
    let camera = Camera::framing_unit_volume();
    let tf = Preset::Generic.transfer_function();
    let settings = RenderSettings {
        mode: RenderMode::Dvr,
        ert_threshold: 2.0,
        jitter: false,
        skip: false,
        ..Default::default()
    };

    let mut group = c.benchmark_group(format!("raycast_{dims}cubed_{size}px"));
    group.sample_size(10);
    group.throughput(Throughput::Elements(u64::from(size) * u64::from(size)));
    group.bench_function("dvr", |b| {
        b.iter(|| {
            renderer
                .render(&ctx, &gv, &tf, &camera, &settings, &mut target)
                .expect("render");
            ctx.wait_idle().expect("wait");
        })
    });
    group.bench_function("fetch_ceiling", |b| {
        b.iter(|| {
            renderer
                .render_fetch_ceiling(&ctx, &gv, &camera, &settings, &mut target)
                .expect("render");
            ctx.wait_idle().expect("wait");
        })
    });
    group.finish();
}

criterion_group!(benches, raycast);
criterion_main!(benches);
