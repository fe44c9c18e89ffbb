//! One wgpu device for the window and the renderer.
//!
//! egui draws with wgpu 30, the renderer's own version, so the explorer opens a
//! single device: eframe creates it with the adapter [`AdapterChoice`] picks
//! (`LUMIVOX_ADAPTER`, else the best one that can present to the window) and the
//! features and limits [`GpuContext::device_descriptor`] asks for, and the renderer
//! wraps the same handles with [`GpuContext::from_parts`]. Rendered images are
//! shown by registering the render target's display texture with egui: no copy
//! through the CPU.

use std::sync::Arc;

use eframe::egui_wgpu::{self, WgpuSetup, WgpuSetupCreateNew};
use lumivox::{AdapterChoice, GpuContext, wgpu};

/// The wgpu setup eframe (and the headless UI tests) open the shared device with.
pub fn wgpu_setup() -> WgpuSetup {
    let mut setup = WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends =
        wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
    setup.native_adapter_selector = Some(Arc::new(|adapters, surface| {
        let presentable = adapters
            .iter()
            .filter(|a| surface.is_none_or(|s| a.is_surface_supported(s)))
            .cloned()
            .collect();
        AdapterChoice::from_env()
            .pick(presentable)
            .map_err(|e| e.to_string())
    }));
    setup.device_descriptor = Arc::new(|adapter| {
        let mut descriptor = GpuContext::device_descriptor(adapter);
        descriptor.label = Some("lumivox explorer");
        descriptor
    });
    WgpuSetup::CreateNew(setup)
}

/// eframe's options for the explorer window.
pub fn wgpu_configuration() -> egui_wgpu::WgpuConfiguration {
    egui_wgpu::WgpuConfiguration {
        wgpu_setup: wgpu_setup(),
        ..Default::default()
    }
}

/// The renderer's view of eframe's device.
pub fn context_of(state: &egui_wgpu::RenderState) -> GpuContext {
    GpuContext::from_parts(
        state.instance.clone(),
        state.adapter.clone(),
        state.device.clone(),
        state.queue.clone(),
    )
}
