//! Twins of the light-cache kernels: `gradient_volume.wgsl`,
//! `shadow_volume_rays.wgsl`, `shadow_volume_sweep.wgsl`, `shadow_map.wgsl` and
//! `deep_shadow_map.wgsl`. Keep in step with the WGSL.

use glam::{Mat3, Mat4, UVec3, Vec3};
use lumivox_scene::gpu_data::LightingUniforms;
use lumivox_scene::texels::Texels;

use crate::lighting::{light_texel_march, soft_transmittance, step_optical_depth, to_light};
use crate::raycast::{
    Inputs, classify, kept, normalised_scalar, pixel_random, position_at, step_t,
};

// ---- gradient_volume.wgsl ----

/// ∇ of the raw texel value per voxel and the raw value, at every voxel centre;
/// `sobel` picks the 3×3×3 Sobel operator over central differences.
pub fn gradient_volume(texels: &Texels<'_>, sobel: bool) -> Vec<[f32; 4]> {
    let [nx, ny, nz] = texels.dims;
    let texel = |x: i64, y: i64, z: i64| {
        let c = |v: i64, n: u32| v.clamp(0, i64::from(n) - 1) as usize;
        texels.texel(c(x, nx) + nx as usize * (c(y, ny) + ny as usize * c(z, nz)))
    };
    let weight = |o: i64| if o == 0 { 2.0 } else { 1.0 };
    let mut out = Vec::with_capacity((nx * ny * nz) as usize);
    for z in 0..i64::from(nz) {
        for y in 0..i64::from(ny) {
            for x in 0..i64::from(nx) {
                let mut g = Vec3::ZERO;
                if sobel {
                    for k in -1..=1 {
                        for j in -1..=1 {
                            for i in -1..=1 {
                                let s = texel(x + i, y + j, z + k);
                                g += s * Vec3::new(
                                    i as f32 * weight(j) * weight(k),
                                    j as f32 * weight(i) * weight(k),
                                    k as f32 * weight(i) * weight(j),
                                );
                            }
                        }
                    }
                    g /= 32.0;
                } else {
                    g = 0.5
                        * Vec3::new(
                            texel(x + 1, y, z) - texel(x - 1, y, z),
                            texel(x, y + 1, z) - texel(x, y - 1, z),
                            texel(x, y, z + 1) - texel(x, y, z - 1),
                        );
                }
                out.push(g.extend(texel(x, y, z)).to_array());
            }
        }
    }
    out
}

// ---- shadow_volume_rays.wgsl ----

pub fn shadow_voxel_position(inp: &Inputs<'_>, l: &LightingUniforms, v: UVec3) -> Vec3 {
    let voxel = (v.as_vec3() + 0.5) * l.shadow_volume_downsample;
    (voxel / Vec3::from(inp.u.volume_dims)).clamp(Vec3::ZERO, Vec3::ONE)
}

fn for_each_voxel(dims: [u32; 3], mut f: impl FnMut(UVec3)) {
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                f(UVec3::new(x, y, z));
            }
        }
    }
}

/// The shadow volume by a soft shadow ray from every shadow-voxel centre, x fastest.
pub fn shadow_volume_rays(inp: &Inputs<'_>, l: &LightingUniforms) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    for_each_voxel(l.shadow_volume_dims, |v| {
        let p = shadow_voxel_position(inp, l, v);
        let rotation = std::f32::consts::TAU * pixel_random([v.x, v.y], v.z);
        let t = soft_transmittance(inp, l, 0, p, rotation, false);
        out.push(t.extend(1.0).to_array());
    });
    out
}

// ---- shadow_volume_sweep.wgsl ----

/// The shadow volume by the slice sweep (directional key light), x fastest.
pub fn shadow_volume_sweep(inp: &Inputs<'_>, l: &LightingUniforms) -> Vec<[f32; 4]> {
    sweep(inp, l, false)
}

