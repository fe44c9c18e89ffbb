//! Twin of `shaders/lao_map.wgsl` and of the ambient light in
//! `common/illumination.wgsl`, plus the brute-force reference: LAO evaluated at each
//! sample directly, without the map. Keep in step with the WGSL.

use glam::{Mat3, Mat4, UVec3, Vec3, Vec4};
use lumivox_scene::gpu_data::{LaoUniforms, LightingUniforms};
use lumivox_scene::occlusion::EMISSION_TABLE_LEN;

use crate::lighting::sample4;
use crate::raycast::{Inputs, classify, kept, normalised_scalar};

/// Where the ray caster's ambient light comes from.
#[derive(Debug, Clone, Copy)]
pub enum AmbientSource<'a> {
    /// The LAO map of `dims` voxels, as the GPU reads it.
    Map {
        data: &'a [[f32; 4]],
        dims: [u32; 3],
    },
    /// Every direction evaluated at the sample itself (the brute-force reference;
    /// `lao.first` 0, `lao.count` K).
    Direct(&'a LaoUniforms),
    /// Dynamic ambient occlusion: each histogram point's cluster (`grid` points, x
    /// fastest) and each cluster's environment.
    Dao {
        clusters: &'a [u32],
        grid: [u32; 3],
        environment: &'a [[f32; 4]],
    },
}

/// `dao_environment`: E_env trilinearly from the 8 nearest histogram points.
pub fn dao_environment(
    l: &LightingUniforms,
    clusters: &[u32],
    grid: [u32; 3],
    environment: &[[f32; 4]],
    p: Vec3,
) -> Vec4 {
    let last = glam::IVec3::new(grid[0] as i32, grid[1] as i32, grid[2] as i32) - 1;
    let g = p * Vec3::from(l.dao_grid_scale) - l.dao_grid_offset;
    let base = g.floor();
    let f = g - base;
    let mut e = Vec4::ZERO;
    for k in 0..8u32 {
        let o = UVec3::new(k & 1, (k >> 1) & 1, k >> 2);
        let cell = (base.as_ivec3() + o.as_ivec3()).clamp(glam::IVec3::ZERO, last);
        let w = Vec3::select(o.cmpeq(UVec3::ONE), f, 1.0 - f);
        let at = cell.x as usize
            + grid[0] as usize * (cell.y as usize + grid[1] as usize * cell.z as usize);
        e += w.x * w.y * w.z * Vec4::from(environment[clusters[at] as usize]);
    }
    e
}

// ---- lao_map.wgsl ----

pub fn emission_strength(lao: &LaoUniforms, s: f32) -> f32 {
    let x = s * (EMISSION_TABLE_LEN - 1) as f32;
    let i = (x as usize).min(EMISSION_TABLE_LEN - 2);
    let j = i + 1;
    let (a, b) = (lao.emission[i / 4][i % 4], lao.emission[j / 4][j % 4]);
    a + (b - a) * (x - i as f32)
}

/// (emitted light, occlusion light I_k) along direction k from texture position p.
pub fn lao_direction(inp: &Inputs<'_>, lao: &LaoUniforms, p: Vec3, k: usize) -> Vec4 {
    let u = inp.u;
    let tex_from_scene3 = Mat3::from_mat4(Mat4::from_cols_array_2d(&u.tex_from_scene));
    let dir = tex_from_scene3 * lao.direction(k);
    let delta = (lao.radius_scene - lao.start_scene) / lao.samples as f32;
    let delta_steps = delta * u.voxels_along(dir) / lao.table_step_voxels;
    let mut transmittance = 1.0f32;
    let mut light_in = 0.0f32;
    let mut emitted = Vec3::ZERO;
    for m in 0..lao.samples {
        let x = p + dir * (lao.start_scene + (m as f32 + 0.5) * delta);
        let s = normalised_scalar(inp, x);
        let src = if kept(inp, x) {
            classify(inp, s)
        } else {
            Vec4::ZERO
        };
        let tau = -(1.0 - src.w).max(1e-6).ln() * delta_steps;
        let half_step = (-0.5 * tau).exp();
        let t_mid = transmittance * half_step;
        light_in += t_mid;
        emitted += emission_strength(lao, s) * src.truncate() * t_mid;
        transmittance = t_mid * half_step;
    }
    let n = lao.samples as f32;
    let occlusion_light = if lao.boundary == 1 {
        transmittance
    } else {
        light_in / n
    };
    (emitted / n).extend(occlusion_light)
}

