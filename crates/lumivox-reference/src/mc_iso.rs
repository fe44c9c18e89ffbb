//! Twin of `shaders/mc_iso.wgsl` (the G-buffer pass is `raycast::first_surface_hit`
//! with the uniforms' pixel jitter). Keep in step with the WGSL.

use glam::{Mat4, Vec3, Vec4};
use lumivox_scene::environment::PreparedEnvironment;
use lumivox_scene::gpu_data::{LightingUniforms, McIsoUniforms};

use crate::deferred::nearest_surface;
use crate::path_tracing::{next_random, rng_seed};
use crate::raycast::{
    Inputs, MAX_STEPS, RayMarch, behind_volume, camera_ray_at, clip_segment, intersect_box,
    isovalue, normalised_scalar, position_at, primary_offset, refine_crossing, scene_gradient,
};

/// What the shading pass reads besides the ray caster's inputs.
#[derive(Debug, Clone, Copy)]
pub struct McInputs<'a> {
    pub mc: &'a McIsoUniforms,
    pub l: &'a LightingUniforms,
    pub env: &'a PreparedEnvironment,
}

fn lowest_isovalue(inp: &Inputs<'_>) -> f32 {
    (0..inp.u.iso_count as usize)
        .map(|k| isovalue(inp.u, k))
        .fold(f32::INFINITY, f32::min)
}

