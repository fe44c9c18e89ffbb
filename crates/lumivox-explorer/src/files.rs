//! Files: dialogs, recent files, and saving images and scenes.
//!
//! A saved image is a headless render of the current view at any size: a new
//! render target of that size, the frame and then its refinements up to the chosen
//! sample count, written as PNG (8-bit sRGB) or EXR (linear float) by
//! `lumivox::output`. A saved scene is the scene JSON `lumivox render` reads: the
//! volume's path, the TF inline, the camera, the settings and the size, so a view
//! made here renders again from the command line.

use std::path::{Path, PathBuf};

use lumivox::{
    Camera, Frame, GpuContext, RenderSettings, RenderTarget, Renderer, Scene, TransferFunction,
    TransferFunctionSource,
};

use crate::loader::Dataset;

/// File-name extensions the volume loaders read.
const VOLUME_EXTENSIONS: &[&str] = &[
    "nii", "gz", "nrrd", "nhdr", "mhd", "mha", "dcm", "raw", "json", "vti", "nvdb",
];

pub fn pick_volume_file() -> Option<PathBuf> {
    rfd::FileDialog::new()
        .set_title("Open a volume or a scene")
        .add_filter("volumes and scenes", VOLUME_EXTENSIONS)
        .add_filter("all files", &["*"])
        .pick_file()
}

pub fn pick_folder() -> Option<PathBuf> {
    rfd::FileDialog::new()
        .set_title("Open a DICOM series or a Zarr hierarchy")
        .pick_folder()
}

pub fn pick_scene_file() -> Option<PathBuf> {
    rfd::FileDialog::new()
        .set_title("Load a scene")
        .add_filter("scene", &["json"])
        .pick_file()
}

/// Asks for a TF file and reads it; `Ok(None)` if the user cancelled.
pub fn load_tf() -> Result<Option<TransferFunction>, String> {
    let Some(path) = rfd::FileDialog::new()
        .set_title("Load a transfer function")
        .add_filter("transfer function", &["json"])
        .pick_file()
    else {
        return Ok(None);
    };
    read_tf(&path).map(Some)
}

pub fn read_tf(path: &Path) -> Result<TransferFunction, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let tf = TransferFunction::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    tf.validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(tf)
}

pub fn save_tf(tf: &TransferFunction) -> Result<(), String> {
    let Some(path) = rfd::FileDialog::new()
        .set_title("Save the transfer function")
        .add_filter("transfer function", &["json"])
        .set_file_name("transfer_function.json")
        .save_file()
    else {
        return Ok(());
    };
    write_tf(tf, &path)
}

pub fn write_tf(tf: &TransferFunction, path: &Path) -> Result<(), String> {
    let text = serde_json::to_string_pretty(tf).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The last opened paths, newest first, kept in eframe's storage.
#[derive(Debug, Default)]
pub struct RecentFiles {
    pub paths: Vec<PathBuf>,
}

const RECENT_KEY: &str = "lumivox recent files";
const RECENT_MAX: usize = 10;

impl RecentFiles {
    pub fn load(storage: Option<&dyn eframe::Storage>) -> Self {
        let paths = storage
            .and_then(|s| s.get_string(RECENT_KEY))
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        Self { paths }
    }

    pub fn add(&mut self, path: PathBuf) {
        let path = std::fs::canonicalize(&path).unwrap_or(path);
        self.paths.retain(|p| *p != path);
        self.paths.insert(0, path);
        self.paths.truncate(RECENT_MAX);
    }

    pub fn save(&self, storage: &mut dyn eframe::Storage) {
        if let Ok(text) = serde_json::to_string(&self.paths) {
            storage.set_string(RECENT_KEY, text);
        }
    }
}

/// What a still frame is rendered from.
#[derive(Debug)]
pub struct FrameSource<'a> {
    pub gpu: &'a GpuContext,
    pub renderer: &'a mut Renderer,
    pub dataset: &'a Dataset,
    pub tf: &'a TransferFunction,
    pub camera: Camera,
    pub settings: &'a RenderSettings,
}

/// Renders the view at `size` with `samples` frames in its mean.
pub fn render_still(
    source: FrameSource<'_>,
    size: [u32; 2],
    samples: u32,
) -> Result<Frame, String> {
    let FrameSource {
        gpu,
        renderer,
        dataset,
        tf,
        camera,
        settings,
    } = source;
    let err = |e: lumivox::RenderError| e.to_string();
    let mut target = RenderTarget::new(gpu, size[0], size[1]).map_err(err)?;
    renderer
        .render(gpu, &dataset.gpu, tf, &camera, settings, &mut target)
        .map_err(err)?;
    for _ in 1..samples.max(1) {
        renderer
            .refine(gpu, &dataset.gpu, tf, &camera, settings, &mut target)
            .map_err(err)?;
    }
    target.read_frame(gpu).map_err(err)
}

/// The scene file of the current view.
pub fn scene_of(source: &FrameSource<'_>, size: [u32; 2]) -> Scene {
    scene_file(
        source.dataset,
        source.tf,
        source.camera,
        source.settings,
        size,
    )
}

