//! lumivox-explorer: a desktop explorer for volumes, a thin egui front end over the
//! lumivox API.
//!
//! Open a CT, MR or simulation volume (file dialog, drag and drop, recent files or
//! a typed path; loading runs on a thread with a progress bar), shape it with the
//! transfer-function editor over its histogram, light it and shadow it, clip and
//! crop it, orbit or fly through it, and save an image at any size or the scene
//! the command line renders again. Everything is drawn by `lumivox::Renderer` on
//! eframe's own wgpu device ([`gpu`]); the viewport renders at reduced resolution
//! while you interact and refines when idle ([`view`]).

pub mod app;
pub mod camera;
pub mod files;
pub mod gpu;
pub mod loader;
pub mod panels;
pub mod tf_editor;
pub mod view;

pub use app::{ExplorerApp, StartOptions};

/// eframe's native options for the explorer window.
pub fn native_options() -> eframe::NativeOptions {
    eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: gpu::wgpu_configuration(),
        viewport: egui::ViewportBuilder::default()
            .with_title("lumivox explorer")
            .with_inner_size([1280.0, 800.0])
            .with_drag_and_drop(true),
        ..Default::default()
    }
}
