//! Twin of `shaders/pathtrace.wgsl`, `common/path_tracing.wgsl` and
//! `shaders/brick_majorant.wgsl`. Keep in step with the WGSL: the same random
//! sequence per pixel and frame, the same trackers, so a GPU and a CPU frame differ
//! only where float rounding flips a random decision.

use glam::{Mat4, UVec3, Vec2, Vec3, Vec4};
use lumivox_scene::gpu_data::{BrickUniforms, LightingUniforms, PathUniforms};

use crate::raycast::{
    Inputs, behind_volume, camera_ray_at, classify, clip_segment, geometry_t, intersect_box, kept,
    normalised_scalar, pcg_hash,
};

/// The path tracer's inputs beyond the ray caster's.
#[derive(Debug, Clone, Copy)]
pub struct PathInputs<'a> {
    pub pt: &'a PathUniforms,
    pub l: &'a LightingUniforms,
    /// Per brick, the largest table opacity ([`brick_majorant`]).
    pub brick_alpha_max: &'a [f32],
    /// The environment as uploaded (radiance map and importance CDFs), when
    /// `pt.environment == 1`.
    pub environment: Option<&'a lumivox_scene::environment::PreparedEnvironment>,
}

// ---- brick_majorant.wgsl ----

/// Per brick the largest table opacity over the entries its range reaches.
pub fn brick_majorant(b: &BrickUniforms, minmax: &[[f32; 2]], table: &[[f32; 4]]) -> Vec<f32> {
    let n = table.len() as u32;
    let scale = (n - 1) as f32;
    minmax
        .iter()
        .map(|range| {
            let lo = (range[0] * b.value_scale + b.value_offset).clamp(0.0, 1.0);
            let hi = (range[1] * b.value_scale + b.value_offset).clamp(0.0, 1.0);
            let first = ((lo.min(hi) * scale) as u32).max(1) - 1;
            let last = ((lo.max(hi) * scale) as u32 + 2).min(n - 1);
            (first..=last)
                .map(|k| half::f16::from_f32(table[k as usize][3]).to_f32())
                .fold(0.0, f32::max)
        })
        .collect()
}

// ---- common/path_tracing.wgsl ----

const MAX_TRACKING_STEPS: u32 = 65536;
const ROULETTE_TRANSMITTANCE: f32 = 0.05;
const PI: f32 = std::f32::consts::PI;
const TAU: f32 = std::f32::consts::TAU;

pub fn rng_seed(pixel: [u32; 2], frame: u32) -> u32 {
    pcg_hash(pixel[0].wrapping_add(pcg_hash(
        pixel[1].wrapping_add(pcg_hash(frame ^ 0x9e37_79b9)),
    )))
}

pub fn next_random(state: &mut u32) -> f32 {
    *state = pcg_hash(*state);
    (*state >> 8) as f32 * (1.0 / 16777216.0)
}

pub fn extinction_of(pt: &PathUniforms, alpha: f32) -> f32 {
    -(1.0 - alpha).max(1e-6).ln() * pt.sigma_per_depth
}

pub fn medium_at(inp: &Inputs<'_>, pt: &PathUniforms, p: Vec3) -> Vec4 {
    let src = classify(inp, normalised_scalar(inp, p));
    let sigma = if kept(inp, p) {
        extinction_of(pt, src.w)
    } else {
        0.0
    };
    src.truncate().clamp(Vec3::ZERO, Vec3::ONE).extend(sigma)
}

#[derive(Debug, Clone, Copy)]
pub struct MajorantCell {
    pub majorant: f32,
    pub t_exit: f32,
}

pub fn majorant_cell(
    inp: &Inputs<'_>,
    pi: &PathInputs<'_>,
    o: Vec3,
    d: Vec3,
    t: f32,
    t_end: f32,
) -> MajorantCell {
    let u = inp.u;
    let cells = Vec3::from(u.volume_dims) / u.brick_size as f32;
    let g0 = o * cells;
    let gd = d * cells;
    let nudge = 1e-4 / gd.length().max(1e-20);
    let g = g0 + gd * (t + nudge);
    let grid = UVec3::from(u.brick_grid);
    let cell = g.floor().max(Vec3::ZERO).as_uvec3().min(grid - 1);
    let safe = Vec3::select(gd.abs().cmplt(Vec3::splat(1e-20)), Vec3::splat(1e-20), gd);
    let face = Vec3::select(safe.cmpgt(Vec3::ZERO), cell.as_vec3() + 1.0, cell.as_vec3());
    let t_face = (face - g0) / safe;
    let t_exit = t_face.min_element().min(t_end);
    let index = cell.x + grid.x * (cell.y + grid.y * cell.z);
    MajorantCell {
        majorant: extinction_of(pi.pt, pi.brick_alpha_max[index as usize]),
        t_exit: t_exit.max(t + nudge),
    }
}

