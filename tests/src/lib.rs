//! Shared harness for the GPU tests.
//!
//! - [`gpu`]: one device per test binary, the CPU adapter unless `LUMIVOX_ADAPTER`
//!   says otherwise. Without an adapter every GPU test fails loudly: none passes
//!   by skipping.
//! - [`Case`]: a volume, TF, camera and settings, rendered on the GPU and by the
//!   CPU twin from identical inputs.
//! - [`image_check`]: compares a render with a committed reference PNG by mean
//!   CIE ΔE*ab (CIE 1976), writing the actual and difference images under
//!   `target/image-tests/` on failure; `LUMIVOX_BLESS=1` rewrites the references.

use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use lumivox::texels::{TexelFormat, Texels};
use lumivox::volume::VoxelData;
use lumivox::{
    AdapterChoice, Camera, Frame, GpuContext, GpuVolume, RenderSettings, RenderTarget, Renderer,
    TransferFunction, Volume,
};

/// The test device: `LUMIVOX_ADAPTER` if set, else the CPU adapter (lavapipe), so
/// that results match the committed references.
pub fn gpu() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        let choice = match AdapterChoice::from_env() {
            AdapterChoice::Auto => AdapterChoice::Cpu,
            other => other,
        };
        match GpuContext::with_choice(&choice) {
            Ok(ctx) => {
                eprintln!("lumivox tests on {}", ctx.adapter_summary());
                ctx
            }
            Err(e) => panic!("GPU TESTS NEED AN ADAPTER and none could be opened: {e}"),
        }
    })
}

/// One renderer per test binary; tests take turns on it.
pub fn renderer() -> std::sync::MutexGuard<'static, Renderer> {
    static R: OnceLock<Mutex<Renderer>> = OnceLock::new();
    R.get_or_init(|| Mutex::new(Renderer::new(gpu()).expect("renderer")))
        .lock()
        .unwrap_or_else(|p| p.into_inner())
}

/// The generated sky with a dim, wide sun (40 over 6°), 64 × 32: radiance in a
/// range where absolute differences mean something.
pub fn dim_sky() -> lumivox::environment::PreparedEnvironment {
    lumivox::environment::PreparedEnvironment::new(
        &lumivox::Sky {
            sun_radiance: [40.0, 38.0, 34.0],
            sun_angular_radius_deg: 6.0,
            ..lumivox::Sky::default()
        }
        .render(64, 32),
    )
}

/// Everything that defines a frame.
#[derive(Debug, Clone)]
pub struct Case {
    pub volume: Volume,
    pub tf: TransferFunction,
    pub camera: Camera,
    pub settings: RenderSettings,
    pub size: [u32; 2],
}

impl Case {
    pub fn gpu(&self) -> Frame {
        self.gpu_with_environment(None)
    }

    /// [`Case::gpu`] with the volume stored in `layout` (not the device's
    /// preferred one), skipping bricks of the default size.
    pub fn gpu_in_layout(&self, layout: lumivox::VolumeLayout) -> Frame {
        let ctx = gpu();
        let gv = GpuVolume::upload_with_layout(
            ctx,
            &self.volume,
            lumivox::bricks::DEFAULT_BRICK_SIZE,
            layout,
        )
        .expect("upload");
        assert_eq!(gv.layout, layout);
        self.render_uploaded(&gv, None)
    }

    /// [`Case::gpu`] lit by `environment` where the settings ask for one.
    pub fn gpu_with_environment(
        &self,
        environment: Option<&lumivox::environment::PreparedEnvironment>,
    ) -> Frame {
        let gv = GpuVolume::upload(gpu(), &self.volume).expect("upload");
        self.render_uploaded(&gv, environment)
    }

    fn render_uploaded(
        &self,
        gv: &GpuVolume,
        environment: Option<&lumivox::environment::PreparedEnvironment>,
    ) -> Frame {
        let ctx = gpu();
        let mut target = RenderTarget::new(ctx, self.size[0], self.size[1]).expect("target");
        let mut r = renderer();
        if let Some(env) = environment {
            r.set_environment(ctx, env).expect("environment");
        }
        if let Some(h) = self.local_histograms() {
            r.set_local_histograms(ctx, gv, h).expect("histograms");
        }
        r.render_frame(ctx, gv, &self.tf, &self.camera, &self.settings, &mut target)
            .expect("render")
    }