/// The light map (`LIGHT_MAP = 1`): mix(T, I, s) per shadow-volume voxel.
pub fn light_map_sweep(inp: &Inputs<'_>, l: &LightingUniforms) -> Vec<[f32; 4]> {
    sweep(inp, l, true)
}

/// Bilinear value of `slice` (`sx` × `sy` per direction, direction `s`) at c; 1
/// outside it.
fn previous_slice(slice: &[Vec3], s: usize, sx: usize, sy: usize, c: [f32; 2]) -> Vec3 {
    let base = [c[0].floor(), c[1].floor()];
    let f = [c[0] - base[0], c[1] - base[1]];
    let mut t = Vec3::ZERO;
    for corner in 0..4 {
        let o = [(corner & 1) as i64, (corner >> 1) as i64];
        let texel = [base[0] as i64 + o[0], base[1] as i64 + o[1]];
        let w =
            if o[0] == 1 { f[0] } else { 1.0 - f[0] } * if o[1] == 1 { f[1] } else { 1.0 - f[1] };
        let inside =
            texel[0] >= 0 && texel[1] >= 0 && (texel[0] as usize) < sx && (texel[1] as usize) < sy;
        let value = if inside {
            slice[(s * sy + texel[1] as usize) * sx + texel[0] as usize]
        } else {
            Vec3::ONE
        };
        t += w * value;
    }
    t
}

fn sweep(inp: &Inputs<'_>, l: &LightingUniforms, light_map: bool) -> Vec<[f32; 4]> {
    let dims = l.shadow_volume_dims;
    let ax = [
        (l.sweep_axis as usize + 1) % 3,
        (l.sweep_axis as usize + 2) % 3,
        l.sweep_axis as usize,
    ];
    let (sx, sy) = (dims[ax[0]] as usize, dims[ax[1]] as usize);
    let n_dirs = if l.lights[0].radiance[3] > 0.0 {
        l.soft_samples
    } else {
        1
    };
    let tex_from_scene3 = Mat3::from_mat4(Mat4::from_cols_array_2d(&inp.u.tex_from_scene));
    let sv_per_tex = Vec3::from(inp.u.volume_dims) / l.shadow_volume_downsample;
    let centre_dir = tex_from_scene3 * Vec3::from_slice(&l.lights[0].vector[..3]) * sv_per_tex;
    let from_plus = centre_dir[ax[2]] > 0.0;
    let depth = dims[ax[2]];
    let mut out = vec![[0.0f32; 4]; (dims[0] * dims[1] * dims[2]) as usize];
    // [direction][y][x] of the previous slice.
    let mut previous = vec![Vec3::ONE; n_dirs as usize * sx * sy];
    let mut previous_indirect = previous.clone();
    for order in 0..depth {
        let k = if from_plus { depth - 1 - order } else { order };
        let mut current = vec![Vec3::ONE; previous.len()];
        let mut current_indirect = current.clone();
        for gy in 0..sy {
            for gx in 0..sx {
                let mut v = UVec3::ZERO;
                v[ax[0]] = gx as u32;
                v[ax[1]] = gy as u32;
                v[ax[2]] = k;
                let p_sv = v.as_vec3() + 0.5;
                let mut mean = Vec3::ZERO;
                for s in 0..n_dirs {
                    let to = to_light(l, 0, Vec3::ZERO, s, n_dirs, 0.0).truncate();
                    let dir = tex_from_scene3 * to * sv_per_tex;
                    let back = dir / dir[ax[2]].abs().max(1e-6);
                    let q_sv = p_sv + back;
                    let mut t = Vec3::ONE;
                    let mut indirect = Vec3::ONE;
                    let c = [q_sv[ax[0]] - 0.5, q_sv[ax[1]] - 0.5];
                    if order > 0 {
                        t = previous_slice(&previous, s as usize, sx, sy, c);
                        if light_map {
                            // blurred_indirect
                            let r = l.light_map_spread * back.length();
                            indirect =
                                0.25 * previous_slice(&previous_indirect, s as usize, sx, sy, c);
                            for k in 0..6 {
                                let a = k as f32 * std::f32::consts::FRAC_PI_3;
                                let at = [c[0] + r * a.cos(), c[1] + r * a.sin()];
                                indirect += 0.125
                                    * previous_slice(&previous_indirect, s as usize, sx, sy, at);
                            }
                        }
                    }
                    let length_voxels = inp.u.voxels_along(back / sv_per_tex);
                    let parts =
                        ((length_voxels / l.shadow_step_voxels).ceil() as u32).clamp(1, 256);
                    let mut optical = Vec3::ZERO;
                    let mut optical_indirect = Vec3::ZERO;
                    for i in 0..parts {
                        let x_sv = p_sv.lerp(q_sv, (i as f32 + 0.5) / parts as f32);
                        let x = x_sv / sv_per_tex;
                        if kept(inp, x) {
                            let voxels = length_voxels / parts as f32;
                            optical += step_optical_depth(inp, l, x, voxels, false);
                            let src = classify(inp, normalised_scalar(inp, x));
                            let tau = -(1.0 - src.w).max(1e-6).ln() * voxels / l.table_step_voxels;
                            let albedo = src.truncate().clamp(Vec3::ZERO, Vec3::ONE);
                            optical_indirect += tau * (1.0 - l.light_map_scattering * albedo);
                        }
                    }
                    t *= (-optical).exp();
                    let at = (s as usize * sy + gy) * sx + gx;
                    current[at] = t;
                    if light_map {
                        indirect *= (-optical_indirect).exp();
                        current_indirect[at] = indirect;
                        mean += t.lerp(indirect, l.light_map_scattering);
                    } else {
                        mean += t;
                    }
                }
                let at = (v.x + dims[0] * (v.y + dims[1] * v.z)) as usize;
                out[at] = (mean / n_dirs as f32).extend(1.0).to_array();
            }
        }
        previous = current;
        previous_indirect = current_indirect;
    }
    out
}

