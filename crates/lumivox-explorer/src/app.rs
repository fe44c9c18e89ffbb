//! The explorer window: menu, controls on the left, the viewport in the middle and
//! a status bar with the refinement counter and GPU time per pass.

use std::path::PathBuf;
use std::sync::Arc;

use eframe::egui_wgpu;
use lumivox::volume::{CtWindow, RawSidecar, ValueRange};
use lumivox::{
    GpuContext, Light, Lighting, Preset, RenderSettings, Renderer, Shading, TransferFunction,
};

use crate::camera::{AxisView, ViewCamera};
use crate::files::{self, OutputDialog, RecentFiles};
use crate::loader::{Dataset, LoadJob, Poll, Source, needs_raw_description};
use crate::tf_editor::{TfEditor, log_histogram};
use crate::view::{FrameContext, FrameInputs, Showing, ViewState, is_stochastic};
use crate::{gpu, panels};

/// How the explorer starts.
#[derive(Debug, Clone, Default)]
pub struct StartOptions {
    /// What to open first; `None`: the embedded chest CT.
    pub file: Option<PathBuf>,
    /// Save a screenshot of the window here once the first view is refined, then quit.
    pub screenshot: Option<PathBuf>,
}

/// The shared device, once eframe has given one.
struct Gpu {
    ctx: Arc<GpuContext>,
    egui: egui_wgpu::RenderState,
    renderer: Renderer,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("adapter", &self.ctx.adapter_summary())
            .finish_non_exhaustive()
    }
}

#[derive(Debug)]
pub struct ExplorerApp {
    gpu: Result<Gpu, String>,
    pub dataset: Option<Dataset>,
    /// Counts datasets opened (and streamed updates of one), so that frames of two
    /// volumes never compare equal.
    generation: usize,
    /// The GPU budget brick stores are streamed under.
    pub stream_budget: u64,
    /// DAO's local histograms given to the renderer, for which volume generation.
    local_histograms: Option<(usize, lumivox::LocalHistograms)>,
    /// Whether the renderer holds the generated sky (given once, when the
    /// environment light is first turned on).
    environment_set: bool,
    /// The last noise estimate of the refined view: (samples, relative error).
    noise: Option<(u32, f32)>,
    /// How long computing them took.
    pub dao_ms: f64,
    pub tf: TransferFunction,
    pub settings: RenderSettings,
    pub camera: ViewCamera,
    pub view: ViewState,
    tf_editor: TfEditor,
    job: Option<LoadJob>,
    /// The message of the error dialog.
    pub error: Option<String>,
    recent: RecentFiles,
    output: OutputDialog,
    fly_speed: f32,
    histogram: Option<([f64; 2], Vec<f32>)>,
    screenshot: Option<PathBuf>,
    screenshot_requested: bool,
    /// A raw file waiting for the user to describe it.
    pub raw_import: Option<RawImport>,
}

/// The "raw volume" dialog's state: a raw file without a sidecar, its described
/// layout (first guessed from its name) and whether to save that as its sidecar.
#[derive(Debug, Clone)]
pub struct RawImport {
    pub path: PathBuf,
    pub sidecar: RawSidecar,
    pub write_sidecar: bool,
    file_bytes: u64,
    guessed: bool,
}

impl RawImport {
    pub fn new(path: PathBuf) -> Self {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let guess = RawSidecar::guess_from_name(&name);
        let guessed = guess.is_some();
        let sidecar = guess
            .unwrap_or_else(|| RawSidecar::guess_from_name("x_1x1x1_u8").expect("a valid name"));
        Self {
            file_bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
            path,
            sidecar,
            write_sidecar: false,
            guessed,
        }
    }

    /// Where the sidecar is written: `NAME.json` beside the file.
    pub fn sidecar_path(&self) -> PathBuf {
        let name = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.path.with_file_name(format!("{name}.json"))
    }
}

/// The settings a first look at any volume starts with: Phong shading with a key
/// light from the upper front left and a headlight, no shadows (they are one click
/// away and cost a cache build per TF change).
pub fn first_look_settings(range: ValueRange) -> RenderSettings {
    RenderSettings {
        value_range: range,
        lighting: Lighting {
            shading: Shading::Phong,
            lights: vec![
                Light::Directional {
                    direction: [-0.4, -1.0, -0.6],
                    color: [1.0; 3],
                    intensity: 1.0,
                    angular_radius_deg: 0.0,
                },
                Light::Headlight {
                    color: [1.0; 3],
                    intensity: 0.5,
                },
            ],
            // Once turned on, LAO refines a direction per frame.
            lao: lumivox::LocalOcclusion {
                progressive: true,
                ..Default::default()
            },
            ..Lighting::default()
        },
        ..RenderSettings::default()
    }
}