#[derive(Debug, Clone, Copy)]
pub struct TrackingStep {
    pub t: f32,
    pub majorant: f32,
    pub tentative: bool,
}

#[allow(clippy::too_many_arguments)]
pub fn tracking_step(
    inp: &Inputs<'_>,
    pi: &PathInputs<'_>,
    o: Vec3,
    d: Vec3,
    t: f32,
    t1: f32,
    voxels_per_t: f32,
    state: &mut u32,
) -> TrackingStep {
    let cell = majorant_cell(inp, pi, o, d, t, t1);
    if cell.majorant <= 0.0 {
        return TrackingStep {
            t: cell.t_exit,
            majorant: 0.0,
            tentative: false,
        };
    }
    let t_c = t - (1.0 - next_random(state)).ln() / (cell.majorant * voxels_per_t);
    if t_c >= cell.t_exit {
        return TrackingStep {
            t: cell.t_exit,
            majorant: cell.majorant,
            tentative: false,
        };
    }
    TrackingStep {
        t: t_c,
        majorant: cell.majorant,
        tentative: true,
    }
}

#[allow(clippy::too_many_arguments)]
pub fn sample_collision(
    inp: &Inputs<'_>,
    pi: &PathInputs<'_>,
    o: Vec3,
    d: Vec3,
    t0: f32,
    t1: f32,
    voxels_per_t: f32,
    state: &mut u32,
) -> f32 {
    let mut t = t0;
    let mut k = 0;
    while k < MAX_TRACKING_STEPS && t < t1 {
        k += 1;
        let step = tracking_step(inp, pi, o, d, t, t1, voxels_per_t, state);
        t = step.t;
        if step.tentative && next_random(state) * step.majorant < medium_at(inp, pi.pt, o + d * t).w
        {
            return t;
        }
    }
    -1.0
}

#[allow(clippy::too_many_arguments)]
pub fn transmittance(
    inp: &Inputs<'_>,
    pi: &PathInputs<'_>,
    o: Vec3,
    d: Vec3,
    t0: f32,
    t1: f32,
    voxels_per_t: f32,
    state: &mut u32,
) -> f32 {
    let mut t = t0;
    let mut tr = 1.0f32;
    let mut k = 0;
    while k < MAX_TRACKING_STEPS && t < t1 && tr > 0.0 {
        k += 1;
        let step = tracking_step(inp, pi, o, d, t, t1, voxels_per_t, state);
        t = step.t;
        if step.tentative {
            tr *= (1.0 - medium_at(inp, pi.pt, o + d * t).w / step.majorant).max(0.0);
            if tr < ROULETTE_TRANSMITTANCE {
                tr = if next_random(state) < 0.5 {
                    2.0 * tr
                } else {
                    0.0
                };
            }
        }
    }
    tr
}

pub fn phase_hg(pt: &PathUniforms, mu: f32) -> f32 {
    let g = pt.anisotropy;
    (1.0 - g * g) / (1.0 + g * g - 2.0 * g * mu).max(1e-6).powf(1.5)
}

pub fn phase_pdf(pt: &PathUniforms, mu: f32) -> f32 {
    phase_hg(pt, mu) / (4.0 * PI)
}

pub fn sample_phase(pt: &PathUniforms, d: Vec3, xi1: f32, xi2: f32) -> Vec3 {
    lumivox_scene::path_tracing::sample_henyey_greenstein(pt.anisotropy, d, xi1, xi2)
}

pub fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    a2 / (a2 + b * b).max(1e-30)
}

// ---- shaders/pathtrace.wgsl ----

fn tex_dir(inp: &Inputs<'_>, scene_dir: Vec3) -> Vec3 {
    (Mat4::from_cols_array_2d(&inp.u.tex_from_scene) * scene_dir.extend(0.0)).truncate()
}

fn exit_t(inp: &Inputs<'_>, p: Vec3, d: Vec3) -> f32 {
    let u = inp.u;
    clip_segment(
        u,
        p,
        d,
        intersect_box(p, d, Vec3::from(u.crop_min), Vec3::from(u.crop_max)),
    )
    .y
}

fn shadow_ray_transmittance(
    inp: &Inputs<'_>,
    pi: &PathInputs<'_>,
    p: Vec3,
    scene_dir: Vec3,
    distance: f32,
    state: &mut u32,
) -> f32 {
    let d = tex_dir(inp, scene_dir);
    let t1 = exit_t(inp, p, d).min(distance);
    let vpt = inp.u.voxels_along(d);
    transmittance(inp, pi, p, d, 0.0, t1, vpt, state)
}

