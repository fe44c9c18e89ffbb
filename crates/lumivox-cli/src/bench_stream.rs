//! `lumivox bench --suite streaming`: a brick store streamed into a fixed atlas
//! (`lumivox::VolumeStream`). The procedural fine-detail volume of `--dims`³ voxels
//! (default 256; 512 for the docs) is written as a store once per compression
//! (none, lz4, zstd) in a temporary directory, then streamed under a 64 MB budget
//! with `--size`² frames. One JSON object per compression:
//! - `store_mb`, `write_s`: the level files and the time to write them;
//! - `first_frame_ms`: from the selection to the first frame, which shows block
//!   means and reads nothing;
//! - `complete_s`, `disk_mb_per_s`, `texel_mb_per_s`, `blocks_per_s`,
//!   `update_ms` (median, max over the updates that placed blocks): updates in a
//!   loop (no frames between them) until
//!   every selected level is shown; the store was just written, so its reads come
//!   from the page cache;
//! - `first_tf_unmet`, `back_to_first_tf_unmet`, `back_to_first_tf_reads`: the
//!   blocks waiting for their level right after the first selection; after a
//!   second TF streamed to completion and the first selected again, those still
//!   waiting (the rest the LRU cache shows at once) and the levels read again.

use std::time::Instant;

use anyhow::Result;
use lumivox::multires::store::{BrickStore, Compression, write_procedural};
use lumivox::multires::stream::StreamConfig;
use lumivox::{
    Camera, GpuContext, GpuVolume, RenderSettings, RenderTarget, Renderer, TransferFunction,
};
use serde_json::json;

use crate::bench::{BenchArgs, median, ms};

pub fn streaming(args: &BenchArgs) -> Result<()> {
    let n = args.dims;
    let dims = [n, n, n];
    let tfs = [
        TransferFunction::from_json(
            r#"{"points": [[0, 0,0,0,0], [0.25, 0.2,0.4,0.9,0], [0.45, 0.3,0.6,1,0.05],
                           [0.55, 1,0.7,0.3,0.3], [0.75, 1,0.9,0.6,0.6], [1, 1,1,1,0.9]]}"#,
        )?,
        TransferFunction::from_json(
            r#"{"points": [[0, 0,0,0,0], [0.1, 0.2,0.5,1,0.02], [0.3, 1,1,1,0.2], [1, 1,1,1,0.5]]}"#,
        )?,
    ];
    let budget = 64u64 << 20;
    let ctx = GpuContext::new()?;
    let mut renderer = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, args.size, args.size)?;
    let settings = RenderSettings {
        jitter: false,
        step_len_voxels: args.step,
        ..Default::default()
    };
    let camera = Camera::framing_unit_volume();
    let dir = std::env::temp_dir().join(format!("lumivox-bench-stream-{}", std::process::id()));
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let store_dir = dir.join(compression.to_string());
        let t = Instant::now();
        let bytes = write_procedural(
            &store_dir,
            dims,
            &|x, y, z| lumivox::volume::synthetic::fine_detail(dims, x, y, z),
            compression,
            &|_, _| {},
        )?;
        let write_s = t.elapsed().as_secs_f64();
        let (m, store) = BrickStore::open(&store_dir)?;
        let store = std::sync::Arc::new(store);
        let (mut gv, mut stream) =
            GpuVolume::stream_multires(&ctx, &m, store.clone(), budget, StreamConfig::default())?;
        let t = Instant::now();
        let selection = stream.retarget_tf(&mut gv, &m, &tfs[0], settings.value_range())?;
        renderer.render_frame(&ctx, &gv, &tfs[0], &camera, &settings, &mut target)?;
        let first_frame = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut updates = Vec::new();
        let first_unmet = stream.unmet();
        while !stream.is_complete() {
            let u = Instant::now();
            let frame = stream.update(&ctx, &mut gv)?;
            ctx.wait_idle()?;
            if frame.blocks_uploaded > 0 {
                updates.push(u.elapsed().as_secs_f64());
            }
        }
        let complete = t.elapsed().as_secs_f64().max(1e-9);
        let stats = stream.stats();
        let max_update = updates.iter().copied().fold(0.0, f64::max);
        let mb = |b: u64| b as f64 / 1048576.0;
        let disk = store.bytes_read();
        // The second TF, then back to the first.
        stream.retarget_tf(&mut gv, &m, &tfs[1], settings.value_range())?;
        while !stream.is_complete() {
            stream.update(&ctx, &mut gv)?;
        }
        let loaded = stream.stats().blocks_loaded;
        stream.retarget_tf(&mut gv, &m, &tfs[0], settings.value_range())?;
        let back_unmet = stream.unmet();
        while !stream.is_complete() {
            stream.update(&ctx, &mut gv)?;
        }
        println!(
            "{}",
            json!({"suite": "streaming", "dims": dims, "compression": compression.to_string(),
                   "store_mb": (mb(bytes) * 10.0).round() / 10.0, "write_s": (write_s * 100.0).round() / 100.0,
                   "budget_bytes": budget, "atlas_pages": stream.capacity_pages(),
                   "reduction": (selection.reduction() * 10.0).round() / 10.0,
                   "first_frame_ms": ms(first_frame), "complete_s": (complete * 1000.0).round() / 1000.0,
                   "levels": stats.blocks_uploaded, "disk_mb": (mb(disk) * 10.0).round() / 10.0,
                   "disk_mb_per_s": (mb(disk) / complete).round(),
                   "texel_mb_per_s": (mb(stats.bytes_loaded) / complete).round(),
                   "blocks_per_s": (stats.blocks_uploaded as f64 / complete).round(),
                   "update_ms_median": if updates.is_empty() { 0.0 } else { ms(median(&mut updates.clone())) },
                   "update_ms_max": ms(max_update), "updates": updates.len(),
                   "first_tf_unmet": first_unmet, "back_to_first_tf_unmet": back_unmet,
                   "back_to_first_tf_reads": stream.stats().blocks_loaded - loaded,
                   "evictions": stream.stats().evictions, "size": args.size})
        );
        drop((gv, stream));
        std::fs::remove_dir_all(&store_dir)?;
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
