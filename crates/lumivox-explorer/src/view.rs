//! What the viewport renders when: reduced resolution while the user interacts,
//! full resolution when idle, then progressive refinement.
//!
//! Each UI frame compares the frame's inputs (camera, TF, settings, size) with the
//! last rendered ones. A change renders at once into a reduced-resolution target
//! whose scale follows the frame budget: with `t` the GPU time of the last reduced
//! frame and `B` the budget, the next scale is `s · sqrt(B / t)` (time grows with
//! the pixel count, `s²`), in steps of 1/16. Once nothing has changed for
//! [`IDLE_SECONDS`], the full-resolution target renders the same view, and then, if
//! the frame has stochastic parts (ray jitter, soft shadows), adds one refined
//! frame per UI frame to its running mean until the target sample count, unless
//! paused. A progressive LAO map adds a direction per frame, so while it is
//! incomplete the full-resolution frame renders again each UI frame, and refinement
//! starts once it is complete. Both targets' display textures are registered with
//! egui once and shown directly.

use std::time::Instant;

use eframe::egui_wgpu;
use lumivox::{
    Camera, GpuContext, GpuVolume, PassTime, RenderSettings, RenderTarget, Renderer,
    TransferFunction, wgpu,
};

/// Seconds without a change before the full-resolution frame.
pub const IDLE_SECONDS: f32 = 0.25;

/// Everything a frame depends on: a change in any of it re-renders.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameInputs {
    pub camera: Camera,
    pub tf: TransferFunction,
    pub settings: RenderSettings,
    pub size: [u32; 2],
    pub volume_id: usize,
}

#[derive(Debug)]
struct ViewTarget {
    target: RenderTarget,
    texture: egui::TextureId,
}

/// Which target the viewport shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Showing {
    Nothing,
    Reduced,
    Full,
}

#[derive(Debug)]
pub struct ViewState {
    reduced: Option<ViewTarget>,
    full: Option<ViewTarget>,
    pub showing: Showing,
    last: Option<FrameInputs>,
    last_change: Instant,
    /// Whether the full-resolution target holds the current view.
    full_current: bool,
    /// Resolution scale of reduced frames, in (0, 1].
    pub scale: f32,
    /// Frame budget for reduced frames, in ms.
    pub budget_ms: f32,
    pub target_samples: u32,
    pub paused: bool,
    /// (what, done, total) while a progressive map (LAO, or global light's
    /// in-scattering) is still gaining directions.
    pub map_in_progress: Option<(&'static str, u32, u32)>,
    /// GPU time per pass of the last frame (empty without timestamp queries).
    pub pass_times: Vec<PassTime>,
    /// Wall time of the last frame, submit to finish.
    pub frame_ms: f64,
    pub error: Option<String>,
}

impl Default for ViewState {
    fn default() -> Self {
        Self {
            reduced: None,
            full: None,
            showing: Showing::Nothing,
            last: None,
            last_change: Instant::now(),
            full_current: false,
            scale: 0.5,
            budget_ms: 50.0,
            target_samples: 16,
            paused: false,
            map_in_progress: None,
            pass_times: Vec::new(),
            frame_ms: 0.0,
            error: None,
        }
    }
}

/// Whether refining `settings` can change the image (anything drawn at random).
pub fn is_stochastic(settings: &RenderSettings) -> bool {
    use lumivox::{Light, ShadowMode};
    let soft_light = settings.lighting.lights.iter().any(|l| match l {
        Light::Directional {
            angular_radius_deg, ..
        } => *angular_radius_deg > 0.0,
        Light::Point { radius, .. } => *radius > 0.0,
        Light::Headlight { .. } => false,
    });
    let soft_shadows = soft_light && settings.lighting.shadows != ShadowMode::None;
    let env = &settings.lighting.environment;
    let environment = env.enabled && env.samples > 0;
    settings.jitter || soft_shadows || environment || settings.illumination.is_stochastic()
}

/// The device, renderer and volume a frame is made with.
#[allow(missing_debug_implementations)]
pub struct FrameContext<'a> {
    pub gpu: &'a GpuContext,
    pub egui: &'a egui_wgpu::RenderState,
    pub renderer: &'a mut Renderer,
    pub volume: &'a GpuVolume,
}

