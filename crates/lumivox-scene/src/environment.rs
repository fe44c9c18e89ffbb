//! HDR environment light (tutorial, Rezk-Salama's part: "Environment Light",
//! "Blind Monte-Carlo Sampling", "Sampling a Specular Lobe").
//!
//! * [`EnvironmentMap`]: linear RGB radiance over the sphere of directions,
//!   equirectangular: texel (x, y) of a W × H map is the direction at longitude
//!   φ = −2π (x + ½) / W (from +X towards −Y, so that, seen from inside with +Z up,
//!   the image runs left to right as a panorama photograph does) and polar angle
//!   θ = π (y + ½) / H from +Z, world space (RAS+: +Z is superior, "up").
//! * [`Sky`]: an environment the project generates: a sky that brightens from
//!   zenith to horizon, a ground below it and a sun disc, all in HDR.
//! * [`EnvironmentMap::irradiance_map`]: the tutorial's filtering, "for each pixel
//!   of the irradiance map, n random directions on the hemisphere, sample the
//!   environment map and average (incl. the cos term)", here with cosine-weighted
//!   directions (pdf cos θ / π), so the average itself is the Lambert term,
//!   `D(n) = (1/π) ∫_Ω+ L(ω) (n · ω) dω ≈ (1/N) Σ_k L(ω_k)`, the radiance a white Lambertian surface facing n reflects. The directions are
//!   a Hammersley set, the same for every texel (deterministic; a small bright
//!   source such as the sun is still found by only about N · Ω_sun / π of them, so
//!   its irradiance is as noisy as blind sampling makes it: use N in the
//!   thousands for HDR maps with a sun).
//! * Specular lobes `(r · v)^n`: [`sample_phong_lobe`], the ideal importance
//!   sampling θ = acos(ξ1^(1/(n+1))), φ = 2π ξ2 with pdf (n + 1)/(2π) cos^n θ; and
//!   the tutorial's simple cone blend, s = normalize(α r + (1 − α) p) for a uniform
//!   p on r's hemisphere, with α from the shininess ([`cone_blend_alpha`]: the α
//!   whose directions have the lobe's mean cosine (n + 1)/(n + 2)).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::SceneError;

/// Most specular directions per sample and frame.
pub const MAX_ENVIRONMENT_SAMPLES: u32 = 64;

/// How the specular lobe around the reflected view direction is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpecularSampling {
    /// By importance: θ = acos(ξ1^(1/(n+1))), φ = 2π ξ2 ([`sample_phong_lobe`]).
    #[default]
    Lobe,
    /// The tutorial's simple approach: uniform directions blended towards the
    /// reflection vector ([`cone_blend_direction`], α from [`cone_blend_alpha`]).
    Cone,
}

impl SpecularSampling {
    pub const ALL: [SpecularSampling; 2] = [Self::Lobe, Self::Cone];

    pub fn name(self) -> &'static str {
        match self {
            Self::Lobe => "lobe",
            Self::Cone => "cone",
        }
    }
}

impl std::str::FromStr for SpecularSampling {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown specular sampling {s:?} (lobe, cone)"))
    }
}

/// Environment light on shaded samples (`Lighting::environment`): with Phong, each
/// sample adds k_d c D(n) (the irradiance map) and k_s w S, S the mean environment
/// radiance over `samples` directions of the specular lobe (normalised, so a
/// uniform environment L gives k_s w L like a light along the reflection), new
/// directions each frame. The map itself is given to the renderer
/// (`Renderer::set_environment`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvironmentLight {
    pub enabled: bool,
    /// Scales the map's radiance.
    pub intensity: f32,
    /// Specular directions per sample and frame (0: diffuse only).
    pub samples: u32,
    pub sampling: SpecularSampling,
    /// The lobe's exponent is 1 + (shininess − 1) w, w the gradient's confidence
    /// (`Lighting::gradient_threshold`): blurry reflections where the gradient is
    /// weak. Lobe sampling only (the cone's α is fixed per frame).
    pub shininess_from_gradient: bool,
}

impl Default for EnvironmentLight {
    fn default() -> Self {
        Self {
            enabled: false,
            intensity: 1.0,
            samples: 4,
            sampling: SpecularSampling::Lobe,
            shininess_from_gradient: false,
        }
    }
}