    /// Runs `f` on the CPU twin's inputs: exactly what the GPU gets for this case.
    pub fn with_twin<R>(&self, f: impl FnOnce(&lumivox_reference::raycast::Inputs<'_>) -> R) -> R {
        self.with_twin_ambient(false, f)
    }

    /// [`Case::with_twin`]; with `brute_force`, local ambient occlusion is evaluated
    /// at every sample instead of read from the map, and global light's
    /// in-scattering map is built from the direct light by full ray integration
    /// instead of the segments and the SVR (the brute-force references).
    pub fn with_twin_ambient<R>(
        &self,
        brute_force: bool,
        f: impl FnOnce(&lumivox_reference::raycast::Inputs<'_>) -> R,
    ) -> R {
        self.with_twin_environment(None, brute_force, f)
    }

    /// [`Case::with_twin_ambient`] with the environment the frame is lit by.
    pub fn with_twin_environment<R>(
        &self,
        env_light: Option<&lumivox::environment::PreparedEnvironment>,
        brute_force: bool,
        f: impl FnOnce(&lumivox_reference::raycast::Inputs<'_>) -> R,
    ) -> R {
        let ctx = gpu();
        let gv = GpuVolume::upload(ctx, &self.volume).expect("upload");
        let texels = Texels::encode(
            &self.volume,
            TexelFormat::choose(&self.volume, ctx.texel_caps()),
        );
        let table = Renderer::transfer_table(&self.tf, &self.settings);
        let u = Renderer::uniforms(&gv, &self.camera, &self.settings, self.size).expect("uniforms");
        let (_, distance) = lumivox_reference::bricks::frame_bricks(
            &texels,
            &gv.bricks.layout,
            &u,
            &table,
            self.settings.mode,
        );
        let base = lumivox_reference::raycast::Inputs {
            multires: None,
            texels: &texels,
            tf_table: &table,
            u: &u,
            brick_distance: &distance,
            geometry: None,
            light: None,
        };
        let variant = lumivox::passes::raycast::RaycastVariant::lighting(&self.settings);
        if variant.shading == 0
            && variant.ambient == 0
            && variant.global == 0
            && variant.light_map == 0
        {
            return f(&base);
        }
        // The lit pipeline: the twin builds the caches the frame reads itself.
        let mut l =
            Renderer::lighting_uniforms(&gv, &self.tf, &self.camera, &self.settings, self.size)
                .expect("lighting uniforms");
        if let Some(env) = env_light {
            l.env_mean = env
                .mean
                .map(|m| m * self.settings.lighting.environment.intensity);
        }
        let lighting = &self.settings.lighting;
        let caches = TwinCaches::build(&base, &l, &texels, variant, lighting);
        let lao = Renderer::lao_uniforms(&gv, &self.tf, &self.settings, 0, lighting.lao.directions);
        let global_map = (variant.global == 1).then(|| {
            let g = self.global_uniforms(&gv);
            self.twin_global_light(&base, &l, &g, brute_force).scatter
        });
        let global_dims = lighting.global_light.map_dims(self.volume.dims());
        let lao_map = (variant.ambient == 1 && !brute_force)
            .then(|| lumivox_reference::occlusion::lao_map(&base, &lao, None));
        let histograms = self.local_histograms();
        let environment = histograms.as_ref().map(|h| h.environment(&self.tf));
        let ambient_source = match (&lao_map, &histograms, &environment) {
            (Some(data), _, _) => Some(lumivox_reference::occlusion::AmbientSource::Map {
                data,
                dims: lao.map_dims,
            }),
            (None, Some(h), Some(environment)) if variant.ambient == 2 => {
                Some(lumivox_reference::occlusion::AmbientSource::Dao {
                    clusters: &h.cluster_of,
                    grid: h.grid_dims,
                    environment,
                })
            }
            (None, _, _) if variant.ambient == 1 => {
                Some(lumivox_reference::occlusion::AmbientSource::Direct(&lao))
            }
            _ => None,
        };
        f(&lumivox_reference::raycast::Inputs {
            multires: None,
            light: Some(lumivox_reference::lighting::LightInputs {
                l: &l,
                shading: variant.shading,
                gradient: variant.gradient,
                shadows: variant.shadows,
                gradients: caches.gradients.as_deref(),
                shadow_volume: caches.shadow_volume.as_deref(),
                shadow_map: caches.shadow_map.as_deref(),
                deep_shadow_map: caches.deep_shadow_map.as_deref(),
                ambient: variant.ambient,
                ambient_source,
                global: variant.global,
                global_map: global_map.as_deref().map(|m| (m, global_dims)),
                environment: variant.environment,
                environment_maps: env_light,
                light_map: variant.light_map,
                light_map_data: caches.light_map.as_deref(),
            }),
            ..base
        })
    }

    /// The global-light kernels' uniforms for all J directions at once.
    pub fn global_uniforms(&self, gv: &GpuVolume) -> lumivox::gpu_data::GlobalUniforms {
        let j = self.settings.lighting.global_light.directions;
        Renderer::global_uniforms(gv, &self.tf, &self.settings, 0, j)
    }

    /// The twin's global light: segments, SVR and the in-scattering map (built
    /// from full ray integration instead of the first two with `brute_force`).
    pub fn twin_global_light(
        &self,
        inp: &lumivox_reference::raycast::Inputs<'_>,
        l: &lumivox::gpu_data::LightingUniforms,
        g: &lumivox::gpu_data::GlobalUniforms,
        brute_force: bool,
    ) -> lumivox::GlobalLightMaps {
        use lumivox_reference::global_light as twin;
        let segments = twin::segments(inp, l, g);
        let svr = twin::svr(inp, l, g, &segments);
        let source = if brute_force {
            twin::DirectLight::FullIntegration
        } else {
            twin::DirectLight::Piecewise {
                segments: &segments,
                svr: &svr,
            }
        };
        let scatter = twin::scatter(inp, l, g, source, None);
        lumivox::GlobalLightMaps {
            segments,
            svr,
            scatter,
        }
    }

    /// Dynamic ambient occlusion's histograms, when the case uses it.
    pub fn local_histograms(&self) -> Option<lumivox::LocalHistograms> {
        let l = &self.settings.lighting;
        (l.ambient_occlusion == lumivox::AmbientOcclusion::Dao).then(|| {
            lumivox::LocalHistograms::compute(&self.volume, self.settings.value_range(), &l.dao)
                .expect("local histograms")
        })
    }

    /// The CPU twin's image.
    pub fn cpu(&self) -> Vec<[f32; 4]> {
        self.with_twin(|inputs| lumivox_reference::raycast::render(inputs, self.settings.mode))
    }

    /// The CPU image with local ambient occlusion evaluated at each sample, no map.
    pub fn cpu_direct_lao(&self) -> Vec<[f32; 4]> {
        self.with_twin_ambient(true, |inputs| {
            lumivox_reference::raycast::render(inputs, self.settings.mode)
        })
    }

    /// The first-surface-hit images (`RenderTarget::surface`) of the GPU and the twin.
    pub fn surface_hits(&self, ctx: &GpuContext) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
        let gv = GpuVolume::upload(ctx, &self.volume).expect("upload");
        let mut target = RenderTarget::new(ctx, self.size[0], self.size[1]).expect("target");
        renderer()
            .render(
                ctx,
                &gv,
                &self.tf,
                &self.camera,
                &self.settings,
                &mut target,
            )
            .expect("render");
        let gpu = target.read_surface(ctx).expect("read surface hits");
        let [w, h] = self.size;
        let cpu = self.with_twin(|inputs| {
            (0..h)
                .flat_map(|y| (0..w).map(move |x| [x, y]))
                .map(|p| {
                    lumivox_reference::raycast::first_surface_hit(inputs, self.settings.mode, p)
                        .to_array()
                })
                .collect()
        });
        (gpu, cpu)
    }

    pub fn pixel(frame: &Frame, x: u32, y: u32) -> [f32; 4] {
        frame.linear[(y * frame.width + x) as usize]
    }
}

/// The light caches a lit frame reads, built by the CPU twins of their kernels.
#[derive(Debug, Default)]
pub struct TwinCaches {
    pub gradients: Option<Vec<[f32; 4]>>,
    pub shadow_volume: Option<Vec<[f32; 4]>>,
    pub shadow_map: Option<Vec<f32>>,
    pub deep_shadow_map: Option<Vec<[f32; 4]>>,
    pub light_map: Option<Vec<[f32; 4]>>,
}

impl TwinCaches {
    pub fn build(
        inp: &lumivox_reference::raycast::Inputs<'_>,
        l: &lumivox::gpu_data::LightingUniforms,
        texels: &Texels<'_>,
        variant: lumivox::passes::raycast::RaycastVariant,
        lighting: &lumivox::Lighting,
    ) -> Self {
        use lumivox_reference::shadows;
        let sobel = lighting.gradient == lumivox::GradientFilter::Sobel;
        Self {
            gradients: (variant.gradient == 2).then(|| shadows::gradient_volume(texels, sobel)),
            shadow_volume: (variant.shadows == 3).then(|| {
                if lighting.sweeps_shadow_volume() {
                    shadows::shadow_volume_sweep(inp, l)
                } else {
                    shadows::shadow_volume_rays(inp, l)
                }
            }),
            shadow_map: (variant.shadows == 4).then(|| shadows::shadow_map(inp, l)),
            deep_shadow_map: (variant.shadows == 5).then(|| shadows::deep_shadow_map(inp, l)),
            light_map: (variant.light_map == 1).then(|| shadows::light_map_sweep(inp, l)),
        }
    }
}

/// The largest per-channel difference between two linear images.
pub fn max_abs_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len(), "image sizes differ");
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f32::max)
}