// ---- shadow_map.wgsl ----

/// First-hit depth per texel, row by row (3.4e38: none).
pub fn shadow_map(inp: &Inputs<'_>, l: &LightingUniforms) -> Vec<f32> {
    let n = l.map_size;
    let mut out = Vec::with_capacity((n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            let m = light_texel_march(inp, l, [x, y]);
            let mut first_hit = 3.4e38;
            let mut previous = 0.0;
            for i in 0..m.full_steps {
                let t = step_t(&m, i);
                let a = classify(inp, normalised_scalar(inp, position_at(&m, t))).w;
                if a >= l.opaque_alpha {
                    let w = if i == 0 {
                        1.0
                    } else {
                        (l.opaque_alpha - previous) / (a - previous).max(1e-20)
                    };
                    first_hit = t - (1.0 - w) * m.dt;
                    break;
                }
                previous = a;
            }
            out.push(first_hit);
        }
    }
    out
}

// ---- deep_shadow_map.wgsl ----

/// Online compression of a transmittance curve into at most `max_keys` keys
/// (the WGSL `Compressor`): every sample stays within `epsilon` of the
/// piecewise-linear interpolation of the keys, as long as the keys do not run out.
#[derive(Debug, Clone)]
pub struct Compressor {
    key_t: f32,
    key_value: Vec3,
    lo: Vec3,
    hi: Vec3,
    prev_t: f32,
    prev_value: Vec3,
    epsilon: f32,
    max_keys: usize,
    pub keys: Vec<[f32; 4]>,
}

