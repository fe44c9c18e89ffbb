//! Every dataset in `../shared/data` opens the way the explorer opens it (the
//! loader thread, raw files described by the name-guessed layout the raw dialog
//! offers) and its first look shows something. Renders go to
//! `target/explorer-ui/datasets/` to be looked at. Outside CI a missing folder is
//! reported and the test returns; under CI (`CI` set) it must be there.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use lumivox::volume::RawSidecar;
use lumivox::{Camera, GpuContext, RenderTarget, Renderer};
use lumivox_explorer::app::first_look;
use lumivox_explorer::loader::{LoadJob, Source, needs_raw_description};

fn data_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI must provide the shared datasets at {}",
        dir.display()
    );
    eprintln!("SKIPPED: no shared datasets at {}", dir.display());
    None
}

#[test]
fn every_shared_dataset_opens_with_a_visible_first_look() {
    let Some(dir) = data_dir() else { return };
    let ctx = Arc::new(GpuContext::new().expect("a GPU adapter (lavapipe in CI)"));
    let mut renderer = Renderer::new(&ctx).unwrap();
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/explorer-ui/datasets");
    std::fs::create_dir_all(&out).unwrap();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !matches!(n.as_str(), "README.md" | "SHA256SUMS"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "only {names:?}");
    for name in names {
        let mut path = dir.join(&name);
        if path.is_dir() && path.join("frogtissue.mhd").is_file() {
            path = path.join("frogtissue.mhd");
        }
        let source = if needs_raw_description(&path) {
            let mut sidecar = RawSidecar::guess_from_name(&name)
                .unwrap_or_else(|| panic!("{name}: the raw dialog would start empty"));
            if name.starts_with("lidc") {
                sidecar.spacing = [1.40625, 1.40625, 2.5];
            }
            Source::Raw { path, sidecar }
        } else {
            Source::Path(path)
        };
        let dataset = LoadJob::start(Arc::clone(&ctx), source)
            .wait()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (settings, tf) = first_look(&dataset);
        let mut target = RenderTarget::new(&ctx, 160, 160).unwrap();
        let frame = renderer
            .render_frame(
                &ctx,
                &dataset.gpu,
                &tf,
                &Camera::framing_unit_volume(),
                &settings,
                &mut target,
            )
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        lumivox::output::save_png(&frame, out.join(format!("{name}.png"))).unwrap();
        let bg = settings.background;
        let shown = frame
            .linear
            .iter()
            .filter(|p| (0..3).map(|k| (p[k] - bg[k]).abs()).sum::<f32>() > 0.05)
            .count();
        let share = shown as f64 / frame.linear.len() as f64;
        // lavapipe, 160²: the least is the MR phantom, a 6-slice disc seen nearly
        // edge-on (1.8 %); the CTs cover 16–20 %.
        assert!(
            share > 0.01,
            "{name}: the first look shows {:.1} %",
            share * 100.0
        );
        eprintln!(
            "{name}: {:.0} % of the image, loaded in {:.0} ms",
            share * 100.0,
            dataset.load_ms
        );
    }
}
