//! Twin of `shaders/global_light_segments.wgsl`, `global_light_svr.wgsl`,
//! `global_light_scatter.wgsl` and `common/global_light.wgsl`, plus the brute-force
//! reference: the direct light by full ray integration (one shadow ray from each
//! point all the way to the light) instead of the segments and the SVR. Keep in step
//! with the WGSL.

use glam::{UVec3, Vec3, Vec4};
use lumivox_scene::global_light::henyey_greenstein;
use lumivox_scene::gpu_data::{GlobalUniforms, LightingUniforms};

use crate::lighting::{chroma_factors, sample4, shadow_transmittance, tex_from_scene3, to_light};
use crate::occlusion::read_by_visible_samples;
use crate::raycast::{Inputs, MAX_STEPS, classify, intersect_box, kept, normalised_scalar};

/// Where the in-scattering reads the direct light I_d from.
#[derive(Debug, Clone, Copy)]
pub enum DirectLight<'a> {
    /// I_d = T_g(s1) T_lp(s0) from the segments and the SVR, as the GPU reads them.
    Piecewise {
        segments: &'a [[f32; 4]],
        svr: &'a [[f32; 4]],
    },
    /// A shadow ray from s0 to the light (the reference).
    FullIntegration,
}

fn f16_round(v: Vec4) -> [f32; 4] {
    v.to_array().map(|c| half::f16::from_f32(c).to_f32())
}

fn voxels(dims: [u32; 3]) -> impl Iterator<Item = UVec3> {
    (0..dims[2]).flat_map(move |z| {
        (0..dims[1]).flat_map(move |y| (0..dims[0]).map(move |x| UVec3::new(x, y, z)))
    })
}

// ---- common/global_light.wgsl ----

pub fn map_voxel_position(g: &GlobalUniforms, v: UVec3) -> Vec3 {
    (v.as_vec3() + 0.5) / UVec3::from(g.map_dims).as_vec3()
}

pub fn svr_voxel_position(inp: &Inputs<'_>, g: &GlobalUniforms, v: UVec3) -> Vec3 {
    let voxel = (v.as_vec3() + 0.5) * g.svr_downsample;
    (voxel / Vec3::from(inp.u.volume_dims)).clamp(Vec3::ZERO, Vec3::ONE)
}

pub fn svr_scale(inp: &Inputs<'_>, g: &GlobalUniforms) -> Vec3 {
    Vec3::from(inp.u.volume_dims) / (UVec3::from(g.svr_dims).as_vec3() * g.svr_downsample)
}

fn inside_volume(p: Vec3) -> bool {
    p.cmpge(Vec3::ZERO).all() && p.cmple(Vec3::ONE).all()
}

/// `direct_light`: I_d(s0) = T_g(s1) T_lp(s0), or by full integration.
pub fn direct_light(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    source: DirectLight<'_>,
    p: Vec3,
) -> Vec3 {
    let to = to_light(l, 0, p, 0, 1, 0.0);
    let DirectLight::Piecewise { segments, svr } = source else {
        return shadow_transmittance(inp, l, p, to, false);
    };
    let local = sample4(segments, g.map_dims, p).truncate();
    let s1 = p + tex_from_scene3(inp) * to.truncate() * g.segment_scene;
    if to.w <= g.segment_scene || !inside_volume(s1) {
        return local;
    }
    local * sample4(svr, g.svr_dims, s1 * svr_scale(inp, g)).truncate()
}

// ---- global_light_segments.wgsl ----

fn max_voxels_of_segment(inp: &Inputs<'_>, g: &GlobalUniforms) -> f32 {
    let m = tex_from_scene3(inp).transpose();
    let per_scene = Vec3::new(m.x_axis.length(), m.y_axis.length(), m.z_axis.length())
        * Vec3::from(inp.u.volume_dims);
    g.segment_scene * per_scene.max_element()
}

pub fn segment_reaches_visible(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    p: Vec3,
) -> bool {
    if l.shadow_skip == 0 {
        return true;
    }
    let u = inp.u;
    let grid = UVec3::from(u.brick_grid);
    let cell = (p * Vec3::from(u.volume_dims) / u.brick_size as f32)
        .as_uvec3()
        .min(grid - 1);
    let reach = (max_voxels_of_segment(inp, g) / u.brick_size as f32).ceil() as u32 + 1;
    inp.brick_distance[(cell.x + grid.x * (cell.y + grid.y * cell.z)) as usize] <= reach
}

