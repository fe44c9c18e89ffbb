//! Opening data off the UI thread.
//!
//! A [`LoadJob`] reads and decodes a volume (or a scene file and its volume) on a
//! thread of its own, summarises its values and uploads it to the shared device,
//! reporting each stage. A brick store (or a scene naming one) is opened for
//! streaming under the job's GPU budget: its summaries are read, and its blocks
//! then arrive frame by frame ([`StreamedStore`]); the UI polls it every frame and shows a progress bar. An
//! error, or even a panic in a loader, comes back as a message for the error
//! dialog: the window keeps running and the volume shown before stays.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::Context as _;
use lumivox::volume::load::raw::find_sidecar;
use lumivox::volume::{Format, RawSidecar, VoxelType};
use lumivox::{GpuContext, GpuVolume, Scene, Volume};

/// What to open.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// The chest CT embedded in the binary.
    Embedded,
    /// A volume file, a DICOM folder, a Zarr hierarchy or a scene JSON.
    Path(PathBuf),
    /// A raw file without a sidecar, read as the user described it.
    Raw { path: PathBuf, sidecar: RawSidecar },
}

impl Source {
    pub fn label(&self) -> String {
        match self {
            Self::Embedded => "embedded chest CT".into(),
            Self::Path(p) | Self::Raw { path: p, .. } => p.display().to_string(),
        }
    }

    /// The file or folder behind it, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Self::Embedded => None,
            Self::Path(p) | Self::Raw { path: p, .. } => Some(p),
        }
    }
}

/// Whether opening `path` needs the user to describe it first: a raw file with no
/// sidecar beside it.
pub fn needs_raw_description(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Format::from_name(&name) == Some(Format::Raw) && find_sidecar(path).is_none()
}

/// The GPU budget a brick store is streamed under unless the user sets one.
pub const DEFAULT_STREAM_BUDGET: u64 = 512 << 20;

/// A brick store streamed into the GPU: its block summaries and the stream.
#[derive(Debug)]
pub struct StreamedStore {
    pub multires: lumivox::multires::MultiresVolume,
    pub stream: lumivox::VolumeStream,
    pub budget: u64,
    /// The TF and value range the levels were last selected for.
    pub selected_for: Option<(lumivox::TransferFunction, lumivox::volume::ValueRange)>,
    /// The TF and range of the last frame, and since when they are unchanged: a
    /// TF being dragged is selected for once it rests.
    pub last_seen: Option<(
        (lumivox::TransferFunction, lumivox::volume::ValueRange),
        std::time::Instant,
    )>,
}

/// A volume on the GPU and what the UI shows of it.
#[derive(Debug)]
pub struct Dataset {
    pub source: Source,
    pub name: String,
    pub gpu: GpuVolume,
    pub dims: [u32; 3],
    pub voxel_type: VoxelType,
    pub spacing: [f32; 3],
    /// Signed data reaching −1000 and above +300: CT in Hounsfield units.
    pub hounsfield: bool,
    /// The scene it came with: a scene file's, or the embedded dataset's.
    pub scene: Option<Scene>,
    /// The volume's own file or folder (for a scene file, the one it names; `None`
    /// for the embedded dataset).
    pub volume_path: Option<PathBuf>,
    pub load_ms: f64,
    /// The voxels, for what is computed on the CPU (DAO's local histograms);
    /// `None` for a brick store.
    pub volume: Option<Arc<lumivox::Volume>>,
    /// A brick store's stream.
    pub streamed: Option<Box<StreamedStore>>,
}

#[derive(Debug, Clone)]
struct Progress {
    fraction: f32,
    stage: &'static str,
    /// Bytes of the file read so far, and its size (single-file formats).
    bytes: Option<(u64, u64)>,
}

/// A load in flight.
#[derive(Debug)]
pub struct LoadJob {
    pub source: Source,
    progress: Arc<Mutex<Progress>>,
    result: Receiver<Result<Dataset, String>>,
    started: Instant,
}

/// What polling a job found.
#[derive(Debug)]
pub enum Poll {
    Running {
        fraction: f32,
        stage: &'static str,
        bytes: Option<(u64, u64)>,
        seconds: f32,
    },
    Done(Box<Result<Dataset, String>>),
}