impl EnvironmentLight {
    pub fn validate(&self) -> Result<(), SceneError> {
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(SceneError::Settings(format!(
                "environment intensity {} must be finite and ≥ 0",
                self.intensity
            )));
        }
        if self.samples > MAX_ENVIRONMENT_SAMPLES {
            return Err(SceneError::Settings(format!(
                "environment samples {} must be at most {MAX_ENVIRONMENT_SAMPLES}",
                self.samples
            )));
        }
        Ok(())
    }
}

/// Most texels on a side of an environment map.
pub const MAX_ENVIRONMENT_SIZE: u32 = 16384;

/// Linear RGB radiance over the sphere, equirectangular (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentMap {
    pub width: u32,
    pub height: u32,
    /// Row by row from θ = 0 (+Z), x fastest.
    pub radiance: Vec<[f32; 3]>,
}

/// An orthonormal basis (t, b, n) around the unit vector n.
pub fn basis_around(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() > 0.7 { Vec3::Y } else { Vec3::X };
    let t = n.cross(helper).normalize();
    (t, n.cross(t))
}

/// The k-th of n Hammersley points in [0, 1)².
pub fn hammersley(k: u32, n: u32) -> (f32, f32) {
    (
        (k as f32 + 0.5) / n as f32,
        k.reverse_bits() as f32 / 4_294_967_296.0,
    )
}

impl EnvironmentMap {
    /// A map of `width` × `height` texels from its radiance; refuses sizes that do
    /// not match the data, non-finite or negative radiance.
    pub fn new(width: u32, height: u32, radiance: Vec<[f32; 3]>) -> Result<Self, SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if width == 0
            || height == 0
            || width > MAX_ENVIRONMENT_SIZE
            || height > MAX_ENVIRONMENT_SIZE
        {
            return err(format!(
                "environment map {width} × {height}: each side must be 1..={MAX_ENVIRONMENT_SIZE}"
            ));
        }
        if radiance.len() as u64 != u64::from(width) * u64::from(height) {
            return err(format!(
                "environment map {width} × {height} with {} texels",
                radiance.len()
            ));
        }
        if let Some(bad) = radiance
            .iter()
            .find(|c| c.iter().any(|v| !v.is_finite() || *v < 0.0))
        {
            return err(format!(
                "environment radiance must be finite and ≥ 0, not {bad:?}"
            ));
        }
        Ok(Self {
            width,
            height,
            radiance,
        })
    }

    /// The same radiance `c` in every direction.
    pub fn uniform(c: [f32; 3]) -> Self {
        Self {
            width: 4,
            height: 2,
            radiance: vec![c; 8],
        }
    }

    /// The direction at continuous texel coordinates (u, v) ∈ [0, 1]² of the map.
    pub fn direction(u: f32, v: f32) -> Vec3 {
        let phi = -std::f32::consts::TAU * u;
        let theta = std::f32::consts::PI * v;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    }

    /// The direction through the centre of texel (x, y).
    pub fn texel_direction(&self, x: u32, y: u32) -> Vec3 {
        Self::direction(
            (x as f32 + 0.5) / self.width as f32,
            (y as f32 + 0.5) / self.height as f32,
        )
    }

    /// (u, v) ∈ [0, 1]² of a unit direction.
    pub fn coordinates(d: Vec3) -> (f32, f32) {
        let u = -d.y.atan2(d.x) / std::f32::consts::TAU;
        let v = d.z.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
        (u.rem_euclid(1.0), v)
    }

    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let w = i64::from(self.width);
        let h = i64::from(self.height);
        let x = x.rem_euclid(w);
        let y = y.clamp(0, h - 1);
        Vec3::from(self.radiance[(y * w + x) as usize])
    }

    /// Bilinear radiance towards the unit direction d (wrapping in longitude,
    /// clamped at the poles).
    pub fn lookup(&self, d: Vec3) -> Vec3 {
        let (u, v) = Self::coordinates(d);
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(x0, y0).lerp(self.texel(x0 + 1, y0), fx);
        let bottom = self.texel(x0, y0 + 1).lerp(self.texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }

    /// The diffuse (Lambert) map D(n) = (1/π) ∫ L(ω) max(n · ω, 0) dω of
    /// `width` × `height` texels, by `samples` cosine-weighted directions per
    /// texel (module docs).
    pub fn irradiance_map(&self, width: u32, height: u32, samples: u32) -> Self {
        let samples = samples.max(1);
        let (width, height) = (width.max(1), height.max(1));
        // Cosine-weighted directions around +Z: r = √ξ1, φ = 2π ξ2.
        let local: Vec<Vec3> = (0..samples)
            .map(|k| {
                let (a, b) = hammersley(k, samples);
                let r = a.sqrt();
                let phi = std::f32::consts::TAU * b;
                Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - a).max(0.0).sqrt())
            })
            .collect();
        let texel = |i: usize| {
            let (x, y) = (i as u32 % width, i as u32 / width);
            let n = Self::direction(
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            let (t, b) = basis_around(n);
            let sum: Vec3 = local
                .iter()
                .map(|l| self.lookup((l.x * t + l.y * b + l.z * n).normalize()))
                .sum();
            (sum / samples as f32).to_array()
        };
        // Rows in parallel, each thread a contiguous run of texels.
        let count = (width * height) as usize;
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(16);
        let chunk = count.div_ceil(threads).max(1);
        let mut radiance = vec![[0.0; 3]; count];
        std::thread::scope(|s| {
            for (c, out) in radiance.chunks_mut(chunk).enumerate() {
                let texel = &texel;
                s.spawn(move || {
                    for (k, v) in out.iter_mut().enumerate() {
                        *v = texel(c * chunk + k);
                    }
                });
            }
        });
        Self {
            width,
            height,
            radiance,
        }
    }

    /// The mean radiance over the sphere (solid-angle weighted).
    pub fn mean_radiance(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        let mut weight = 0.0;
        for y in 0..self.height {
            let theta = std::f32::consts::PI * (y as f32 + 0.5) / self.height as f32;
            let w = theta.sin();
            for x in 0..self.width {
                sum += w * Vec3::from(self.radiance[(y * self.width + x) as usize]);
                weight += w;
            }
        }
        sum / weight
    }
}

