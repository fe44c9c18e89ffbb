//! `lumivox info VOLUME`

use std::path::PathBuf;

use anyhow::Result;
use lumivox::volume::{Histogram, ValueRange, ValueStats, ValueSummary};

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The volume (no argument: the embedded chest CT).
    pub volume: Option<PathBuf>,
    #[command(flatten)]
    pub load: crate::load_args::LoadArgs,
}

/// Anatomical letter of the world direction an axis points to (RAS+ world).
fn axis_code(v: glam::Vec3) -> String {
    let i = v
        .abs()
        .to_array()
        .into_iter()
        .enumerate()
        .fold((0, 0.0f32), |b, (i, x)| if x > b.1 { (i, x) } else { b })
        .0;
    let positive = v[i] >= 0.0;
    match (i, positive) {
        (0, true) => "R",
        (0, false) => "L",
        (1, true) => "A",
        (1, false) => "P",
        (2, true) => "S",
        _ => "I",
    }
    .into()
}

pub fn run(args: InfoArgs) -> Result<()> {
    let (volume, name) = match &args.volume {
        Some(p) => (
            lumivox::volume::load_with(p, &args.load.options())?,
            p.display().to_string(),
        ),
        None => (
            lumivox::assets::default_volume()?,
            lumivox::assets::DEFAULT_VOLUME_NAME.into(),
        ),
    };
    let [nx, ny, nz] = volume.dims();
    let sp = volume.spacing();
    let ex = volume.extent();
    let o = volume.origin();
    let d = volume.direction();
    println!("file:        {name}");
    if let Some(format) = args
        .volume
        .as_ref()
        .and_then(|p| p.file_name())
        .and_then(|n| lumivox::volume::Format::from_name(&n.to_string_lossy()))
    {
        println!("format:      {}", format.name());
    } else if args.volume.as_ref().is_some_and(|p| p.is_dir()) {
        println!("format:      DICOM series (folder)");
    } else if args.volume.is_none() {
        println!("format:      raw + JSON sidecar (embedded)");
    }
    println!(
        "dims:        {nx} x {ny} x {nz}  ({} voxels)",
        volume.voxel_count()
    );
    println!("type:        {}", volume.voxel_type().name());
    if volume.components() > 1 || volume.kind() != lumivox::volume::VolumeKind::Scalar {
        println!(
            "kind:        {} ({} component(s) per voxel)",
            volume.kind().name(),
            volume.components()
        );
    }
    if volume.kind() == lumivox::volume::VolumeKind::Labels {
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..volume.voxel_count() {
            seen.insert(volume.data().get_f64(i) as i64);
        }
        let list: Vec<String> = seen.iter().take(40).map(i64::to_string).collect();
        println!(
            "labels:      {} distinct: {}{}",
            seen.len(),
            list.join(" "),
            if seen.len() > 40 { " …" } else { "" }
        );
    }
    println!("spacing:     {} x {} x {}", sp.x, sp.y, sp.z);
    println!("extent:      {:.2} x {:.2} x {:.2}", ex.x, ex.y, ex.z);
    println!("origin:      ({}, {}, {})", o.x, o.y, o.z);
    println!(
        "orientation: {}{}{} (i, j, k towards, if world is RAS+)",
        axis_code(d.x_axis),
        axis_code(d.y_axis),
        axis_code(d.z_axis)
    );
    let m = volume.world_from_voxel();
    println!("world_from_voxel:");
    for r in 0..3 {
        let row = m.row(r);
        println!(
            "  [{:10.4} {:10.4} {:10.4} {:12.4}]",
            row.x, row.y, row.z, row.w
        );
    }
    let stats = ValueStats::of(&volume);
    let [lo, hi] = volume.normalization_range(ValueRange::Default);
    println!(
        "range:       {} .. {}  (normalised over {lo} .. {hi} by default)",
        stats.min, stats.max
    );
    println!(
        "values:      mean {:.3}, std {:.3}, p1 {:.3}, median {:.3}, p99 {:.3}",
        stats.mean, stats.std_dev, stats.p01, stats.p50, stats.p99
    );
    let auto = ValueRange::AUTO.resolve(&ValueSummary::of(&volume));
    println!(
        "auto range:  {:.3} .. {:.3}  (--range auto: 0.5th to 99.5th percentile)",
        auto[0], auto[1]
    );
    if stats.non_finite > 0 {
        println!(
            "non-finite:  {} voxels (NaN/Inf; rendered as the range ends)",
            stats.non_finite
        );
    }
    let hist = Histogram::of(&volume, 16);
    let peak = hist.counts.iter().copied().max().unwrap_or(1).max(1) as f64;
    let width = (hist.hi - hist.lo) / hist.counts.len() as f64;
    println!("histogram (log scale):");
    for (i, &c) in hist.counts.iter().enumerate() {
        let bar = if c == 0 {
            0
        } else {
            (((c as f64).ln_1p() / peak.ln_1p()) * 40.0).round() as usize
        };
        println!(
            "  {:>12.2} .. {:<12.2} {:>10}  {}",
            hist.lo + width * i as f64,
            hist.lo + width * (i + 1) as f64,
            c,
            "#".repeat(bar)
        );
    }
    Ok(())
}