impl LoadJob {
    pub fn start(ctx: Arc<GpuContext>, source: Source) -> Self {
        Self::start_with_budget(ctx, source, DEFAULT_STREAM_BUDGET)
    }

    /// [`LoadJob::start`], streaming a brick store under `budget` GPU bytes.
    pub fn start_with_budget(ctx: Arc<GpuContext>, source: Source, budget: u64) -> Self {
        let progress = Arc::new(Mutex::new(Progress {
            fraction: 0.0,
            stage: "starting",
            bytes: None,
        }));
        let (tx, rx) = std::sync::mpsc::channel();
        let report = Arc::clone(&progress);
        let job_source = source.clone();
        let spawned = std::thread::Builder::new()
            .name("lumivox loader".into())
            .spawn(move || {
                let started = Instant::now();
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    load(&ctx, &job_source, &report, budget)
                }))
                .unwrap_or_else(|_| Err(anyhow::anyhow!("the loader failed unexpectedly")))
                .map(|mut d| {
                    d.load_ms = started.elapsed().as_secs_f64() * 1e3;
                    d
                })
                .map_err(|e| format!("{e:#}"));
                let _ = tx.send(result);
            });
        let result = match spawned {
            Ok(_) => rx,
            Err(e) => {
                let (tx, rx) = std::sync::mpsc::channel();
                let _ = tx.send(Err(format!("could not start a loader thread: {e}")));
                rx
            }
        };
        Self {
            source,
            progress,
            result,
            started: Instant::now(),
        }
    }

    /// Takes the result if the job has finished (once), else reports progress.
    pub fn poll(&self) -> Poll {
        match self.result.try_recv() {
            Ok(result) => Poll::Done(Box::new(result)),
            Err(TryRecvError::Disconnected) => {
                Poll::Done(Box::new(Err("the loader stopped without a result".into())))
            }
            Err(TryRecvError::Empty) => self.progress(),
        }
    }

    /// How far the job has got, without taking its result.
    pub fn progress(&self) -> Poll {
        let p = self.progress.lock().map(|p| p.clone()).unwrap_or(Progress {
            fraction: 0.0,
            stage: "loading",
            bytes: None,
        });
        Poll::Running {
            fraction: p.fraction,
            stage: p.stage,
            bytes: p.bytes,
            seconds: self.started.elapsed().as_secs_f32(),
        }
    }

    /// Waits for the job (tests and scripted screenshots).
    pub fn wait(self) -> Result<Dataset, String> {
        self.result
            .recv()
            .unwrap_or_else(|_| Err("the loader stopped without a result".into()))
    }
}

/// Whether `path` is a scene file rather than a raw volume's JSON sidecar.
pub fn is_scene_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()) == Some("json")
        && std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v.get("dims").is_none())
}

/// Reading and decoding take this share of the bar; the upload the rest.
const READ_SHARE: f32 = 0.6;

fn load(
    ctx: &GpuContext,
    source: &Source,
    progress: &Arc<Mutex<Progress>>,
    budget: u64,
) -> anyhow::Result<Dataset> {
    let report = |fraction: f32, stage: &'static str| {
        if let Ok(mut p) = progress.lock() {
            *p = Progress {
                fraction,
                stage,
                bytes: None,
            };
        }
    };
    if let Some((store_path, scene)) = brick_store_of(source)? {
        report(0.05, "reading the block summaries");
        return open_store(ctx, source, &store_path, scene, budget);
    }
    report(0.02, "reading and decoding");
    let file_progress = Arc::clone(progress);
    let (volume, name, scene) = lumivox::volume::progress::observe(
        move |read, total| {
            if let Ok(mut p) = file_progress.lock() {
                let share = if total > 0 {
                    read as f32 / total as f32
                } else {
                    0.0
                };
                p.fraction = 0.02 + (READ_SHARE - 0.02) * share;
                p.bytes = Some((read, total));
            }
        },
        || read_volume(source),
    )?;
    report(READ_SHARE, "uploading to the GPU");
    let gpu = GpuVolume::upload(ctx, &volume)?;
    report(0.9, "waiting for the GPU");
    ctx.wait_idle()?;
    report(1.0, "done");
    Ok(Dataset {
        hounsfield: looks_like_hounsfield(&volume),
        dims: volume.dims(),
        voxel_type: volume.voxel_type(),
        spacing: volume.spacing().to_array(),
        volume_path: match (source, &scene) {
            (Source::Path(_), Some(scene)) => scene.volume.clone(),
            (source, _) => source.path().map(Path::to_path_buf),
        },
        source: source.clone(),
        name,
        gpu,
        scene,
        load_ms: 0.0,
        volume: Some(Arc::new(volume)),
        streamed: None,
    })
}

