//! Adapter choice and device creation.
//!
//! `AdapterChoice::Auto` prefers a discrete GPU, then an integrated one, then any
//! other, and the CPU (Mesa lavapipe) last. `LUMIVOX_ADAPTER=cpu|gpu|<substring of the
//! adapter name>` overrides it. The device is opened with the adapter's own limits
//! (so large volumes fit) and with the optional features the kernels can use:
//! 16-bit normalised textures, filterable 32-bit float textures and timestamp
//! queries (GPU time per pass). A host that opens its own device (a GUI toolkit's,
//! say) asks for the same with [`GpuContext::device_descriptor`], picks the adapter
//! with [`AdapterChoice::pick`], and wraps the result with [`GpuContext::from_parts`].

use lumivox_scene::texels::TexelCaps;

use crate::RenderError;

/// Keeps Mesa's Vulkan device-select layer quiet on a headless machine.
///
/// The layer (installed with `mesa-vulkan-drivers`) asks a Wayland compositor which
/// GPU drives the screen, so that it can list that one first. With no session to ask
/// (no `WAYLAND_DISPLAY` and no valid `XDG_RUNTIME_DIR`) libwayland prints
/// `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` each time the
/// adapters are listed. lumivox ranks adapters itself ([`AdapterChoice`]), so the
/// layer has nothing to add there: this sets `NODEVICE_SELECT=1`, the layer's own
/// switch, in exactly that case, unless the user set it.
///
/// # Safety
/// It writes the process environment, so it must run before any other thread that
/// might read or write it has started: first thing in `main`.
#[allow(unsafe_code)]
pub unsafe fn quiet_headless_device_select() {
    let wayland = std::env::var_os("WAYLAND_DISPLAY").is_some_and(|d| !d.is_empty());
    let runtime_dir =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    if !wayland && !runtime_dir && std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: the caller guarantees that no other thread runs yet.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum AdapterChoice {
    #[default]
    Auto,
    /// A software adapter (device type CPU).
    Cpu,
    /// Any hardware adapter.
    Gpu,
    /// The first adapter whose name contains this (case-insensitive).
    Name(String),
}

impl AdapterChoice {
    /// Reads `LUMIVOX_ADAPTER`; unset or empty means [`AdapterChoice::Auto`].
    pub fn from_env() -> Self {
        match std::env::var("LUMIVOX_ADAPTER")
            .ok()
            .as_deref()
            .map(str::trim)
        {
            None | Some("") | Some("auto") => Self::Auto,
            Some("cpu") => Self::Cpu,
            Some("gpu") => Self::Gpu,
            Some(name) => Self::Name(name.to_owned()),
        }
    }

    /// The adapter this choice takes of `adapters`: the best-ranked usable one
    /// (compute shaders and f16 unpacking) that matches, or an error that lists them.
    pub fn pick(&self, mut adapters: Vec<wgpu::Adapter>) -> Result<wgpu::Adapter, RenderError> {
        let choice = self;
        adapters.sort_by_key(|a| {
            let info = a.get_info();
            // Vulkan/Metal/DX12 before GL for the same device.
            (
                rank(info.device_type),
                u32::from(info.backend == wgpu::Backend::Gl),
            )
        });
        let found = if adapters.is_empty() {
            "none".to_owned()
        } else {
            adapters
                .iter()
                .map(|a| {
                    let i = a.get_info();
                    format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend)
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        let usable = |a: &wgpu::Adapter| {
            // The kernels need compute shaders and f16 unpacking (see
            // lumivox_shaders::REQUIRED_CAPABILITIES); old GL adapters lack them.
            let needed =
                wgpu::DownlevelFlags::COMPUTE_SHADERS | wgpu::DownlevelFlags::SHADER_F16_IN_F32;
            a.get_downlevel_capabilities().flags.contains(needed)
        };
        adapters
            .into_iter()
            .filter(usable)
            .find(|a| {
                let info = a.get_info();
                match choice {
                    AdapterChoice::Auto => true,
                    AdapterChoice::Cpu => info.device_type == wgpu::DeviceType::Cpu,
                    AdapterChoice::Gpu => info.device_type != wgpu::DeviceType::Cpu,
                    AdapterChoice::Name(n) => info.name.to_lowercase().contains(&n.to_lowercase()),
                }
            })
            .ok_or_else(|| RenderError::NoAdapter {
                wanted: choice.describe(),
                found,
            })
    }

    fn describe(&self) -> String {
        match self {
            Self::Auto => String::new(),
            Self::Cpu => " of type CPU (LUMIVOX_ADAPTER=cpu)".into(),
            Self::Gpu => " of type GPU (LUMIVOX_ADAPTER=gpu)".into(),
            Self::Name(n) => format!(" named like {n:?} (LUMIVOX_ADAPTER)"),
        }
    }
}

/// An open device and what it can do.
#[derive(Debug)]
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

fn rank(ty: wgpu::DeviceType) -> u32 {
    match ty {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

impl GpuContext {
    /// Opens a device on the adapter `LUMIVOX_ADAPTER` asks for (default: best).
    pub fn new() -> Result<Self, RenderError> {
        Self::with_choice(&AdapterChoice::from_env())
    }

    pub fn with_choice(choice: &AdapterChoice) -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let adapter = choice.pick(adapters)?;
        let info = adapter.get_info();
        let descriptor = Self::device_descriptor(&adapter);
        let (device, queue) =
            pollster::block_on(adapter.request_device(&descriptor)).map_err(|source| {
                RenderError::RequestDevice {
                    adapter: info.name.clone(),
                    source,
                }
            })?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            info,
        })
    }

    /// What to ask `adapter` for: its own limits and the optional features the
    /// kernels use, where it has them.
    pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
        let optional = wgpu::Features::TEXTURE_FORMAT_16BIT_NORM
            | wgpu::Features::FLOAT32_FILTERABLE
            | wgpu::Features::TIMESTAMP_QUERY;
        wgpu::DeviceDescriptor {
            label: Some("lumivox"),
            required_features: adapter.features() & optional,
            required_limits: adapter.limits(),
            ..Default::default()
        }
    }

    /// Wraps a device some other part of the host opened (best with
    /// [`GpuContext::device_descriptor`]), so that the renderer and the host share it.
    pub fn from_parts(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> Self {
        let info = adapter.get_info();
        Self {
            instance,
            adapter,
            device,
            queue,
            info,
        }
    }

    /// A one-line description: name, type and backend.
    pub fn adapter_summary(&self) -> String {
        format!(
            "{} ({:?}, {:?}, driver {})",
            self.info.name, self.info.device_type, self.info.backend, self.info.driver_info
        )
    }

    pub fn texel_caps(&self) -> TexelCaps {
        let f = self.device.features();
        TexelCaps {
            norm16: f.contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM),
            float32_filterable: f.contains(wgpu::Features::FLOAT32_FILTERABLE),
        }
    }

    /// Runs `f` inside a validation error scope and turns a captured error into
    /// [`RenderError::Gpu`], so bad resources are messages, not panics.
    pub fn scoped<T>(
        &self,
        during: &'static str,
        f: impl FnOnce(&wgpu::Device) -> T,
    ) -> Result<T, RenderError> {
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let value = f(&self.device);
        let oom_err = pollster::block_on(oom.pop());
        let validation_err = pollster::block_on(validation.pop());
        match oom_err.or(validation_err) {
            Some(e) => Err(RenderError::Gpu {
                during,
                message: error_message(e),
            }),
            None => Ok(value),
        }
    }

    /// Blocks until all submitted work has finished.
    pub fn wait_idle(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu {
                during: "waiting for the GPU",
                message: e.to_string(),
            })
    }
}

/// What went wrong, in full: a validation error's `Display` may hold only its kind,
/// with the reason in its sources.
fn error_message(e: wgpu::Error) -> String {
    let mut causes = Vec::new();
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        causes.push(c.to_string());
        cause = c.source();
    }
    if causes.is_empty() {
        e.to_string()
    } else {
        causes.join(": ")
    }
}