/// Texels of the irradiance map the renderer filters from an environment.
pub const IRRADIANCE_SIZE: [u32; 2] = [64, 32];
/// Cosine-weighted directions per irradiance texel.
pub const IRRADIANCE_SAMPLES: u32 = 4096;

/// An environment as the GPU holds it: the radiance rounded to rgba16float, the
/// irradiance map filtered from that and rounded likewise, and the mean radiance.
/// The renderer and the CPU twin read the same numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedEnvironment {
    pub radiance: EnvironmentMap,
    pub irradiance: EnvironmentMap,
    pub mean: [f32; 3],
    /// The path tracer's sampling density over the rounded map.
    pub importance: crate::environment_sampling::EnvironmentImportance,
}

fn f16_rounded(map: &EnvironmentMap) -> EnvironmentMap {
    EnvironmentMap {
        radiance: map
            .radiance
            .iter()
            .map(|c| c.map(|v| half::f16::from_f32(v).to_f32()))
            .collect(),
        ..*map
    }
}

impl PreparedEnvironment {
    /// Rounds, filters ([`IRRADIANCE_SIZE`], [`IRRADIANCE_SAMPLES`]) and averages.
    /// Radiance above rgba16float's range (65504) is clamped to it.
    pub fn new(map: &EnvironmentMap) -> Self {
        let clamped = EnvironmentMap {
            radiance: map
                .radiance
                .iter()
                .map(|c| c.map(|v| v.min(65504.0)))
                .collect(),
            ..*map
        };
        let radiance = f16_rounded(&clamped);
        let [w, h] = IRRADIANCE_SIZE;
        let irradiance = f16_rounded(&radiance.irradiance_map(w, h, IRRADIANCE_SAMPLES));
        let mean = radiance.mean_radiance().to_array();
        let importance = crate::environment_sampling::EnvironmentImportance::new(&radiance);
        Self {
            radiance,
            irradiance,
            mean,
            importance,
        }
    }
}

/// A generated sky (linear RGB radiance): above the horizon the colour goes from
/// `horizon` to `zenith` as √(sin elevation), below it is `ground`; a disc of
/// `sun_angular_radius_deg` around `sun_direction` (towards the sun, world space)
/// adds `sun_radiance`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sky {
    pub sun_direction: [f32; 3],
    pub sun_radiance: [f32; 3],
    pub sun_angular_radius_deg: f32,
    pub zenith: [f32; 3],
    pub horizon: [f32; 3],
    pub ground: [f32; 3],
}

impl Default for Sky {
    fn default() -> Self {
        Self {
            sun_direction: [0.5, 0.6, 0.62],
            // The sun's disc gives about as much irradiance as the rest of the sky.
            sun_radiance: [600.0, 560.0, 480.0],
            sun_angular_radius_deg: 2.0,
            zenith: [0.18, 0.32, 0.75],
            horizon: [0.85, 0.9, 1.0],
            ground: [0.2, 0.17, 0.14],
        }
    }
}