/// The brick store `source` opens, directly or through a scene file, and the scene.
fn brick_store_of(source: &Source) -> anyhow::Result<Option<(PathBuf, Option<Scene>)>> {
    let is_store = lumivox::multires::store::is_store;
    Ok(match source {
        Source::Path(p) if is_store(p) => Some((p.clone(), None)),
        Source::Path(p) if is_scene_file(p) => {
            let scene = Scene::load(p)?;
            match scene.volume.clone() {
                Some(v) if is_store(&v) => Some((v, Some(scene))),
                _ => None,
            }
        }
        _ => None,
    })
}

/// Opens a brick store for streaming under `budget` GPU bytes: every block shows
/// its mean until the app selects levels for its TF.
fn open_store(
    ctx: &GpuContext,
    source: &Source,
    path: &Path,
    scene: Option<Scene>,
    budget: u64,
) -> anyhow::Result<Dataset> {
    let (multires, store) = lumivox::multires::store::BrickStore::open(path)?;
    let (gpu, stream) = GpuVolume::stream_multires(
        ctx,
        &multires,
        Arc::new(store),
        budget,
        lumivox::multires::stream::StreamConfig::default(),
    )?;
    let [lo, hi] = gpu.summary.data_range;
    let w = multires.world_from_voxel;
    let spacing = [w.x_axis, w.y_axis, w.z_axis].map(|a| a.truncate().length());
    Ok(Dataset {
        hounsfield: lo <= -900.0 && hi >= 300.0,
        dims: multires.dims,
        // Blocks hold 16-bit fractions of the value range.
        voxel_type: VoxelType::U16,
        spacing,
        volume_path: Some(path.to_path_buf()),
        source: source.clone(),
        name: file_name(path),
        gpu,
        scene,
        load_ms: 0.0,
        volume: None,
        streamed: Some(Box::new(StreamedStore {
            multires,
            stream,
            budget,
            selected_for: None,
            last_seen: None,
        })),
    })
}

/// The volume, its display name and its scene, as `source` says.
type Read = (Volume, String, Option<Scene>);

fn read_volume(source: &Source) -> anyhow::Result<Read> {
    Ok(match source {
        Source::Embedded => (
            lumivox::assets::default_volume()?,
            "chest CT (embedded)".to_owned(),
            Some(lumivox::assets::default_scene()?),
        ),
        Source::Path(path) if is_scene_file(path) => {
            let scene = Scene::load(path)?;
            match &scene.volume {
                Some(volume_path) => (
                    lumivox::volume::load(volume_path)?,
                    file_name(volume_path),
                    Some(scene),
                ),
                // A scene without a volume is one of the embedded dataset.
                None => (
                    lumivox::assets::default_volume()?,
                    "chest CT (embedded)".to_owned(),
                    Some(scene),
                ),
            }
        }
        Source::Path(path) => (
            lumivox::volume::load(path).with_context(|| format!("opening {}", path.display()))?,
            file_name(path),
            None,
        ),
        Source::Raw { path, sidecar } => (
            sidecar
                .read_file(path)
                .with_context(|| format!("opening {} as raw", path.display()))?,
            file_name(path),
            None,
        ),
    })
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

fn looks_like_hounsfield(volume: &Volume) -> bool {
    let [lo, hi] = volume.data_range();
    let signed = !matches!(volume.voxel_type(), VoxelType::U8 | VoxelType::U16);
    signed && lo <= -900.0 && hi >= 300.0
}