/// The data range CT in Hounsfield units is shown over by default.
pub const HU_RANGE: [f64; 2] = [-1024.0, 2048.0];

/// Skin and bone for CT in HU: skin at the air–tissue boundary, soft tissue
/// nearly clear, bone from +300 HU, over [`HU_RANGE`].
pub fn ct_hounsfield_tf() -> TransferFunction {
    let hu: [[f32; 5]; 7] = [
        [-1024.0, 0.0, 0.0, 0.0, 0.0],
        [-700.0, 0.60, 0.30, 0.20, 0.0],
        [-400.0, 0.88, 0.58, 0.45, 0.04],
        [-100.0, 0.88, 0.58, 0.45, 0.0],
        [250.0, 0.90, 0.30, 0.25, 0.0],
        [500.0, 0.95, 0.90, 0.80, 0.30],
        [1500.0, 1.00, 1.00, 0.95, 0.90],
    ];
    let [lo, hi] = HU_RANGE.map(|v| v as f32);
    TransferFunction {
        name: Some("ct-skin-bone (HU)".into()),
        points: hu
            .iter()
            .map(|p| [(p[0] - lo) / (hi - lo), p[1], p[2], p[3], p[4]])
            .collect(),
        opacity_unit_voxels: 1.0,
        emission: Vec::new(),
    }
}

/// The settings and TF a volume without a scene opens with: CT in HU over
/// [`HU_RANGE`] with [`ct_hounsfield_tf`], anything else over its 0.5–99.5 %
/// percentiles with the `generic` preset; both Phong-shaded
/// ([`first_look_settings`]).
pub fn first_look(dataset: &Dataset) -> (RenderSettings, TransferFunction) {
    if dataset.hounsfield {
        (
            first_look_settings(ValueRange::Explicit(HU_RANGE)),
            ct_hounsfield_tf(),
        )
    } else {
        (
            first_look_settings(ValueRange::AUTO),
            Preset::Generic.transfer_function(),
        )
    }
}