impl Sky {
    /// The radiance towards the unit direction d.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let elevation = d.z;
        let mut c = if elevation >= 0.0 {
            Vec3::from(self.horizon).lerp(Vec3::from(self.zenith), elevation.sqrt())
        } else {
            Vec3::from(self.ground)
        };
        let sun = Vec3::from(self.sun_direction).normalize_or_zero();
        if d.dot(sun) >= self.sun_angular_radius_deg.to_radians().cos() {
            c += Vec3::from(self.sun_radiance);
        }
        c
    }

    /// The sky as a `width` × `height` map; each texel averages 4 × 4 directions
    /// over its area, so the sun's disc is not lost between texel centres.
    pub fn render(&self, width: u32, height: u32) -> EnvironmentMap {
        const SUB: u32 = 4;
        let (width, height) = (width.max(1), height.max(1));
        let mut radiance = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let mut sum = Vec3::ZERO;
                for j in 0..SUB {
                    for i in 0..SUB {
                        let u = (x as f32 + (i as f32 + 0.5) / SUB as f32) / width as f32;
                        let v = (y as f32 + (j as f32 + 0.5) / SUB as f32) / height as f32;
                        sum += self.radiance(EnvironmentMap::direction(u, v));
                    }
                }
                radiance.push((sum / (SUB * SUB) as f32).to_array());
            }
        }
        EnvironmentMap {
            width,
            height,
            radiance,
        }
    }
}