impl Compressor {
    /// Starts at the ray's entry `t_entry` with T = 1 (the first key).
    pub fn new(t_entry: f32, epsilon: f32, max_keys: usize) -> Self {
        Self {
            key_t: t_entry,
            key_value: Vec3::ONE,
            lo: Vec3::splat(-3.4e38),
            hi: Vec3::splat(3.4e38),
            prev_t: t_entry,
            prev_value: Vec3::ONE,
            epsilon,
            max_keys,
            keys: vec![[t_entry, 1.0, 1.0, 1.0]],
        }
    }

    pub fn add_sample(&mut self, t: f32, value: Vec3) {
        let eps = self.epsilon;
        let span = t - self.key_t;
        let lo = self.lo.max((value - eps - self.key_value) / span);
        let hi = self.hi.min((value + eps - self.key_value) / span);
        if lo.cmpgt(hi).any() && self.keys.len() + 1 < self.max_keys {
            let slope = 0.5 * (self.lo + self.hi);
            let at = self.key_value + slope * (self.prev_t - self.key_t);
            self.keys.push([self.prev_t, at.x, at.y, at.z]);
            self.key_t = self.prev_t;
            self.key_value = at;
            let restart = t - self.key_t;
            self.lo = (value - eps - at) / restart;
            self.hi = (value + eps - at) / restart;
        } else {
            self.lo = lo;
            self.hi = hi;
        }
        self.prev_t = t;
        self.prev_value = value;
    }

    /// The final key, then unused keys (t = 3.4e38) up to `max_keys`.
    pub fn finish(mut self) -> Vec<[f32; 4]> {
        let mut last = self.prev_value;
        if self.lo.cmple(self.hi).all() && self.prev_t > self.key_t {
            let slope = 0.5 * (self.lo + self.hi);
            last = self.key_value + slope * (self.prev_t - self.key_t);
        }
        if self.prev_t > self.key_t {
            self.keys.push([self.prev_t, last.x, last.y, last.z]);
        }
        while self.keys.len() < self.max_keys {
            self.keys.push([3.4e38, last.x, last.y, last.z]);
        }
        self.keys
    }
}