pub fn lobe_direction(axis: Vec3, m: f32, xi1: f32, xi2: f32) -> Vec3 {
    let (t, b) = lumivox_scene::environment::basis_around(axis);
    let cos_theta = xi1.powf(1.0 / (m + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * xi2;
    sin_theta * phi.cos() * t + sin_theta * phi.sin() * b + cos_theta * axis
}

pub fn facing_normal(inp: &Inputs<'_>, p: Vec3, towards: Vec3) -> Vec3 {
    let g = scene_gradient(inp, p);
    let len = g.length();
    if len <= 1e-12 {
        return towards;
    }
    let n = g / len;
    if n.dot(towards) >= 0.0 { n } else { -n }
}

#[derive(Debug, Clone, Copy)]
pub struct NextSurface {
    pub found: bool,
    pub p: Vec3,
    pub inside_voxels: f32,
}

pub fn next_surface(inp: &Inputs<'_>, x: Vec3, d: Vec3) -> NextSurface {
    let u = inp.u;
    let dir = Mat4::from_cols_array_2d(&u.tex_from_scene).transform_vector3(d);
    let m = RayMarch {
        origin: x,
        dir,
        view_dir: d,
        t_start: 0.0,
        dt: 0.0,
        full_steps: 0,
        last_fraction: 0.0,
        offset: 0.0,
        rotation: 0.0,
    };
    let exit = clip_segment(
        u,
        x,
        dir,
        intersect_box(x, dir, Vec3::from(u.crop_min), Vec3::from(u.crop_max)),
    )
    .y;
    let voxels_per_t = u.voxels_along(dir);
    let dt = u.step_len_voxels / voxels_per_t;
    let lowest = lowest_isovalue(inp);
    let mut out = NextSurface {
        found: false,
        p: position_at(&m, exit.max(0.0)),
        inside_voxels: 0.0,
    };
    let mut t_prev = 0.5 * dt;
    let mut s_prev = normalised_scalar(inp, position_at(&m, t_prev));
    let steps = (((exit - t_prev).max(0.0) / dt) as u32).min(MAX_STEPS as u32);
    for _ in 1..=steps {
        let t = t_prev + dt;
        let s = normalised_scalar(inp, position_at(&m, t));
        let mut crossed = false;
        let mut v = 0.0;
        for k in 0..u.iso_count as usize {
            let vk = isovalue(u, k);
            let c = (s_prev < vk) != (s < vk);
            if c && !crossed {
                v = vk;
            }
            crossed = crossed || c;
        }
        if crossed {
            let t_hit = refine_crossing(inp, &m, v, (t_prev, s_prev - v), (t, s - v));
            let inside = if s_prev >= lowest { 1.0 } else { 0.0 };
            out.inside_voxels += inside * (t_hit - t_prev) * voxels_per_t;
            out.found = true;
            out.p = position_at(&m, t_hit);
            return out;
        }
        if 0.5 * (s_prev + s) >= lowest {
            out.inside_voxels += u.step_len_voxels;
        }
        t_prev = t;
        s_prev = s;
    }
    out
}

pub fn scattered_light(
    inp: &Inputs<'_>,
    mi: &McInputs<'_>,
    p: Vec3,
    n: Vec3,
    c: Vec3,
    state: &mut u32,
) -> Vec3 {
    let mc = mi.mc;
    let log_c = c.max(Vec3::splat(1e-3)).ln();
    let mut x = p;
    let mut d = lobe_direction(-n, mc.lobe_exponent, next_random(state), next_random(state));
    let mut w = Vec3::ONE;
    for _ in 0..mc.max_events {
        let h = next_surface(inp, x, d);
        w *= (mc.absorption * h.inside_voxels * log_c).exp();
        if mc.squared_absorption == 1 {
            return w * w * mi.l.env_intensity * mi.env.irradiance.lookup(n);
        }
        if !h.found {
            return w * mi.l.env_intensity * mi.env.radiance.lookup(d);
        }
        let forward = facing_normal(inp, h.p, d);
        d = lobe_direction(
            forward,
            mc.lobe_exponent,
            next_random(state),
            next_random(state),
        );
        x = h.p;
    }
    // Out of events: the light from around the last direction, unoccluded.
    w * mi.l.env_intensity * mi.env.irradiance.lookup(d)
}

/// The shading of `pixel` from its G-buffer texel `hit`.
pub fn mc_iso_main(inp: &Inputs<'_>, mi: &McInputs<'_>, hit: Vec4, pixel: [u32; 2]) -> [f32; 4] {
    let u = inp.u;
    let (l, mc) = (mi.l, mi.mc);
    let behind = behind_volume(inp, pixel);
    if hit.w < 0.0 {
        return behind.to_array();
    }
    let p = hit.truncate();
    let surface = Vec4::from(u.iso_colors[nearest_surface(inp, normalised_scalar(inp, p))]);
    let c = surface.truncate();
    let view_dir = camera_ray_at(u, pixel, primary_offset(u, pixel)).dir;
    let n = facing_normal(inp, p, -view_dir);
    let mut state = rng_seed(pixel, u.frame_index ^ 0x51ed_270b);
    let diffuse = l.env_intensity * mi.env.irradiance.lookup(n);
    let r = (view_dir - 2.0 * n.dot(view_dir) * n).normalize();
    let mut specular = Vec3::ZERO;
    let mut scattered = Vec3::ZERO;
    for _ in 0..mc.secondary {
        let ds = lobe_direction(
            r,
            l.shininess,
            next_random(&mut state),
            next_random(&mut state),
        );
        if n.dot(ds) > 0.0 {
            specular += mi.env.radiance.lookup(ds);
        }
        scattered += scattered_light(inp, mi, p, n, c, &mut state);
    }
    let s_count = mc.secondary.max(1) as f32;
    specular *= l.env_intensity / s_count;
    scattered /= s_count;
    let color = (1.0 - mc.translucency) * l.diffuse * c * diffuse
        + mc.translucency * c * scattered
        + l.specular * specular;
    ((color * surface.w).extend(surface.w) + (1.0 - surface.w) * behind).to_array()
}

/// The whole frame: first hits with the frame's pixel jitter, then the shading.
pub fn render(inp: &Inputs<'_>, mi: &McInputs<'_>) -> Vec<[f32; 4]> {
    let [w, h] = inp.u.image_size;
    (0..h)
        .flat_map(|y| (0..w).map(move |x| [x, y]))
        .map(|pixel| {
            let hit = crate::raycast::first_surface_hit(inp, lumivox_scene::RenderMode::Iso, pixel);
            mc_iso_main(inp, mi, hit, pixel)
        })
        .collect()
}