/// The mean of directions `first .. first + count` at p, without blending.
pub fn lao_at(inp: &Inputs<'_>, lao: &LaoUniforms, p: Vec3) -> Vec4 {
    let mut sum = Vec4::ZERO;
    for k in lao.first..lao.first + lao.count {
        sum += lao_direction(inp, lao, p, k as usize);
    }
    sum / lao.count as f32
}

pub fn read_by_visible_samples(inp: &Inputs<'_>, p: Vec3) -> bool {
    let u = inp.u;
    if u.skip == 0 {
        return true;
    }
    let grid = UVec3::from(u.brick_grid);
    let cell = (p * Vec3::from(u.volume_dims) / u.brick_size as f32)
        .as_uvec3()
        .min(grid - 1);
    inp.brick_distance[(cell.x + grid.x * (cell.y + grid.y * cell.z)) as usize] < 2
}

/// `lao_map_main` over the whole map: `previous` is the map of `lao.first`
/// directions (ignored when that is 0). x fastest.
pub fn lao_map(
    inp: &Inputs<'_>,
    lao: &LaoUniforms,
    previous: Option<&[[f32; 4]]>,
) -> Vec<[f32; 4]> {
    let d = lao.map_dims;
    let mut out = Vec::with_capacity((d[0] * d[1] * d[2]) as usize);
    for z in 0..d[2] {
        for y in 0..d[1] {
            for x in 0..d[0] {
                let v = UVec3::new(x, y, z);
                let p = (v.as_vec3() + 0.5) / UVec3::from(d).as_vec3();
                let added = if read_by_visible_samples(inp, p) {
                    lao.count
                } else {
                    0
                };
                let mut sum = Vec4::new(0.0, 0.0, 0.0, (lao.count - added) as f32);
                for k in lao.first..lao.first + added {
                    sum += lao_direction(inp, lao, p, k as usize);
                }
                let stored = match previous {
                    Some(prev) if lao.first > 0 => Vec4::from(prev[out.len()]),
                    _ => Vec4::ZERO,
                };
                let blended = (sum + lao.first as f32 * stored) / (lao.first + lao.count) as f32;
                // textureStore into rgba16float.
                out.push(blended.to_array().map(|c| half::f16::from_f32(c).to_f32()));
            }
        }
    }
    out
}

// ---- common/illumination.wgsl ----

/// `ambient_light`: I_bias + (1 − I_bias) (I_occlusion + I_emitted) for LAO,
/// I_bias + (1 − I_bias) (1 − O_env + b E_rgb) for DAO.
pub fn ambient_light(
    l: &LightingUniforms,
    source: &AmbientSource<'_>,
    inp: &Inputs<'_>,
    p: Vec3,
    on_surface: bool,
) -> Vec3 {
    let lao = match *source {
        AmbientSource::Map { data, dims } => sample4(data, dims, p),
        AmbientSource::Direct(lao) => lao_at(inp, lao, p),
        AmbientSource::Dao {
            clusters,
            grid,
            environment,
        } => {
            let e = dao_environment(l, clusters, grid, environment, p);
            let occlusion = if on_surface {
                (2.0 * e.w - 1.0).clamp(0.0, 1.0)
            } else {
                e.w
            };
            return Vec3::splat(l.ao_bias)
                + (1.0 - l.ao_bias)
                    * (Vec3::splat(1.0 - occlusion) + l.ao_bleeding * e.truncate());
        }
    };
    Vec3::splat(l.ao_bias) + (1.0 - l.ao_bias) * (lao.truncate() + Vec3::splat(lao.w))
}