impl ExplorerApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: StartOptions) -> Self {
        let gpu = match &cc.wgpu_render_state {
            Some(state) => {
                let ctx = Arc::new(gpu::context_of(state));
                match Renderer::new(&ctx) {
                    Ok(mut renderer) => {
                        // Timestamps are optional: without them only wall time shows.
                        let _ = renderer.enable_pass_timing(&ctx);
                        Ok(Gpu {
                            ctx,
                            egui: state.clone(),
                            renderer,
                        })
                    }
                    Err(e) => Err(format!("the renderer could not start: {e}")),
                }
            }
            None => Err("eframe gave no wgpu device: the explorer needs the wgpu backend".into()),
        };
        let recent = RecentFiles::load(cc.storage);
        let mut app = Self {
            error: gpu.as_ref().err().cloned(),
            gpu,
            dataset: None,
            generation: 0,
            stream_budget: crate::loader::DEFAULT_STREAM_BUDGET,
            local_histograms: None,
            environment_set: false,
            noise: None,
            dao_ms: 0.0,
            tf: Preset::CtSkinBone.transfer_function(),
            settings: first_look_settings(ValueRange::Default),
            camera: ViewCamera::default(),
            view: ViewState::default(),
            tf_editor: TfEditor::new(),
            job: None,
            recent,
            output: OutputDialog::default(),
            fly_speed: 0.4,
            histogram: None,
            screenshot: options.screenshot,
            screenshot_requested: false,
            raw_import: None,
        };
        app.open(match options.file {
            Some(path) => Source::Path(path),
            None => Source::Embedded,
        });
        app
    }

    /// Starts loading `source` in the background (a raw file without a sidecar
    /// first asks for its layout).
    pub fn open(&mut self, source: Source) {
        if let Source::Path(p) = &source
            && needs_raw_description(p)
        {
            self.raw_import = Some(RawImport::new(p.clone()));
            return;
        }
        match &self.gpu {
            Ok(gpu) => {
                self.job = Some(LoadJob::start_with_budget(
                    Arc::clone(&gpu.ctx),
                    source,
                    self.stream_budget,
                ))
            }
            Err(e) => self.error = Some(e.clone()),
        }
    }

    /// Whether a load is in flight.
    pub fn loading(&self) -> bool {
        self.job.is_some()
    }

    /// The device the explorer renders on, once it has one.
    pub fn gpu_context(&self) -> Option<&GpuContext> {
        self.gpu.as_ref().ok().map(|g| g.ctx.as_ref())
    }

    /// The scene file of the current view at `size` (what "Save scene" writes).
    pub fn scene(&self, size: [u32; 2]) -> Option<lumivox::Scene> {
        let d = self.dataset.as_ref()?;
        Some(files::scene_file(
            d,
            &self.tf,
            self.camera.camera(),
            &self.settings,
            size,
        ))
    }

    /// A headless render of the current view (what "Save image" writes).
    pub fn render_still(&mut self, size: [u32; 2], samples: u32) -> Result<lumivox::Frame, String> {
        let (Ok(gpu), Some(dataset)) = (&mut self.gpu, &self.dataset) else {
            return Err("no volume is open".into());
        };
        files::render_still(
            files::FrameSource {
                gpu: &gpu.ctx,
                renderer: &mut gpu.renderer,
                dataset,
                tf: &self.tf,
                camera: self.camera.camera(),
                settings: &self.settings,
            },
            size,
            samples,
        )
    }

    fn adopt(&mut self, dataset: Dataset) {
        match &dataset.scene {
            Some(scene) => match scene.transfer_function() {
                Ok(tf) => {
                    self.tf = tf;
                    self.settings = scene.settings.clone();
                    // Explorer frames refine by themselves; the scene's index is kept.
                    self.camera = ViewCamera::from_camera(&scene.camera());
                }
                Err(e) => {
                    self.error = Some(format!("{}: {e}", dataset.source.label()));
                    self.first_look(&dataset);
                }
            },
            None => self.first_look(&dataset),
        }
        if let Some(p) = dataset.source.path() {
            self.recent.add(p.to_path_buf());
        }
        self.tf_editor.selected = None;
        self.generation += 1;
        self.histogram = None;
        self.view.invalidate();
        self.dataset = Some(dataset);
    }

    fn first_look(&mut self, dataset: &Dataset) {
        (self.settings, self.tf) = first_look(dataset);
        self.camera.reset();
    }

    fn poll_job(&mut self, ctx: &egui::Context) {
        let Some(job) = &self.job else { return };
        match job.poll() {
            Poll::Running { .. } => ctx.request_repaint(),
            Poll::Done(result) => {
                self.job = None;
                match *result {
                    Ok(dataset) => self.adopt(dataset),
                    Err(e) => self.error = Some(e),
                }
            }
        }
    }

    fn value_range(&self) -> [f64; 2] {
        self.dataset
            .as_ref()
            .map(|d| self.settings.value_range.resolve(&d.gpu.summary))
            .unwrap_or([0.0, 1.0])
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open file…").clicked() {
                    ui.close();
                    if let Some(p) = files::pick_volume_file() {
                        self.open(Source::Path(p));
                    }
                }
                if ui.button("Open DICOM / Zarr folder…").clicked() {
                    ui.close();
                    if let Some(p) = files::pick_folder() {
                        self.open(Source::Path(p));
                    }
                }
                if ui.button("Open the embedded chest CT").clicked() {
                    ui.close();
                    self.open(Source::Embedded);
                }
                ui.menu_button("Recent", |ui| {
                    if self.recent.paths.is_empty() {
                        ui.label("nothing yet");
                    }
                    let mut chosen = None;
                    for p in &self.recent.paths {
                        if ui.button(p.display().to_string()).clicked() {
                            chosen = Some(p.clone());
                        }
                    }
                    if let Some(p) = chosen {
                        ui.close();
                        self.open(Source::Path(p));
                    }
                });
                ui.separator();
                if ui.button("Save image…").clicked() {
                    ui.close();
                    self.output.open_image(self.view.viewport_size());
                }
                if ui.button("Save scene…").clicked() {
                    ui.close();
                    self.output.open_scene();
                }
                if ui.button("Load scene…").clicked() {
                    ui.close();
                    if let Some(p) = files::pick_scene_file() {
                        self.open(Source::Path(p));
                    }
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("View", |ui| {
                if ui.button("Reset view").clicked() {
                    self.camera.reset();
                    ui.close();
                }
                for v in AxisView::ALL {
                    if ui.button(v.tooltip()).clicked() {
                        self.camera.axis_view(v);
                        ui.close();
                    }
                }
            });
            ui.separator();
            ui.horizontal(|ui| {
                ui.label("open:");
                let edit = ui.add(
                    egui::TextEdit::singleline(&mut self.output.open_path)
                        .hint_text("a path: volume, DICOM folder or scene")
                        .desired_width(260.0),
                );
                let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                if (ui.button("Open").clicked() || enter)
                    && !self.output.open_path.trim().is_empty()
                {
                    let p = PathBuf::from(self.output.open_path.trim());
                    self.open(Source::Path(p));
                }
            });
        });
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        let Some(dataset) = &self.dataset else {
            ui.label("no volume yet");
            return;
        };
        ui.heading(&dataset.name);
        let [nx, ny, nz] = dataset.dims;
        let [sx, sy, sz] = dataset.spacing;
        ui.small(format!(
            "{nx}×{ny}×{nz} {} · {sx:.2}×{sy:.2}×{sz:.2} mm · loaded in {:.0} ms",
            dataset.voxel_type.name(),
            dataset.load_ms
        ));
        let mut reopen = false;
        if let Some(streamed) = &dataset.streamed {
            let r = dataset.gpu.multires.as_ref();
            let waiting = streamed.stream.unmet();
            ui.small(format!(
                "brick store, streamed: {:.1} of {:.0} MB on the GPU, reduction {:.1}:1, {}",
                r.map_or(0.0, |r| r.gpu_bytes as f64 / 1048576.0),
                streamed.budget as f64 / 1048576.0,
                r.map_or(0.0, |r| r.reduction),
                if waiting == 0 {
                    "every selected level shown".to_string()
                } else {
                    format!("{waiting} blocks waiting for their level")
                }
            ));
            ui.horizontal(|ui| {
                let mut mb = (self.stream_budget >> 20).max(1);
                ui.label("GPU budget");
                ui.add(egui::DragValue::new(&mut mb).range(1..=65536).suffix(" MB"));
                self.stream_budget = mb << 20;
                reopen = ui
                    .add_enabled(
                        self.stream_budget != streamed.budget,
                        egui::Button::new("Reopen"),
                    )
                    .clicked();
            });
        }
        if reopen {
            let source = dataset.source.clone();
            self.open(source);
            return;
        }
        let data_range = dataset.gpu.summary.data_range;
        let range = self.value_range();
        let geometry = dataset.gpu.geometry;
        let basis = self.camera.camera().basis(1, 1).ok();

        egui::CollapsingHeader::new("Transfer function")
            .default_open(true)
            .show(ui, |ui| {
                if self.histogram.as_ref().map(|h| h.0) != Some(range)
                    && let Some(d) = &self.dataset
                {
                    self.histogram = Some((range, log_histogram(&d.gpu.summary.histogram, range)));
                }
                let hist = self
                    .histogram
                    .as_ref()
                    .map(|h| h.1.clone())
                    .unwrap_or_default();
                self.tf_editor.show(ui, &mut self.tf, &hist, range);
                ui.add(
                    panels::slider(&mut self.tf_editor.opacity_max, 0.02..=1.0)
                        .logarithmic(true)
                        .text("opacity axis"),
                );
                ui.horizontal_wrapped(|ui| {
                    ui.label("presets:");
                    for p in Preset::ALL {
                        if ui.button(p.name()).clicked() {
                            self.tf = p.transfer_function();
                            self.tf_editor.selected = None;
                        }
                    }
                    if ui.button("ct-skin-bone (HU)").clicked() {
                        self.tf = ct_hounsfield_tf();
                        self.settings.value_range = ValueRange::Explicit(HU_RANGE);
                    }
                });
                ui.horizontal(|ui| {
                    if ui.button("Load TF…").clicked() {
                        match files::load_tf() {
                            Ok(Some(tf)) => self.tf = tf,
                            Ok(None) => {}
                            Err(e) => self.error = Some(e),
                        }
                    }
                    if ui.button("Save TF…").clicked()
                        && let Err(e) = files::save_tf(&self.tf)
                    {
                        self.error = Some(e);
                    }
                    ui.add(
                        panels::slider(&mut self.tf.opacity_unit_voxels, 0.1..=20.0)
                            .logarithmic(true)
                            .text("opacity unit"),
                    )
                    .on_hover_text("the slab thickness (voxels) a point's opacity refers to");
                });
                value_range_controls(ui, &mut self.settings.value_range, range, data_range);
            });
        egui::CollapsingHeader::new("Rendering")
            .default_open(true)
            .show(ui, |ui| {
                panels::mode_and_sampling(ui, &mut self.settings);
                panels::isosurfaces(ui, &mut self.settings, data_range);
                let mut bg = [
                    self.settings.background[0],
                    self.settings.background[1],
                    self.settings.background[2],
                ];
                ui.horizontal(|ui| {
                    ui.label("background");
                    if egui::color_picker::color_edit_button_rgb(ui, &mut bg).changed() {
                        self.settings.background = [bg[0], bg[1], bg[2], 1.0];
                    }
                });
            });
        egui::CollapsingHeader::new("Light and shadows")
            .default_open(true)
            .show(ui, |ui| {
                panels::shading(
                    ui,
                    &mut self.settings,
                    basis.as_ref(),
                    geometry.scene_from_world,
                );
                ui.separator();
                panels::shadows(ui, &mut self.settings);
                ui.separator();
                panels::ambient_occlusion(ui, &mut self.settings);
                ui.separator();
                panels::global_light(ui, &mut self.settings);
                ui.separator();
                panels::environment_light(ui, &mut self.settings);
                ui.separator();
                panels::illumination(ui, &mut self.settings);
            });
        egui::CollapsingHeader::new("Clipping")
            .default_open(false)
            .show(ui, |ui| {
                panels::clipping(ui, &mut self.settings, &geometry, basis.as_ref());
            });
        egui::CollapsingHeader::new("Camera")
            .default_open(false)
            .show(ui, |ui| self.camera_controls(ui));
    }

    /// Dynamic ambient occlusion needs the volume's local histograms for its
    /// settings: computed here (on the CPU, once per volume and settings; a TF change
    /// needs none).
    /// A streamed brick store: selects its levels once the TF and range rest
    /// (a quarter second after the last change), and uploads what has arrived;
    /// the view renders again whenever the volume changed.
    fn stream_step(&mut self, ctx: &egui::Context) {
        let (Ok(gpu), Some(dataset)) = (&self.gpu, &mut self.dataset) else {
            return;
        };
        let Some(streamed) = &mut dataset.streamed else {
            return;
        };
        // Compared in place: the TF is cloned only when it changed.
        let range = self.settings.value_range();
        let is_current = |w: &(lumivox::TransferFunction, lumivox::volume::ValueRange)| {
            w.0 == self.tf && w.1 == range
        };
        let now = std::time::Instant::now();
        if !streamed
            .last_seen
            .as_ref()
            .is_some_and(|(w, _)| is_current(w))
        {
            streamed.last_seen = Some(((self.tf.clone(), range), now));
        }
        let resting = streamed.last_seen.as_ref().is_some_and(|(_, since)| {
            now.duration_since(*since) >= std::time::Duration::from_millis(250)
        });
        if !streamed.selected_for.as_ref().is_some_and(is_current) {
            if resting || streamed.selected_for.is_none() {
                if let Err(e) = streamed.stream.retarget_tf(
                    &mut dataset.gpu,
                    &streamed.multires,
                    &self.tf,
                    range,
                ) {
                    self.error = Some(format!("selecting the levels: {e}"));
                }
                streamed.selected_for = Some((self.tf.clone(), range));
            } else {
                ctx.request_repaint_after(std::time::Duration::from_millis(100));
            }
        }
        match streamed.stream.update(&gpu.ctx, &mut dataset.gpu) {
            Ok(frame) if frame.blocks_uploaded > 0 || frame.index_slices > 0 => {
                self.generation += 1;
            }
            Ok(_) => {}
            Err(e) => self.error = Some(format!("streaming the brick store: {e}")),
        }
        if !streamed.stream.is_complete() {
            ctx.request_repaint();
        }
    }

    fn ensure_local_histograms(&mut self) {
        let l = &self.settings.lighting;
        if l.ambient_occlusion != lumivox::AmbientOcclusion::Dao {
            return;
        }
        let (Ok(gpu), Some(dataset)) = (&mut self.gpu, &self.dataset) else {
            return;
        };
        let range = self.settings.value_range();
        let current = self
            .local_histograms
            .as_ref()
            .is_some_and(|(generation, h)| {
                *generation == self.generation && h.matches(&l.dao, range)
            });
        if current {
            return;
        }
        let started = std::time::Instant::now();
        let Some(volume) = &dataset.volume else {
            self.error = Some(
                "dynamic ambient occlusion needs the volume in memory, not a brick store".into(),
            );
            self.settings.lighting.ambient_occlusion = lumivox::AmbientOcclusion::None;
            return;
        };
        let result = lumivox::LocalHistograms::compute(volume, range, &l.dao)
            .map_err(|e| e.to_string())
            .and_then(|h| {
                gpu.renderer
                    .set_local_histograms(&gpu.ctx, &dataset.gpu, h.clone())
                    .map_err(|e| e.to_string())
                    .map(|()| h)
            });
        match result {
            Ok(h) => {
                self.dao_ms = started.elapsed().as_secs_f64() * 1e3;
                self.local_histograms = Some((self.generation, h));
            }
            Err(e) => {
                self.error = Some(format!("dynamic ambient occlusion: {e}"));
                self.settings.lighting.ambient_occlusion = lumivox::AmbientOcclusion::None;
            }
        }
    }

    /// The environment light reads the generated sky: given to the renderer the
    /// first time it is switched on (about a second to filter its irradiance).
    fn ensure_environment(&mut self) {
        if !self.settings.lighting.environment.enabled || self.environment_set {
            return;
        }
        let Ok(gpu) = &mut self.gpu else {
            return;
        };
        let sky = lumivox::Sky::default().render(1024, 512);
        let prepared = lumivox::environment::PreparedEnvironment::new(&sky);
        match gpu.renderer.set_environment(&gpu.ctx, &prepared) {
            Ok(()) => self.environment_set = true,
            Err(e) => {
                self.error = Some(format!("environment light: {e}"));
                self.settings.lighting.environment.enabled = false;
            }
        }
    }

    fn camera_controls(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if ui.button("reset").clicked() {
                self.camera.reset();
            }
            for v in AxisView::ALL {
                if ui.button(v.name()).on_hover_text(v.tooltip()).clicked() {
                    self.camera.axis_view(v);
                }
            }
        });
        let mut fly = self.camera.fly.is_some();
        if ui
            .checkbox(&mut fly, "fly (endoscopy)")
            .on_hover_text("W/S forward and back, A/D sideways, Q/E down and up; drag to look")
            .changed()
        {
            self.camera.set_fly(fly);
        }
        if fly {
            ui.add(
                panels::slider(&mut self.fly_speed, 0.02..=2.0)
                    .logarithmic(true)
                    .text("speed"),
            );
        } else {
            ui.checkbox(&mut self.camera.orthographic, "orthographic");
        }
        ui.add(panels::slider(&mut self.camera.vfov_deg, 5.0..=120.0).text("field of view (°)"));
        ui.small(
            "drag: rotate · right/middle drag or shift: pan · wheel: zoom · double-click: reset",
        );
    }

    fn status(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let stochastic = is_stochastic(&self.settings);
            match self.view.showing {
                Showing::Reduced => {
                    ui.label(format!(
                        "interactive · {:.0}% resolution",
                        self.view.scale * 100.0
                    ));
                }
                Showing::Full if self.view.map_in_progress.is_some() => {
                    let (what, done, total) = self.view.map_in_progress.unwrap_or_default();
                    ui.label(format!("{what} {done}/{total} directions"));
                }
                Showing::Full if stochastic => {
                    let n = self.view.samples();
                    // The noise estimate reads the sums back: at powers of two only.
                    if n >= 2
                        && n.is_power_of_two()
                        && self.noise.map(|(k, _)| k) != Some(n)
                        && let Ok(gpu) = &self.gpu
                    {
                        self.noise = self.view.relative_noise(&gpu.ctx).map(|e| (n, e));
                    }
                    let noise = match self.noise {
                        Some((k, e)) if k <= n && n >= 2 => format!(" · noise ±{:.1} %", 100.0 * e),
                        _ => String::new(),
                    };
                    ui.label(format!("samples {n}/{}{noise}", self.view.target_samples));
                }
                Showing::Full => {
                    ui.label("full resolution");
                }
                Showing::Nothing => {
                    ui.label("—");
                }
            }
            let pause = if self.view.paused { "resume" } else { "pause" };
            if ui.button(pause).clicked() {
                self.view.paused = !self.view.paused;
            }
            ui.add(
                egui::DragValue::new(&mut self.view.target_samples)
                    .range(1..=4096)
                    .prefix("target "),
            );
            ui.add(
                egui::DragValue::new(&mut self.view.budget_ms)
                    .range(5.0..=1000.0)
                    .suffix(" ms budget"),
            );
            ui.separator();
            if let Some(size) = self.view.shown_size() {
                ui.label(format!("{}×{}", size[0], size[1]));
            }
            ui.label(format!("frame {:.1} ms", self.view.frame_ms));
            if !self.view.pass_times.is_empty() {
                let text = self
                    .view
                    .pass_times
                    .iter()
                    .map(|p| format!("{} {:.2}", p.pass, p.ms))
                    .collect::<Vec<_>>()
                    .join(" · ");
                ui.label(format!("GPU ms: {text}"));
            }
            if let Ok(gpu) = &self.gpu {
                ui.small(gpu.ctx.info.name.clone());
            }
        });
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let size = [
            ((rect.width() * ppp).round() as u32).max(8),
            ((rect.height() * ppp).round() as u32).max(8),
        ];

        // Camera input.
        let delta = response.drag_delta();
        let pan = response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary)
                && ui.input(|i| i.modifiers.shift));
        if pan {
            self.camera.pan(delta.x, delta.y, rect.height());
        } else if response.dragged_by(egui::PointerButton::Primary) {
            self.camera.rotate(delta.x, delta.y);
        }
        if response.dragged() {
            self.view.touch();
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom((scroll * 0.004).exp());
            }
        }
        if response.double_clicked() {
            self.camera.reset();
        }
        if self.camera.fly.is_some() && !ui.ctx().egui_wants_keyboard_input() {
            let (dt, f, r, u) = ui.input(|i| {
                let key = |k| if i.key_down(k) { 1.0 } else { 0.0 };
                (
                    i.stable_dt.min(0.1),
                    key(egui::Key::W) - key(egui::Key::S),
                    key(egui::Key::D) - key(egui::Key::A),
                    key(egui::Key::E) - key(egui::Key::Q),
                )
            });
            if f != 0.0 || r != 0.0 || u != 0.0 {
                let step = self.fly_speed * dt;
                self.camera.fly_move(f * step, r * step, u * step);
                self.view.touch();
                ui.ctx().request_repaint();
            }
        }

        // Render what this frame needs.
        panels::keep_valid(&mut self.settings);
        self.stream_step(ui.ctx());
        self.ensure_local_histograms();
        self.ensure_environment();
        if let (Ok(gpu), Some(dataset)) = (&mut self.gpu, &self.dataset) {
            let inputs = FrameInputs {
                camera: self.camera.camera(),
                tf: self.tf.clone(),
                settings: self.settings.clone(),
                size,
                volume_id: self.generation,
            };
            let more = self.view.update(
                FrameContext {
                    gpu: &gpu.ctx,
                    egui: &gpu.egui,
                    renderer: &mut gpu.renderer,
                    volume: &dataset.gpu,
                },
                inputs,
            );
            if more {
                ui.ctx().request_repaint();
            }
        }

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::BLACK);
        if let Some(texture) = self.view.texture() {
            painter.image(
                texture,
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
        if let Some(e) = &self.view.error {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                format!("cannot render: {e}"),
                egui::FontId::proportional(15.0),
                egui::Color32::LIGHT_RED,
            );
        }
        if let Some(job) = &self.job
            && let Poll::Running {
                fraction,
                stage,
                bytes,
                seconds,
            } = job.progress()
        {
            let area = egui::Rect::from_center_size(rect.center(), egui::vec2(360.0, 70.0));
            ui.scope_builder(egui::UiBuilder::new().max_rect(area), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.label(format!("opening {}", job.source.label()));
                    ui.add(
                        egui::ProgressBar::new(fraction)
                            .text(match bytes {
                                Some((read, total)) => format!(
                                    "{stage} · {:.1} of {:.1} MB · {seconds:.1} s",
                                    read as f64 / 1e6,
                                    total as f64 / 1e6
                                ),
                                None => format!("{stage} · {seconds:.1} s"),
                            })
                            .animate(true),
                    );
                });
            });
        }
    }

    fn error_dialog(&mut self, ctx: &egui::Context) {
        let Some(message) = self.error.clone() else {
            return;
        };
        let modal = egui::Modal::new(egui::Id::unique("lumivox error")).show(ctx, |ui| {
            ui.set_max_width(520.0);
            ui.heading("Something went wrong");
            ui.label(message);
            ui.add_space(8.0);
            ui.button("OK").clicked()
        });
        if modal.inner || modal.should_close() {
            self.error = None;
        }
    }

    fn raw_import_dialog(&mut self, ctx: &egui::Context) {
        let Some(raw) = &mut self.raw_import else {
            return;
        };
        let mut open = true;
        let mut go = false;
        egui::Window::new("Raw volume")
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.label(raw.path.display().to_string());
                ui.small(if raw.guessed {
                    "no sidecar: the layout below is guessed from the file name; check it"
                } else {
                    "no sidecar: describe the file's layout"
                });
                let s = &mut raw.sidecar;
                ui.horizontal(|ui| {
                    ui.label("dims");
                    for d in &mut s.dims {
                        ui.add(egui::DragValue::new(d).range(1..=65536));
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("type");
                    for t in ["uint8", "uint16", "int16", "float32"] {
                        if ui.selectable_label(s.dtype == t, t).clicked() {
                            s.dtype = t.into();
                        }
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("spacing (mm)");
                    for v in &mut s.spacing {
                        ui.add(egui::DragValue::new(v).speed(0.01).range(1e-4..=1e4));
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("byte order");
                    use lumivox::volume::load::raw::Endianness;
                    ui.selectable_value(&mut s.endianness, Endianness::Little, "little");
                    ui.selectable_value(&mut s.endianness, Endianness::Big, "big");
                    ui.label("header bytes");
                    ui.add(egui::DragValue::new(&mut s.header_bytes));
                });
                let bytes_per_voxel = match s.dtype.as_str() {
                    "uint8" => 1,
                    "float32" => 4,
                    _ => 2,
                };
                let expected = s
                    .dims
                    .iter()
                    .fold(bytes_per_voxel, |n: u64, &d| n.saturating_mul(d))
                    .saturating_add(s.header_bytes);
                let gz = raw.path.extension().is_some_and(|e| e == "gz");
                ui.small(if gz {
                    format!("{expected} bytes expected once decompressed")
                } else {
                    format!("{expected} bytes expected, the file has {}", raw.file_bytes)
                });
                let sidecar_name = raw
                    .sidecar_path()
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                ui.checkbox(
                    &mut raw.write_sidecar,
                    format!("save this as {sidecar_name} beside the file"),
                )
                .on_hover_text("then the file opens directly, and saved scenes of it render from the command line");
                go = ui.button("Open raw volume").clicked();
            });
        if go {
            let raw = self.raw_import.take().expect("shown above");
            if raw.write_sidecar {
                let text = serde_json::to_string_pretty(&raw.sidecar).unwrap_or_default();
                if let Err(e) = std::fs::write(raw.sidecar_path(), text) {
                    self.error = Some(format!("{}: {e}", raw.sidecar_path().display()));
                }
            }
            match &self.gpu {
                Ok(gpu) => {
                    self.job = Some(LoadJob::start(
                        Arc::clone(&gpu.ctx),
                        Source::Raw {
                            path: raw.path,
                            sidecar: raw.sidecar,
                        },
                    ))
                }
                Err(e) => self.error = Some(e.clone()),
            }
        } else if !open {
            self.raw_import = None;
        }
    }

    fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(p) = dropped.into_iter().next() {
            self.open(Source::Path(p));
        }
    }

    fn maybe_screenshot(&mut self, ctx: &egui::Context) {
        let Some(path) = &self.screenshot else { return };
        // A scripted screenshot that cannot happen must not wait forever.
        if let Some(e) = self.error.as_ref().or(self.view.error.as_ref()) {
            eprintln!("no screenshot ({}): {e}", path.display());
            std::process::exit(1);
        }
        let settled = self.dataset.is_some()
            && self.job.is_none()
            && self.view.showing == Showing::Full
            && self.view.map_in_progress.is_none()
            && (!is_stochastic(&self.settings) || self.view.samples() >= self.view.target_samples);
        if settled && !self.screenshot_requested {
            self.screenshot_requested = true;
            let path = path.clone();
            let repaint = ctx.clone();
            ctx.request_screenshot(move |image| {
                let [w, h] = image.size;
                let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
                match image::RgbaImage::from_raw(w as u32, h as u32, bytes).map(|i| i.save(&path)) {
                    Some(Ok(())) => println!("wrote {}", path.display()),
                    Some(Err(e)) => eprintln!("could not write {}: {e}", path.display()),
                    None => eprintln!("the screenshot had the wrong size"),
                }
                repaint.send_viewport_cmd(egui::ViewportCommand::Close);
            });
        }
        ctx.request_repaint();
    }
}

