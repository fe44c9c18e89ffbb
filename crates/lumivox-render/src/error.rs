/// Everything that can go wrong on the GPU side, with what to do about it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    #[error(
        "no suitable GPU adapter{wanted}. Adapters found: {found}.\n\
         On headless Debian/Ubuntu install the CPU Vulkan driver (lavapipe): \
         `sudo apt-get install mesa-vulkan-drivers`. LUMIVOX_ADAPTER=cpu|gpu|<name> chooses one."
    )]
    NoAdapter { wanted: String, found: String },
    #[error("could not open a device on {adapter}: {source}")]
    RequestDevice {
        adapter: String,
        #[source]
        source: wgpu::RequestDeviceError,
    },
    #[error(
        "volume {dims:?} exceeds this GPU's 3D texture limit of {max} texels per side; \
         render it under a memory budget instead (`lumivox render --budget SIZE`, or \
         lumivox_multires with GpuVolume::upload_multires / stream_multires)"
    )]
    VolumeTooLarge { dims: [u32; 3], max: u32 },
    #[error("{0}")]
    UnsupportedVolume(String),
    /// A feature the device lacks, and what to do instead.
    #[error("{0}")]
    Unsupported(String),
    #[error("{what} needs {bytes} bytes, more than this GPU's {limit}-byte limit")]
    OverLimit {
        what: &'static str,
        bytes: u64,
        limit: u64,
    },
    #[error("image size {width}x{height} exceeds this GPU's 2D texture limit of {max}")]
    ImageTooLarge { width: u32, height: u32, max: u32 },
    #[error(transparent)]
    Scene(#[from] lumivox_scene::SceneError),
    #[error(transparent)]
    Shader(#[from] lumivox_shaders::ShaderError),
    #[error("GPU error while {during}: {message}")]
    Gpu {
        during: &'static str,
        message: String,
    },
    #[error("geometry layer: {0}")]
    Geometry(String),
    #[error("streaming the volume's blocks: {0}")]
    Stream(#[from] lumivox_multires::MultiresError),
    #[error("reading back the image failed: {0}")]
    Readback(String),
}