/// A direction of the lobe cos^n θ around +Z by importance, from ξ ∈ [0, 1)²:
/// θ = acos(ξ1^(1/(n+1))), φ = 2π ξ2; and its pdf (n + 1)/(2π) cos^n θ.
pub fn sample_phong_lobe(n: f32, xi1: f32, xi2: f32) -> (Vec3, f32) {
    let cos_theta = xi1.powf(1.0 / (n + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * xi2;
    let pdf = (n + 1.0) / std::f32::consts::TAU * cos_theta.powf(n);
    (
        Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta),
        pdf,
    )
}

/// The tutorial's cone blend around the unit direction r: p (a unit vector,
/// uniform over the sphere) is negated into r's hemisphere and blended,
/// s = normalize(α r + (1 − α) p).
pub fn cone_blend_direction(r: Vec3, p: Vec3, alpha: f32) -> Vec3 {
    let p = if r.dot(p) < 0.0 { -p } else { p };
    (alpha * r + (1.0 - alpha) * p).normalize()
}

/// The blend weight α at which cone-blended directions have the mean cosine
/// (n + 1)/(n + 2) of the lobe cos^n θ (bisection over 1024 fixed directions).
pub fn cone_blend_alpha(n: f32) -> f32 {
    let target = (n + 1.0) / (n + 2.0);
    // Uniform directions on the hemisphere around +Z: cos θ = ξ1.
    let samples: Vec<Vec3> = (0..1024)
        .map(|k| {
            let (a, b) = hammersley(k, 1024);
            let s = (1.0 - a * a).sqrt();
            let phi = std::f32::consts::TAU * b;
            Vec3::new(s * phi.cos(), s * phi.sin(), a)
        })
        .collect();
    let mean_cos = |alpha: f32| {
        samples
            .iter()
            .map(|p| cone_blend_direction(Vec3::Z, *p, alpha).z)
            .sum::<f32>()
            / samples.len() as f32
    };
    let (mut lo, mut hi) = (0.0_f32, 1.0_f32);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if mean_cos(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_coordinates_invert_each_other() {
        for (u, v) in [(0.1, 0.2), (0.6, 0.5), (0.95, 0.9)] {
            let (u2, v2) = EnvironmentMap::coordinates(EnvironmentMap::direction(u, v));
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5, "{u} {v}");
        }
        assert!((EnvironmentMap::direction(0.3, 0.0) - Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn a_uniform_environment_filters_to_itself() {
        let e = EnvironmentMap::uniform([0.5, 1.0, 2.0]);
        let d = e.irradiance_map(16, 8, 64);
        for c in &d.radiance {
            for (k, want) in [0.5, 1.0, 2.0].into_iter().enumerate() {
                assert!((c[k] - want).abs() < 1e-5, "{c:?}");
            }
        }
    }

    #[test]
    fn a_cosine_sky_filters_to_the_closed_form() {
        // L(ω) = max(ω_z, 0): facing up D = (1/π) ∫ cos² θ dω = 2/3; facing down 0;
        // facing the horizon (1/π) ∫ max(ω_z,0) max(ω_x,0) dω
        // = (1/π) ∫_0^{π/2} cos θ sin² θ dθ ∫_{−π/2}^{π/2} cos φ dφ = 2 / (3π).
        let (w, h) = (256, 128);
        let mut radiance = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let d = EnvironmentMap::direction(
                    (x as f32 + 0.5) / w as f32,
                    (y as f32 + 0.5) / h as f32,
                );
                radiance.push([d.z.max(0.0); 3]);
            }
        }
        let e = EnvironmentMap::new(w, h, radiance).unwrap();
        let d = e.irradiance_map(64, 32, 4096);
        let at = |dir: Vec3| d.lookup(dir).x;
        assert!((at(Vec3::Z) - 2.0 / 3.0).abs() < 0.01, "{}", at(Vec3::Z));
        assert!(at(-Vec3::Z).abs() < 0.01, "{}", at(-Vec3::Z));
        let side = 2.0 / (3.0 * std::f32::consts::PI);
        assert!((at(Vec3::X) - side).abs() < 0.01, "{}", at(Vec3::X));
    }

    #[test]
    fn the_sky_is_brighter_towards_the_sun() {
        // A sun 5° across each way: blind sampling finds a smaller one only with
        // many more directions.
        let sky = Sky {
            sun_angular_radius_deg: 5.0,
            sun_radiance: [320.0, 300.0, 260.0],
            ..Sky::default()
        };
        let map = sky.render(128, 64);
        let d = map.irradiance_map(32, 16, 1024);
        let sun = Vec3::from(sky.sun_direction).normalize();
        let towards = d.lookup(sun).length();
        let away = d.lookup(-sun).length();
        assert!(towards > 5.0 * away, "{towards} vs {away}");
        // The disc survives the 4 × 4 supersampling.
        assert!(map.radiance.iter().any(|c| c[0] > 100.0));
    }

    #[test]
    fn the_lobe_sampler_has_the_lobe_s_mean_cosine_and_a_constant_weight() {
        for n in [1.0_f32, 10.0, 100.0] {
            let m = 4096;
            let mut mean_cos = 0.0;
            for k in 0..m {
                let (a, b) = hammersley(k, m);
                let (d, pdf) = sample_phong_lobe(n, a, b);
                mean_cos += d.z;
                // f / p is the lobe's integral 2π / (n + 1) for every sample.
                let weight = d.z.powf(n) / pdf;
                assert!((weight - std::f32::consts::TAU / (n + 1.0)).abs() < 1e-3 * weight);
            }
            mean_cos /= m as f32;
            let want = (n + 1.0) / (n + 2.0);
            assert!(
                (mean_cos - want).abs() < 2e-3,
                "n {n}: {mean_cos} vs {want}"
            );
        }
    }

    #[test]
    fn the_cone_blend_matches_the_lobe_s_mean_cosine() {
        let mut previous = 0.0;
        for n in [1.0_f32, 10.0, 100.0] {
            let alpha = cone_blend_alpha(n);
            assert!(alpha > previous, "α grows with the shininess");
            previous = alpha;
            let mut mean = 0.0;
            for k in 0..2048 {
                // Uniform on the sphere: z uniform in [−1, 1].
                let (a, b) = hammersley(k, 2048);
                let z = 1.0 - 2.0 * a;
                let s = (1.0 - z * z).max(0.0).sqrt();
                let phi = std::f32::consts::TAU * b;
                let p = Vec3::new(s * phi.cos(), s * phi.sin(), z);
                mean += cone_blend_direction(Vec3::Z, p, alpha).z;
            }
            mean /= 2048.0;
            assert!((mean - (n + 1.0) / (n + 2.0)).abs() < 0.01, "n {n}: {mean}");
        }
    }

    #[test]
    fn bad_maps_are_refused() {
        assert!(EnvironmentMap::new(0, 1, vec![]).is_err());
        assert!(EnvironmentMap::new(2, 2, vec![[0.0; 3]; 3]).is_err());
        assert!(EnvironmentMap::new(1, 1, vec![[f32::NAN, 0.0, 0.0]]).is_err());
        assert!(EnvironmentMap::new(1, 1, vec![[-1.0, 0.0, 0.0]]).is_err());
    }
}