/// The scene file of a view of `dataset`.
pub fn scene_file(
    dataset: &Dataset,
    tf: &TransferFunction,
    camera: Camera,
    settings: &RenderSettings,
    size: [u32; 2],
) -> Scene {
    Scene {
        // No volume: `lumivox render` takes the embedded dataset.
        volume: dataset
            .volume_path
            .as_ref()
            .map(|p| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())),
        transfer_function: TransferFunctionSource::Inline(tf.clone()),
        camera: Some(camera),
        settings: settings.clone(),
        size,
    }
}

pub fn write_scene(scene: &Scene, path: &Path) -> Result<(), String> {
    let text = serde_json::to_string_pretty(scene).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dialog {
    Closed,
    Image,
    Scene,
}

/// The "save image" and "save scene" windows.
#[derive(Debug)]
pub struct OutputDialog {
    dialog: Dialog,
    pub size: [u32; 2],
    pub samples: u32,
    pub path: String,
    /// The path typed in the menu bar's open field.
    pub open_path: String,
    pub message: Option<String>,
}

impl Default for OutputDialog {
    fn default() -> Self {
        Self {
            dialog: Dialog::Closed,
            size: [1024, 1024],
            samples: 16,
            path: "lumivox.png".into(),
            open_path: String::new(),
            message: None,
        }
    }
}

impl OutputDialog {
    pub fn open_image(&mut self, shown: Option<[u32; 2]>) {
        if let Some(s) = shown {
            self.size = s;
        }
        if !self.path.ends_with(".png") && !self.path.ends_with(".exr") {
            self.path = "lumivox.png".into();
        }
        self.dialog = Dialog::Image;
        self.message = None;
    }

    pub fn open_scene(&mut self) {
        self.path = "scene.json".into();
        self.dialog = Dialog::Scene;
        self.message = None;
    }

    /// Draws the open window; saving errors come back for the error dialog.
    pub fn show(&mut self, ctx: &egui::Context, source: FrameSource<'_>) -> Result<(), String> {
        let mut open = self.dialog != Dialog::Closed;
        let mut result = Ok(());
        let title = if self.dialog == Dialog::Scene {
            "Save scene"
        } else {
            "Save image"
        };
        let mut source = Some(source);
        egui::Window::new(title)
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    ui.label("size");
                    ui.add(egui::DragValue::new(&mut self.size[0]).range(8..=16384));
                    ui.label("×");
                    ui.add(egui::DragValue::new(&mut self.size[1]).range(8..=16384));
                    for (name, factor) in [("½×", 0.5), ("2×", 2.0)] {
                        if ui.small_button(name).clicked() {
                            self.size = self
                                .size
                                .map(|s| ((s as f32 * factor) as u32).clamp(8, 16384));
                        }
                    }
                });
                if self.dialog == Dialog::Image {
                    ui.add(
                        egui::DragValue::new(&mut self.samples)
                            .range(1..=1024)
                            .prefix("samples "),
                    );
                }
                ui.horizontal(|ui| {
                    ui.label("file");
                    ui.text_edit_singleline(&mut self.path);
                    if ui.button("…").clicked() {
                        let (name, exts): (&str, &[&str]) = if self.dialog == Dialog::Scene {
                            ("scene", &["json"])
                        } else {
                            ("image", &["png", "exr"])
                        };
                        if let Some(p) = rfd::FileDialog::new()
                            .add_filter(name, exts)
                            .set_file_name(&self.path)
                            .save_file()
                        {
                            self.path = p.display().to_string();
                        }
                    }
                });
                if self.dialog == Dialog::Image {
                    ui.small(".png: 8-bit sRGB · .exr: linear float");
                }
                if ui.button("Save").clicked()
                    && let Some(source) = source.take()
                {
                    result = self.save(source);
                }
                if let Some(m) = &self.message {
                    ui.label(m);
                }
            });
        if !open {
            self.dialog = Dialog::Closed;
        }
        result
    }

    fn save(&mut self, source: FrameSource<'_>) -> Result<(), String> {
        let path = PathBuf::from(self.path.trim());
        match self.dialog {
            Dialog::Scene => {
                write_scene(&scene_of(&source, self.size), &path)?;
                let raw_without_sidecar = matches!(
                    &source.dataset.source,
                    crate::loader::Source::Raw { path, .. }
                        if lumivox::volume::load::raw::find_sidecar(path).is_none()
                );
                self.message = Some(if raw_without_sidecar {
                    format!(
                        "wrote {}; its raw volume has no sidecar, so `lumivox render` \
                         needs one (open the file again and tick \"save this as …\")",
                        path.display()
                    )
                } else {
                    format!(
                        "wrote {} (render it with `lumivox render {}`)",
                        path.display(),
                        path.display()
                    )
                });
            }
            Dialog::Image => {
                let started = std::time::Instant::now();
                let frame = render_still(source, self.size, self.samples)?;
                lumivox::output::save(&frame, &path).map_err(|e| e.to_string())?;
                self.message = Some(format!(
                    "wrote {} ({}×{}, {} samples, {:.1} s)",
                    path.display(),
                    frame.width,
                    frame.height,
                    self.samples,
                    started.elapsed().as_secs_f32()
                ));
            }
            Dialog::Closed => {}
        }
        Ok(())
    }
}