pub fn direct_light(
    inp: &Inputs<'_>,
    pi: &PathInputs<'_>,
    p: Vec3,
    d_in: Vec3,
    last: bool,
    state: &mut u32,
) -> Vec3 {
    let l = pi.l;
    let mut sum = Vec3::ZERO;
    for j in 0..l.light_count as usize {
        let n = if l.lights[j].radiance[3] > 0.0 {
            l.soft_samples.max(1)
        } else {
            1
        };
        let k = ((next_random(state) * n as f32) as u32).min(n - 1);
        let to = crate::lighting::to_light(l, j, p, k, n, TAU * next_random(state));
        let tr = shadow_ray_transmittance(inp, pi, p, to.truncate(), to.w, state);
        let radiance = Vec4::from(l.lights[j].radiance).truncate();
        sum += radiance * phase_hg(pi.pt, to.truncate().dot(d_in)) * tr;
    }
    if pi.pt.environment == 1
        && let Some(env) = pi.environment
    {
        let xi = Vec2::new(next_random(state), next_random(state));
        let (dir, pdf) = env.importance.sample(xi);
        let p_phase = phase_pdf(pi.pt, dir.dot(d_in));
        let w = if last {
            1.0
        } else {
            power_heuristic(pdf, p_phase)
        };
        let tr = shadow_ray_transmittance(inp, pi, p, dir, 3.4e38, state);
        if pdf > 0.0 {
            sum += pi.pt.env_intensity * env.radiance.lookup(dir) * (p_phase / pdf) * w * tr;
        }
    }
    sum
}

pub fn pathtrace_main(inp: &Inputs<'_>, pi: &PathInputs<'_>, pixel: [u32; 2]) -> [f32; 4] {
    let u = inp.u;
    let pt = pi.pt;
    let mut state = rng_seed(pixel, u.frame_index);
    let jitter = Vec2::new(next_random(&mut state), next_random(&mut state));
    let ray = camera_ray_at(u, pixel, jitter);
    let tex_from_scene = Mat4::from_cols_array_2d(&u.tex_from_scene);
    let mut p = (tex_from_scene * ray.origin.extend(1.0)).truncate();
    let mut d_scene = ray.dir;
    let mut d = tex_dir(inp, d_scene);
    let mut seg = clip_segment(
        u,
        p,
        d,
        intersect_box(p, d, Vec3::from(u.crop_min), Vec3::from(u.crop_max)),
    );
    if let (1, Some(g)) = (u.geometry, inp.geometry.as_ref()) {
        seg.y = seg.y.min(geometry_t(u, g, pixel, &ray));
    }
    let mut t0 = seg.x.max(ray.t_near);
    let mut t1 = seg.y;
    let mut radiance = Vec3::ZERO;
    let mut throughput = Vec3::ONE;
    let mut met_medium = false;
    let mut scatter_pdf = 0.0;
    for bounce in 0..pt.max_bounces {
        let t = sample_collision(inp, pi, p, d, t0, t1, u.voxels_along(d), &mut state);
        if t < 0.0 {
            if bounce > 0
                && pt.environment == 1
                && let Some(env) = pi.environment
            {
                let w = power_heuristic(scatter_pdf, env.importance.pdf(d_scene));
                radiance += throughput * w * pt.env_intensity * env.radiance.lookup(d_scene);
            }
            break;
        }
        met_medium = met_medium || bounce == 0;
        p += d * t;
        throughput *= medium_at(inp, pt, p).truncate();
        let last = bounce + 1 >= pt.max_bounces;
        radiance += throughput * direct_light(inp, pi, p, d_scene, last, &mut state);
        if last {
            break;
        }
        let next = sample_phase(
            pt,
            d_scene,
            next_random(&mut state),
            next_random(&mut state),
        );
        scatter_pdf = phase_pdf(pt, next.dot(d_scene));
        if bounce + 1 >= pt.roulette_bounces {
            let q = throughput.max_element().min(0.95);
            if next_random(&mut state) >= q {
                break;
            }
            throughput /= q;
        }
        d_scene = next;
        d = tex_dir(inp, d_scene);
        t0 = 0.0;
        t1 = exit_t(inp, p, d);
    }
    let behind = if met_medium {
        Vec4::new(0.0, 0.0, 0.0, 1.0)
    } else {
        behind_volume(inp, pixel)
    };
    (radiance.extend(0.0) + behind).to_array()
}

/// One path-traced frame, row-major from the top.
pub fn render(inp: &Inputs<'_>, pi: &PathInputs<'_>) -> Vec<[f32; 4]> {
    let [w, h] = inp.u.image_size;
    (0..h)
        .flat_map(|y| (0..w).map(move |x| [x, y]))
        .map(|pixel| pathtrace_main(inp, pi, pixel))
        .collect()
}