impl ViewState {
    /// The texture to draw, if any.
    pub fn texture(&self) -> Option<egui::TextureId> {
        match self.showing {
            Showing::Nothing => None,
            Showing::Reduced => self.reduced.as_ref().map(|t| t.texture),
            Showing::Full => self.full.as_ref().map(|t| t.texture),
        }
    }

    /// Frames in the mean shown now.
    pub fn samples(&self) -> u32 {
        match (self.showing, &self.full) {
            (Showing::Full, Some(t)) => t.target.samples(),
            (Showing::Reduced, _) => 1,
            _ => 0,
        }
    }

    /// The estimated relative noise of the refined mean shown now (two frames or
    /// more): RenderTarget::read_convergence.
    pub fn relative_noise(&self, gpu: &lumivox::GpuContext) -> Option<f32> {
        match (self.showing, &self.full) {
            (Showing::Full, Some(t)) if t.target.samples() >= 2 => t
                .target
                .read_convergence(gpu)
                .ok()
                .map(|c| c.relative_error),
            _ => None,
        }
    }

    /// The size in pixels of the image shown now.
    pub fn shown_size(&self) -> Option<[u32; 2]> {
        let t = match self.showing {
            Showing::Nothing => return None,
            Showing::Reduced => self.reduced.as_ref()?,
            Showing::Full => self.full.as_ref()?,
        };
        Some([t.target.width, t.target.height])
    }

    /// The shown image's width over the viewport's.
    pub fn shown_scale(&self) -> f32 {
        match (self.shown_size(), &self.last) {
            (Some(shown), Some(last)) => shown[0] as f32 / last.size[0].max(1) as f32,
            _ => 1.0,
        }
    }

    /// The viewport's size in pixels at the last frame.
    pub fn viewport_size(&self) -> Option<[u32; 2]> {
        self.last.as_ref().map(|l| l.size)
    }

    /// Forgets what was rendered (a new volume).
    pub fn invalidate(&mut self) {
        self.last = None;
        self.full_current = false;
        self.showing = Showing::Nothing;
    }

    /// Marks the user as interacting now (a drag in progress), so the reduced
    /// resolution stays until they let go.
    pub fn touch(&mut self) {
        self.last_change = Instant::now();
    }

    /// Renders what this UI frame needs; returns whether more work is pending
    /// (the caller asks for another frame).
    pub fn update(&mut self, fc: FrameContext<'_>, inputs: FrameInputs) -> bool {
        let changed = self.last.as_ref() != Some(&inputs);
        if changed {
            self.last_change = Instant::now();
            self.full_current = false;
        }
        let idle = self.last_change.elapsed().as_secs_f32() >= IDLE_SECONDS;
        let result = if changed && !idle {
            self.render_reduced(fc, &inputs).map(|_| true)
        } else if !self.full_current && idle {
            self.render_full(fc, &inputs)
                .map(|_| !self.full_current || self.wants_refinement(&inputs))
        } else if !self.full_current {
            // Between the last change and the idle time: wait for it.
            Ok(true)
        } else if self.wants_refinement(&inputs) {
            self.refine(fc, &inputs)
                .map(|_| self.wants_refinement(&inputs))
        } else {
            Ok(false)
        };
        self.last = Some(inputs);
        match result {
            Ok(more) => {
                self.error = None;
                more
            }
            Err(e) => {
                // A failed frame leaves its target undefined: show nothing.
                self.error = Some(e.to_string());
                self.showing = Showing::Nothing;
                self.full_current = false;
                false
            }
        }
    }

    fn wants_refinement(&self, inputs: &FrameInputs) -> bool {
        let samples = self.full.as_ref().map_or(0, |t| t.target.samples());
        self.full_current
            && !self.paused
            && is_stochastic(&inputs.settings)
            && samples < self.target_samples
    }

    fn render_reduced(
        &mut self,
        mut fc: FrameContext<'_>,
        inputs: &FrameInputs,
    ) -> Result<(), lumivox::RenderError> {
        let quantised = (self.scale * 16.0).round().clamp(1.0, 16.0) / 16.0;
        let size = inputs
            .size
            .map(|s| ((s as f32 * quantised).round() as u32).max(8));
        self.render_into(&mut fc, inputs, Showing::Reduced, size)?;
        // Follow the budget: time ∝ pixels ∝ scale².
        // Wall time, submit to finish: what the user waits for (and on lavapipe the
        // GPU timestamps put the ray pass under the preparation; see docs).
        let spent = self.frame_ms.max(0.1) as f32;
        let wanted = quantised * (self.budget_ms.max(1.0) / spent).sqrt();
        self.scale = (0.5 * self.scale + 0.5 * wanted).clamp(1.0 / 16.0, 1.0);
        Ok(())
    }