fn value_range_controls(
    ui: &mut egui::Ui,
    value_range: &mut ValueRange,
    resolved: [f64; 2],
    data_range: [f64; 2],
) {
    ui.horizontal_wrapped(|ui| {
        ui.label("range:");
        for (name, r) in [
            ("type", ValueRange::Default),
            ("data", ValueRange::Data),
            ("auto", ValueRange::AUTO),
        ] {
            if ui.selectable_label(*value_range == r, name).clicked() {
                *value_range = r;
            }
        }
        egui::ComboBox::from_label("window")
            .selected_text(match value_range {
                ValueRange::Window(w) => w.name(),
                _ => "CT window",
            })
            .show_ui(ui, |ui| {
                for w in CtWindow::ALL {
                    let (level, width) = w.level_width();
                    ui.selectable_value(
                        value_range,
                        ValueRange::Window(w),
                        format!("{} (L {level} W {width})", w.name()),
                    );
                }
            });
    });
    // Level and width in data units, editable directly.
    let (mut level, mut width) = ((resolved[0] + resolved[1]) / 2.0, resolved[1] - resolved[0]);
    let span = (data_range[1] - data_range[0]).abs().max(1.0);
    ui.horizontal(|ui| {
        let l = ui.add(
            egui::DragValue::new(&mut level)
                .speed(span / 500.0)
                .prefix("level "),
        );
        let w = ui.add(
            egui::DragValue::new(&mut width)
                .speed(span / 500.0)
                .range(span * 1e-4..=span * 4.0)
                .clamp_existing_to_range(false)
                .prefix("width "),
        );
        if l.changed() || w.changed() {
            *value_range = ValueRange::Explicit([level - width / 2.0, level + width / 2.0]);
        }
    });
}

impl eframe::App for ExplorerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_job(&ctx);
        self.dropped_files(&ctx);
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status(ui));
        egui::Panel::left("controls")
            .default_size(340.0)
            .resizable(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui));
        if let (Ok(gpu), Some(dataset)) = (&mut self.gpu, &self.dataset) {
            let frame = files::FrameSource {
                gpu: &gpu.ctx,
                renderer: &mut gpu.renderer,
                dataset,
                tf: &self.tf,
                camera: self.camera.camera(),
                settings: &self.settings,
            };
            if let Err(e) = self.output.show(&ctx, frame) {
                self.error = Some(e);
            }
        }
        self.raw_import_dialog(&ctx);
        self.error_dialog(&ctx);
        self.maybe_screenshot(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.recent.save(storage);
    }
}