/// The deep shadow map's keys, `dsm_keys` per texel, texels row by row.
pub fn deep_shadow_map(inp: &Inputs<'_>, l: &LightingUniforms) -> Vec<[f32; 4]> {
    let n = l.map_size;
    let mut out = Vec::with_capacity((n * n * l.dsm_keys) as usize);
    for y in 0..n {
        for x in 0..n {
            let m = light_texel_march(inp, l, [x, y]);
            let mut c = Compressor::new(m.t_start, l.dsm_epsilon, l.dsm_keys as usize);
            let mut depth = Vec3::ZERO;
            for i in 0..m.full_steps {
                depth += step_optical_depth(
                    inp,
                    l,
                    position_at(&m, step_t(&m, i)),
                    l.shadow_step_voxels,
                    false,
                );
                let t_end = m.t_start + (i + 1) as f32 * m.dt;
                let value = (-depth).exp();
                c.add_sample(t_end, value);
                if value.cmplt(Vec3::splat(1e-4)).all() {
                    break;
                }
            }
            out.extend(c.finish());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::dsm_texel;

    /// Compresses `curve` sampled at `n` points of [0, 1] and returns the keys and
    /// the largest error of their interpolation over the samples.
    fn compress(
        curve: impl Fn(f32) -> Vec3,
        n: usize,
        eps: f32,
        keys: usize,
    ) -> (Vec<[f32; 4]>, f32) {
        let mut c = Compressor::new(0.0, eps, keys);
        let samples: Vec<(f32, Vec3)> = (1..=n)
            .map(|i| {
                let t = i as f32 / n as f32;
                (t, curve(t))
            })
            .collect();
        for &(t, v) in &samples {
            c.add_sample(t, v);
        }
        let keys = c.finish();
        let err = samples
            .iter()
            .map(|&(t, v)| (dsm_texel(&keys, t) - v).abs().max_element())
            .fold(0.0, f32::max);
        (keys, err)
    }

    fn used(keys: &[[f32; 4]]) -> usize {
        keys.iter().filter(|k| k[0] < 3e38).count()
    }

    #[test]
    fn compressed_transmittance_stays_within_epsilon() {
        // Synthetic transmittance curves: monotone, T(0) = 1.
        let slab = |a: f32, b: f32, sigma: f32| {
            move |t: f32| Vec3::splat((-(t.clamp(a, b) - a) * sigma).exp())
        };
        type Curve = Box<dyn Fn(f32) -> Vec3>;
        let curves: Vec<(&str, Curve)> = vec![
            (
                "exponential",
                Box::new(|t: f32| Vec3::splat((-3.0 * t).exp())),
            ),
            ("one slab", Box::new(slab(0.3, 0.5, 8.0))),
            (
                "two slabs",
                Box::new(move |t: f32| slab(0.2, 0.3, 4.0)(t) * slab(0.6, 0.8, 6.0)(t)),
            ),
            (
                "opaque step",
                Box::new(|t: f32| Vec3::splat(if t < 0.4 { 1.0 } else { 0.0 })),
            ),
            (
                "coloured",
                Box::new(|t: f32| Vec3::new((-t).exp(), (-3.0 * t).exp(), (-6.0 * t * t).exp())),
            ),
            (
                "random steps",
                Box::new(|t: f32| {
                    // A staircase of 12 random absorbing layers (fixed seed).
                    let mut depth = 0.0;
                    for k in 0..12u32 {
                        let at = crate::raycast::pcg_hash(k) as f32 / u32::MAX as f32;
                        let sigma = crate::raycast::pcg_hash(k + 100) as f32 / u32::MAX as f32;
                        if t > at {
                            depth += 0.3 * sigma;
                        }
                    }
                    Vec3::splat((-depth).exp())
                }),
            ),
        ];
        for (name, curve) in &curves {
            for eps in [0.005f32, 0.02, 0.05] {
                let (keys, err) = compress(curve, 400, eps, 64);
                assert!(used(&keys) < 64, "{name}: ran out of keys at ε {eps}");
                // f32 rounding of the slopes: a hair above ε at most.
                assert!(err <= eps * 1.001 + 1e-6, "{name}: error {err} > ε {eps}");
            }
            // Fewer keys where less precision is asked for.
            let (fine, _) = compress(curve, 400, 0.005, 64);
            let (coarse, _) = compress(curve, 400, 0.05, 64);
            assert!(
                used(&coarse) <= used(&fine),
                "{name}: coarse ε used more keys"
            );
        }
    }

    #[test]
    fn a_constant_curve_needs_two_keys_and_a_drop_few_more() {
        let (keys, err) = compress(|_| Vec3::ONE, 100, 0.01, 8);
        assert_eq!(used(&keys), 2, "{keys:?}");
        assert!(err < 1e-6);
        // A linear ramp is one segment.
        let (keys, err) = compress(|t| Vec3::splat(1.0 - 0.5 * t), 100, 0.01, 8);
        assert_eq!(used(&keys), 2, "{keys:?}");
        assert!(err < 1e-4);
        // An opaque step: flat, drop, flat: four keys.
        let (keys, err) = compress(
            |t| Vec3::splat(if t < 0.5 { 1.0 } else { 0.0 }),
            100,
            0.01,
            8,
        );
        assert!(used(&keys) <= 4, "{keys:?}");
        assert!(err <= 0.01 + 1e-6);
    }

    #[test]
    fn running_out_of_keys_still_ends_at_the_last_sample() {
        let (keys, _) = compress(|t| Vec3::splat((-8.0 * t * t).exp()), 200, 0.001, 3);
        assert_eq!(used(&keys), 3);
        let last = keys[2];
        assert!((last[0] - 1.0).abs() < 1e-6, "{keys:?}");
        assert!((last[1] - (-8.0f32).exp()).abs() < 1e-3, "{keys:?}");
    }
}