/// The largest change of any channel between neighbouring entries of the TF table
/// the kernels read for `settings`. Classification takes the nearest entry, so a
/// scalar that rounds the other way (the same sample at another atlas position, or
/// from another filter order) changes its classified colour by at most this much:
/// the bound for comparisons of images that should be equal but for such roundings.
pub fn tf_entry_step(tf: &TransferFunction, settings: &RenderSettings) -> f32 {
    Renderer::transfer_table(tf, settings)
        .windows(2)
        .flat_map(|w| (0..4).map(move |c| (w[1][c] - w[0][c]).abs()))
        .fold(0.0, f32::max)
}

/// A volume from a function of the voxel index.
pub fn volume_from_fn(dims: [u32; 3], f: impl Fn(u32, u32, u32) -> f32) -> Volume {
    let mut data = Vec::new();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                data.push(f(x, y, z));
            }
        }
    }
    Volume::new(dims, VoxelData::F32(data)).expect("volume")
}

pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

// ---- perceptual image comparison ----

pub use lumivox::compare::{delta_e, srgb8_to_lab};

/// Thresholds on the ΔE*ab statistics of an image comparison.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    pub mean_delta_e: f32,
    /// At most this fraction of pixels may exceed `outlier_delta_e`.
    pub outlier_fraction: f32,
    pub outlier_delta_e: f32,
}