/// `global_light_segments_main` at map voxel centre p, before rounding.
pub fn segment_transmittance(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    p: Vec3,
) -> Vec3 {
    let to = to_light(l, 0, p, 0, 1, 0.0);
    if !(to.w > 0.0 && segment_reaches_visible(inp, l, g, p)) {
        return Vec3::ONE;
    }
    shadow_transmittance(
        inp,
        l,
        p,
        to.truncate().extend(g.segment_scene.min(to.w)),
        false,
    )
}

/// The segment map as the GPU stores it (rgba16float), x fastest.
pub fn segments(inp: &Inputs<'_>, l: &LightingUniforms, g: &GlobalUniforms) -> Vec<[f32; 4]> {
    voxels(g.map_dims)
        .map(|v| f16_round(segment_transmittance(inp, l, g, map_voxel_position(g, v)).extend(1.0)))
        .collect()
}

// ---- global_light_svr.wgsl ----

/// `global_light_svr_main` over the whole SVR, x fastest.
pub fn svr(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    segments: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    let u = inp.u;
    voxels(g.svr_dims)
        .map(|v| {
            let p = svr_voxel_position(inp, g, v);
            let to = to_light(l, 0, p, 0, 1, 0.0);
            let dir = tex_from_scene3(inp) * to.truncate();
            let t_exit = intersect_box(p, dir, Vec3::from(u.crop_min), Vec3::from(u.crop_max))
                .y
                .min(to.w);
            let n = (t_exit / g.segment_scene).ceil().clamp(0.0, MAX_STEPS) as u32;
            let mut t = Vec3::ONE;
            let mut k = 0;
            while k < n && t.max_element() > 1e-4 {
                let x = p + dir * (k as f32 * g.segment_scene);
                t *= sample4(segments, g.map_dims, x).truncate();
                k += 1;
            }
            f16_round(t.extend(1.0))
        })
        .collect()
}

// ---- global_light_scatter.wgsl ----

/// I_j(s0) along direction j: (1/M) Σ_m I_d(s_m) Π_{i<m} (1 − α_i).
pub fn scatter_direction(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    source: DirectLight<'_>,
    p: Vec3,
    j: usize,
) -> Vec3 {
    let dir = tex_from_scene3(inp) * g.direction(j);
    let delta = g.radius_scene / g.samples as f32;
    let delta_steps = delta * inp.u.voxels_along(dir) / g.table_step_voxels;
    let mut transmittance = Vec3::ONE;
    let mut light_in = Vec3::ZERO;
    for m in 0..g.samples {
        let x = p + dir * (m as f32 * delta);
        light_in += direct_light(inp, l, g, source, x) * transmittance;
        let src = if kept(inp, x) {
            classify(inp, normalised_scalar(inp, x))
        } else {
            Vec4::ZERO
        };
        let tau = -(1.0 - src.w).max(1e-6).ln() * delta_steps;
        transmittance *= (-tau * chroma_factors(l, src.truncate())).exp();
    }
    light_in / g.samples as f32
}

/// The phase-weighted sum of directions `first .. first + count` at p and their
/// total weight (no blending, no rounding).
pub fn scatter_at(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    source: DirectLight<'_>,
    p: Vec3,
) -> (Vec3, f32) {
    let towards = to_light(l, 0, p, 0, 1, 0.0).truncate();
    let mut sum = Vec3::ZERO;
    let mut weight = 0.0;
    for j in g.first..g.first + g.count {
        let w = henyey_greenstein(g.anisotropy, g.direction(j as usize).dot(towards));
        sum += w * scatter_direction(inp, l, g, source, p, j as usize);
        weight += w;
    }
    (sum, weight)
}

/// `global_light_scatter_main` over the whole map: `previous` is the map of
/// `g.first` directions (ignored when that is 0). x fastest, rgba16float.
pub fn scatter(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    g: &GlobalUniforms,
    source: DirectLight<'_>,
    previous: Option<&[[f32; 4]]>,
) -> Vec<[f32; 4]> {
    voxels(g.map_dims)
        .enumerate()
        .map(|(i, v)| {
            let p = map_voxel_position(g, v);
            if !read_by_visible_samples(inp, p) {
                return [1.0, 1.0, 1.0, 0.0];
            }
            let (sum, weight) = scatter_at(inp, l, g, source, p);
            let stored = match previous {
                Some(prev) if g.first > 0 => Vec4::from(prev[i]),
                _ => Vec4::ZERO,
            };
            let total = stored.w + weight;
            f16_round(((stored.w * stored.truncate() + sum) / total.max(1e-20)).extend(total))
        })
        .collect()
}