    fn render_full(
        &mut self,
        mut fc: FrameContext<'_>,
        inputs: &FrameInputs,
    ) -> Result<(), lumivox::RenderError> {
        self.render_into(&mut fc, inputs, Showing::Full, inputs.size)?;
        // A progressive LAO or in-scattering map gains a direction per frame:
        // render the full frame again until it has them all, then refine.
        self.map_in_progress = None;
        let variant = lumivox::passes::raycast::RaycastVariant::lighting(&inputs.settings);
        let incomplete = |p: Option<lumivox::LaoProgress>| p.filter(|p| !p.complete());
        if variant.ambient == 1
            && let Some(p) = incomplete(fc.renderer.lao_progress())
        {
            self.map_in_progress = Some(("ambient occlusion", p.done, p.total));
        } else if variant.global == 1
            && let Some(p) = incomplete(fc.renderer.global_light_progress())
        {
            self.map_in_progress = Some(("global light", p.done, p.total));
        }
        self.full_current = self.map_in_progress.is_none();
        Ok(())
    }

    /// Renders a new frame of `size` into the reduced or the full target and shows it.
    fn render_into(
        &mut self,
        fc: &mut FrameContext<'_>,
        inputs: &FrameInputs,
        which: Showing,
        size: [u32; 2],
    ) -> Result<(), lumivox::RenderError> {
        let slot = match which {
            Showing::Reduced => &mut self.reduced,
            _ => &mut self.full,
        };
        let view = ensure_target(slot, fc, size)?;
        let started = Instant::now();
        fc.renderer.render(
            fc.gpu,
            fc.volume,
            &inputs.tf,
            &inputs.camera,
            &inputs.settings,
            &mut view.target,
        )?;
        self.finish_timing(fc, started)?;
        self.showing = which;
        Ok(())
    }

    fn refine(
        &mut self,
        fc: FrameContext<'_>,
        inputs: &FrameInputs,
    ) -> Result<(), lumivox::RenderError> {
        let Some(view) = self.full.as_mut() else {
            return Ok(());
        };
        let started = Instant::now();
        fc.renderer.refine(
            fc.gpu,
            fc.volume,
            &inputs.tf,
            &inputs.camera,
            &inputs.settings,
            &mut view.target,
        )?;
        self.finish_timing(&fc, started)?;
        Ok(())
    }

    /// Waits for the frame and reads its pass times.
    fn finish_timing(
        &mut self,
        fc: &FrameContext<'_>,
        started: Instant,
    ) -> Result<(), lumivox::RenderError> {
        self.pass_times = fc.renderer.pass_times(fc.gpu)?;
        fc.gpu.wait_idle()?;
        self.frame_ms = started.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    /// The GPU time of the last frame, if timed.
    pub fn gpu_ms(&self) -> Option<f64> {
        (!self.pass_times.is_empty()).then(|| self.pass_times.iter().map(|p| p.ms).sum())
    }
}

/// The target of `size`, (re)creating it and pointing its egui texture at it.
fn ensure_target<'t>(
    slot: &'t mut Option<ViewTarget>,
    fc: &FrameContext<'_>,
    size: [u32; 2],
) -> Result<&'t mut ViewTarget, lumivox::RenderError> {
    let fits = slot
        .as_ref()
        .is_some_and(|v| [v.target.width, v.target.height] == size);
    if !fits {
        let target = RenderTarget::new(fc.gpu, size[0], size[1])?;
        let view = target
            .display
            .create_view(&wgpu::TextureViewDescriptor::default());
        let mut egui_renderer = fc.egui.renderer.write();
        let texture = match slot.take() {
            Some(old) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(
                    &fc.egui.device,
                    &view,
                    wgpu::FilterMode::Linear,
                    old.texture,
                );
                old.texture
            }
            None => egui_renderer.register_native_texture(
                &fc.egui.device,
                &view,
                wgpu::FilterMode::Linear,
            ),
        };
        *slot = Some(ViewTarget { target, texture });
    }
    Ok(slot.as_mut().expect("set above"))
}