/// Compares `actual` with `tests/references/NAME.png`; blesses with `LUMIVOX_BLESS=1`.
pub fn image_check(name: &str, actual: &image::RgbaImage, tol: Tolerance) {
    let reference_path = workspace_root()
        .join("tests/references")
        .join(format!("{name}.png"));
    let out_dir = workspace_root().join("target/image-tests");
    if std::env::var("LUMIVOX_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(reference_path.parent().expect("dir")).expect("mkdir");
        actual.save(&reference_path).expect("write reference");
        eprintln!("blessed {}", reference_path.display());
        return;
    }
    let reference = image::open(&reference_path)
        .unwrap_or_else(|e| {
            panic!(
                "missing reference {} ({e}); run with LUMIVOX_BLESS=1 to create it",
                reference_path.display()
            )
        })
        .to_rgba8();
    assert_eq!(
        reference.dimensions(),
        actual.dimensions(),
        "{name}: size differs from the reference"
    );
    let de = delta_e(actual, &reference);
    let mean = de.iter().sum::<f32>() / de.len() as f32;
    let outliers = de.iter().filter(|&&d| d > tol.outlier_delta_e).count() as f32 / de.len() as f32;
    let pass = mean <= tol.mean_delta_e && outliers <= tol.outlier_fraction;
    if !pass {
        std::fs::create_dir_all(&out_dir).expect("mkdir");
        actual
            .save(out_dir.join(format!("{name}-actual.png")))
            .expect("write actual");
        let (w, h) = actual.dimensions();
        let diff = image::RgbaImage::from_fn(w, h, |x, y| {
            let d = (de[(y * w + x) as usize] * 10.0).min(255.0) as u8;
            image::Rgba([d, d / 2, 0, 255])
        });
        diff.save(out_dir.join(format!("{name}-diff.png")))
            .expect("write diff");
    }
    assert!(
        pass,
        "{name}: mean ΔE {mean:.3} (max {}), {:.2}% of pixels above ΔE {} (max {:.2}%); actual and diff in {}",
        tol.mean_delta_e,
        outliers * 100.0,
        tol.outlier_delta_e,
        tol.outlier_fraction * 100.0,
        out_dir.display()
    );
    eprintln!(
        "{name}: mean ΔE {mean:.4}, {:.3}% outliers",
        outliers * 100.0
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_e_is_zero_for_equal_and_large_for_black_white() {
        let a = image::RgbaImage::from_pixel(2, 2, image::Rgba([0, 0, 0, 255]));
        let b = image::RgbaImage::from_pixel(2, 2, image::Rgba([255, 255, 255, 255]));
        assert!(delta_e(&a, &a).iter().all(|&d| d == 0.0));
        assert!(delta_e(&a, &b).iter().all(|&d| (d - 100.0).abs() < 0.1));
    }
}
