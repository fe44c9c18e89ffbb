//! Twin of `shaders/raycast.wgsl` and its imports. Keep in step with the WGSL.

use glam::{Mat4, UVec3, Vec2, Vec3, Vec4};
use lumivox_scene::RenderMode;
use lumivox_scene::gpu_data::RaycastUniforms;
use lumivox_scene::texels::Texels;

use crate::lighting::{fetch_sample, sample_color};

/// The GPU's inputs, as the CPU sees them.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    pub texels: &'a Texels<'a>,
    /// The baked TF table (`Renderer::transfer_table`).
    pub tf_table: &'a [[f32; 4]],
    pub u: &'a RaycastUniforms,
    /// The brick distance map (`bricks::brick_distance`); read only when `u.skip == 1`.
    pub brick_distance: &'a [u32],
    /// The host's geometry images; read only when `u.geometry == 1`.
    pub geometry: Option<GeometryImages<'a>>,
    /// Lights, shading and shadow caches; `None` is the unshaded pipeline.
    pub light: Option<crate::lighting::LightInputs<'a>>,
    /// A multiresolution volume (common/multires.wgsl): samples come from its
    /// atlas, not from `texels`; `None` is a plain volume.
    pub multires: Option<MultiresInputs<'a>>,
}

/// A multiresolution volume's atlas and how it is sampled.
#[derive(Debug, Clone, Copy)]
pub struct MultiresInputs<'a> {
    pub atlas: &'a lumivox_multires::Atlas,
    pub sampling: lumivox_scene::multires::MultiresSampling,
}

/// What `geometry_depth` and `geometry_color` hold, row-major from the top.
#[derive(Debug, Clone, Copy)]
pub struct GeometryImages<'a> {
    pub depth: &'a [f32],
    pub color: &'a [[f32; 4]],
}

// ---- common/hash.wgsl ----

pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

pub fn pixel_random(pixel: [u32; 2], frame: u32) -> f32 {
    let h = pcg_hash(pixel[0].wrapping_add(pcg_hash(pixel[1].wrapping_add(pcg_hash(frame)))));
    (h >> 8) as f32 * (1.0 / 16777216.0)
}

// ---- common/ray.wgsl ----

#[derive(Debug, Clone, Copy)]
pub struct CameraRay {
    pub origin: Vec3,
    pub dir: Vec3,
    pub t_near: f32,
}

pub fn camera_ray(u: &RaycastUniforms, pixel: [u32; 2]) -> CameraRay {
    camera_ray_at(u, pixel, Vec2::splat(0.5))
}

pub fn primary_offset(u: &RaycastUniforms, pixel: [u32; 2]) -> Vec2 {
    if u.pixel_jitter == 0 {
        return Vec2::splat(0.5);
    }
    Vec2::new(
        pixel_random(pixel, u.frame_index ^ 0x68bc_21eb),
        pixel_random(pixel, u.frame_index ^ 0x02e5_be93),
    )
}

pub fn camera_ray_at(u: &RaycastUniforms, pixel: [u32; 2], offset: Vec2) -> CameraRay {
    let size = Vec2::new(u.image_size[0] as f32, u.image_size[1] as f32);
    let ndc = Vec2::new(
        2.0 * (pixel[0] as f32 + offset.x) / size.x - 1.0,
        1.0 - 2.0 * (pixel[1] as f32 + offset.y) / size.y,
    );
    let plane =
        ndc.x * u.half_width * Vec3::from(u.right) + ndc.y * u.half_height * Vec3::from(u.up);
    let (eye, forward) = (Vec3::from(u.eye), Vec3::from(u.forward));
    if u.orthographic == 1 {
        CameraRay {
            origin: eye + plane,
            dir: forward,
            t_near: u.near,
        }
    } else {
        let dir = (forward + plane).normalize();
        CameraRay {
            origin: eye,
            dir,
            t_near: u.near / dir.dot(forward),
        }
    }
}

pub fn intersect_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> Vec2 {
    let safe_d = Vec3::select(d.abs().cmplt(Vec3::splat(1e-20)), Vec3::splat(1e-20), d);
    let inv = 1.0 / safe_d;
    let t_a = (lo - o) * inv;
    let t_b = (hi - o) * inv;
    let t_min = t_a.min(t_b);
    let t_max = t_a.max(t_b);
    Vec2::new(
        t_min.x.max(t_min.y).max(t_min.z),
        t_max.x.min(t_max.y).min(t_max.z),
    )
}

#[derive(Debug, Clone, Copy)]
pub struct RayMarch {
    pub origin: Vec3,
    pub dir: Vec3,
    pub view_dir: Vec3,
    pub t_start: f32,
    pub dt: f32,
    pub full_steps: u32,
    pub last_fraction: f32,
    pub offset: f32,
    pub rotation: f32,
}

pub const MAX_STEPS: f32 = 1048576.0;

pub fn geometry_t(
    u: &RaycastUniforms,
    g: &GeometryImages<'_>,
    pixel: [u32; 2],
    ray: &CameraRay,
) -> f32 {
    let d = g.depth[(pixel[1] * u.image_size[0] + pixel[0]) as usize];
    let (n, f) = (u.geometry_near, u.geometry_far);
    let v = if u.orthographic == 1 {
        n + d * (f - n)
    } else {
        n * f / (f - d * (f - n))
    };
    if d >= 1.0 {
        3.4e38
    } else {
        v / ray.dir.dot(Vec3::from(u.forward))
    }
}

pub fn behind_volume(inp: &Inputs<'_>, pixel: [u32; 2]) -> Vec4 {
    let u = inp.u;
    let background = Vec4::from(u.background);
    match (u.geometry, inp.geometry) {
        (1, Some(g)) => {
            let c = Vec4::from(g.color[(pixel[1] * u.image_size[0] + pixel[0]) as usize]);
            c + (1.0 - c.w) * background
        }
        _ => background,
    }
}

pub fn clip_segment(u: &RaycastUniforms, origin: Vec3, dir: Vec3, segment: Vec2) -> Vec2 {
    let mut t = segment;
    for k in 0..u.clip_count as usize {
        let p = Vec4::from(u.clip_planes[k]);
        let s0 = p.truncate().dot(origin) + p.w;
        let rate = p.truncate().dot(dir);
        if rate > 0.0 {
            t.x = t.x.max(-s0 / rate);
        } else if rate < 0.0 {
            t.y = t.y.min(-s0 / rate);
        } else if s0 < 0.0 {
            t.y = t.x;
        }
    }
    t
}

pub fn setup_march(u: &RaycastUniforms, pixel: [u32; 2]) -> RayMarch {
    setup_march_with(u, None, pixel)
}

/// `setup_march`, with the host's geometry when `u.geometry == 1`.
pub fn setup_march_with(
    u: &RaycastUniforms,
    geometry: Option<&GeometryImages<'_>>,
    pixel: [u32; 2],
) -> RayMarch {
    let ray = camera_ray_at(u, pixel, primary_offset(u, pixel));
    let tex_from_scene = Mat4::from_cols_array_2d(&u.tex_from_scene);
    let origin = (tex_from_scene * ray.origin.extend(1.0)).truncate();
    let dir = (tex_from_scene * ray.dir.extend(0.0)).truncate();
    let mut hit = clip_segment(
        u,
        origin,
        dir,
        intersect_box(origin, dir, Vec3::from(u.crop_min), Vec3::from(u.crop_max)),
    );
    if let (1, Some(g)) = (u.geometry, geometry) {
        hit.y = hit.y.min(geometry_t(u, g, pixel, &ray));
    }
    let t_start = hit.x.max(ray.t_near);
    let voxels_per_t = u.voxels_along(dir);
    let len_voxels = (hit.y - t_start).max(0.0) * voxels_per_t;
    let steps = (len_voxels / u.step_len_voxels).min(MAX_STEPS);
    let mut offset = 0.5;
    if u.jitter == 1 {
        offset = pixel_random(pixel, u.frame_index);
    }
    RayMarch {
        origin,
        dir,
        view_dir: ray.dir,
        t_start,
        dt: u.step_len_voxels / voxels_per_t,
        full_steps: steps.floor() as u32,
        last_fraction: steps - steps.floor(),
        offset,
        rotation: std::f32::consts::TAU * pixel_random(pixel, u.frame_index ^ 0x5bd1_e995),
    }
}

pub fn position_at(m: &RayMarch, t: f32) -> Vec3 {
    m.origin + m.dir * t
}

pub fn step_t(m: &RayMarch, i: u32) -> f32 {
    m.t_start + (i as f32 + m.offset) * m.dt
}

pub fn last_step_t(m: &RayMarch) -> f32 {
    m.t_start + (m.full_steps as f32 + m.offset * m.last_fraction) * m.dt
}

pub fn step_position(m: &RayMarch, i: u32) -> Vec3 {
    position_at(m, step_t(m, i))
}

pub fn last_step_position(m: &RayMarch) -> Vec3 {
    position_at(m, last_step_t(m))
}

// ---- common/bricks.wgsl ----

#[derive(Debug, Clone, Copy)]
pub struct BrickRun {
    pub end: u32,
    pub occupied: bool,
    pub narrow_gap: bool,
}

const MERGED_GAP: u32 = 2;

/// `Segment`: steps [start, end) and the longest empty run inside, [hole_start, hole_end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    pub start: u32,
    pub end: u32,
    pub hole_start: u32,
    pub hole_end: u32,
}

pub fn next_segment(inp: &Inputs<'_>, m: &RayMarch, first_step: u32) -> Segment {
    let mut i = first_step;
    let mut start = m.full_steps;
    while i < m.full_steps {
        let run = brick_run(inp, m, i);
        if run.occupied {
            start = i;
            break;
        }
        i = run.end;
    }
    let mut segment = Segment {
        start,
        end: start,
        hole_start: start,
        hole_end: start,
    };
    while i < m.full_steps {
        let run = brick_run(inp, m, i);
        if !run.occupied && !run.narrow_gap {
            break;
        }
        // An occupied run closes the gap since the last one, [end, i).
        if run.occupied && i - segment.end > segment.hole_end - segment.hole_start {
            segment.hole_start = segment.end;
            segment.hole_end = i;
        }
        if run.occupied {
            segment.end = run.end;
        }
        i = run.end;
    }
    segment
}

/// `past_hole`: step i, or the hole's end where i is in it.
pub fn past_hole(segment: &Segment, i: u32) -> u32 {
    if (segment.hole_start..segment.hole_end).contains(&i) {
        segment.hole_end
    } else {
        i
    }
}

pub fn brick_run(inp: &Inputs<'_>, m: &RayMarch, i: u32) -> BrickRun {
    let u = inp.u;
    let mut run = BrickRun {
        end: m.full_steps,
        occupied: true,
        narrow_gap: false,
    };
    if u.skip == 0 {
        return run;
    }
    let grid = UVec3::from(u.brick_grid);
    let cells = Vec3::from(u.volume_dims) / u.brick_size as f32;
    let g0 = m.origin * cells;
    let gd = m.dir * cells;
    let g = g0 + gd * step_t(m, i);
    let cell = g.floor().max(Vec3::ZERO).as_uvec3().min(grid - 1);
    let d = inp.brick_distance[(cell.x + grid.x * (cell.y + grid.y * cell.z)) as usize];
    run.occupied = d == 0;
    run.narrow_gap = d <= MERGED_GAP;
    let reach = (d.max(1) - 1) as f32;
    let lo = (cell.as_vec3() - reach).max(Vec3::ZERO);
    let hi = (cell.as_vec3() + 1.0 + reach).min(cells);
    let safe = Vec3::select(gd.abs().cmplt(Vec3::splat(1e-20)), Vec3::splat(1e-20), gd);
    let face = Vec3::select(safe.cmpgt(Vec3::ZERO), hi, lo);
    let t_face = (face - g0) / safe;
    let t_exit = t_face.x.min(t_face.y).min(t_face.z);
    let k = ((t_exit - m.t_start) / m.dt - m.offset).ceil();
    run.end = (k.clamp(0.0, MAX_STEPS) as u32).clamp(i + 1, m.full_steps);
    run
}

// ---- texture sampling (what textureSampleLevel does with a linear clamp sampler) ----

/// Trilinear interpolation at texture coordinate `p`, clamp-to-edge, texel centres
/// at `(i + ½) / N`.
pub fn sample_volume(texels: &Texels<'_>, p: Vec3) -> f32 {
    let [nx, ny, nz] = texels.dims;
    let n = [nx as i64, ny as i64, nz as i64];
    let x = p * Vec3::new(nx as f32, ny as f32, nz as f32) - 0.5;
    let base = x.floor();
    let f = x - base;
    let i0 = [base.x as i64, base.y as i64, base.z as i64];
    let at = |dx: i64, dy: i64, dz: i64| {
        let c = |i: i64, d: usize| (i0[d] + i).clamp(0, n[d] - 1) as usize;
        texels.texel(c(dx, 0) + nx as usize * (c(dy, 1) + ny as usize * c(dz, 2)))
    };
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(at(0, 0, 0), at(1, 0, 0), f.x);
    let x10 = lerp(at(0, 1, 0), at(1, 1, 0), f.x);
    let x01 = lerp(at(0, 0, 1), at(1, 0, 1), f.x);
    let x11 = lerp(at(0, 1, 1), at(1, 1, 1), f.x);
    lerp(lerp(x00, x10, f.y), lerp(x01, x11, f.y), f.z)
}

// ---- common/classify.wgsl ----

/// Whether texture position p is inside the volume, the crop box and the clip planes.
pub fn kept(inp: &Inputs<'_>, p: Vec3) -> bool {
    let u = inp.u;
    let mut inside = p.cmpge(Vec3::from(u.crop_min)).all() && p.cmple(Vec3::from(u.crop_max)).all();
    for k in 0..u.clip_count as usize {
        let c = u.clip_planes[k];
        inside = inside && Vec3::new(c[0], c[1], c[2]).dot(p) + c[3] >= 0.0;
    }
    inside
}

/// `volume_texel`: the volume texture's sample, or the multiresolution atlas's.
pub fn volume_texel(inp: &Inputs<'_>, pos_in_tex: Vec3) -> f32 {
    match inp.multires {
        Some(m) => m
            .atlas
            .sample(pos_in_tex.to_array(), m.sampling.interpolation),
        None => sample_volume(inp.texels, pos_in_tex),
    }
}

pub fn normalised_scalar(inp: &Inputs<'_>, pos_in_tex: Vec3) -> f32 {
    let texel = volume_texel(inp, pos_in_tex);
    (texel * inp.u.value_scale + inp.u.value_offset).clamp(0.0, 1.0)
}

pub fn classify(inp: &Inputs<'_>, s: f32) -> Vec4 {
    let last = inp.tf_table.len() - 1;
    let nearest_entry = (s * last as f32 + 0.5) as usize;
    Vec4::from(inp.tf_table[nearest_entry])
}

// ---- common/isosurface.wgsl ----

pub const REFINE_STEPS: u32 = 6;
const K_AMBIENT: f32 = 0.15;
const K_DIFFUSE: f32 = 0.75;
const K_SPECULAR: f32 = 0.3;
const SHININESS: f32 = 40.0;

pub fn isovalue(u: &RaycastUniforms, k: usize) -> f32 {
    u.iso_values[k / 4][k % 4]
}

pub fn refine_crossing(
    inp: &Inputs<'_>,
    m: &RayMarch,
    v: f32,
    (t0, f0): (f32, f32),
    (t1, f1): (f32, f32),
) -> f32 {
    let (mut t_a, mut f_a, mut t_b, mut f_b) = (t0, f0, t1, f1);
    for _ in 0..REFINE_STEPS {
        let t = t_a + (t_b - t_a) * f_a / (f_a - f_b);
        let f = normalised_scalar(inp, position_at(m, t)) - v;
        if (f < 0.0) == (f_a < 0.0) {
            (t_a, f_a) = (t, f);
        } else {
            (t_b, f_b) = (t, f);
        }
    }
    t_a + (t_b - t_a) * f_a / (f_a - f_b)
}

pub fn scene_gradient(inp: &Inputs<'_>, p: Vec3) -> Vec3 {
    crate::lighting::scene_gradient_from_voxel(inp, crate::lighting::central_gradient(inp, p))
}

pub fn shade_surface(color: Vec3, gradient: Vec3, view_dir: Vec3) -> Vec3 {
    let len = gradient.length();
    let n = if len > 1e-12 {
        gradient / len.max(1e-30)
    } else {
        -view_dir
    };
    let l = -view_dir;
    let n_dot_l = n.dot(l).abs();
    color * (K_AMBIENT + K_DIFFUSE * n_dot_l) + Vec3::splat(K_SPECULAR * n_dot_l.powf(SHININESS))
}

// ---- raycast.wgsl ----

fn composite(acc: Vec4, color: Vec3, alpha: f32) -> Vec4 {
    acc + (1.0 - acc.w) * (color * alpha).extend(alpha)
}

/// `adaptive_steps`: min(2^level, N) base steps, not past the block's far face
/// nor the segment's end.
pub fn adaptive_steps(
    inp: &Inputs<'_>,
    mr: &MultiresInputs<'_>,
    m: &RayMarch,
    p: Vec3,
    i: u32,
    segment_end: u32,
) -> u32 {
    let dims = Vec3::from(inp.u.volume_dims);
    let v = p.clamp(Vec3::ZERO, Vec3::ONE) * dims;
    let grid = mr.atlas.grid.map(|g| g as f32 - 1.0);
    let b = (v / 16.0).floor().clamp(Vec3::ZERO, Vec3::from(grid));
    let lo = b * 16.0 / dims;
    let hi = ((b + 1.0) * 16.0 / dims).min(Vec3::ONE);
    let t_exit = intersect_box(m.origin, m.dir, lo, hi).y;
    let in_block = ((t_exit - step_t(m, i)) / m.dt).floor().max(0.0) as u32 + 1;
    let level = mr.atlas.block_level(p.to_array());
    (1 << level)
        .min(mr.sampling.adaptive_steps)
        .min(segment_end - i)
        .min(in_block)
}

pub fn march_dvr(inp: &Inputs<'_>, m: &RayMarch) -> Vec4 {
    let u = inp.u;
    let mut acc = Vec4::ZERO;
    let mut i = 0;
    while i < m.full_steps && acc.w < u.ert_threshold {
        let segment = next_segment(inp, m, i);
        i = segment.start;
        while i < segment.end && acc.w < u.ert_threshold {
            i = past_hole(&segment, i);
            let mut p = step_position(m, i);
            let mut k = 1;
            if let Some(mr) = inp.multires.filter(|mr| mr.sampling.adaptive_steps > 1) {
                k = adaptive_steps(inp, &mr, m, p, i, segment.end);
                p = position_at(m, step_t(m, i) + 0.5 * (k - 1) as f32 * m.dt);
            }
            let smp = fetch_sample(inp, p);
            let src = classify(inp, smp.s);
            let alpha = if k > 1 && src.w < 1.0 {
                1.0 - (1.0 - src.w).max(0.0).powf(k as f32)
            } else {
                src.w
            };
            acc = composite(acc, sample_color(inp, p, smp, src, m), alpha);
            i += k;
        }
        i = i.max(segment.end);
    }
    if m.last_fraction > 0.0 && acc.w < u.ert_threshold {
        let p = last_step_position(m);
        let smp = fetch_sample(inp, p);
        let src = classify(inp, smp.s);
        let alpha = 1.0 - (1.0 - src.w).max(0.0).powf(m.last_fraction);
        acc = composite(acc, sample_color(inp, p, smp, src, m), alpha);
    }
    acc
}

#[derive(Debug, Clone, Copy)]
pub struct SurfaceMarch {
    pub acc: Vec4,
    pub prev_t: f32,
    pub prev_s: f32,
    pub prev_step: Option<u32>,
    /// The first surface crossed: texture-space position and t (t < 0: none yet).
    pub first_hit: Vec4,
}

pub fn surface_sample(
    inp: &Inputs<'_>,
    m: &RayMarch,
    mode: RenderMode,
    state: SurfaceMarch,
    step: u32,
    t: f32,
    fraction: f32,
) -> SurfaceMarch {
    let u = inp.u;
    let deferred = u.deferred == 1;
    let mut next = state;
    let s = normalised_scalar(inp, position_at(m, t));
    if state.prev_step.is_some() {
        for k in 0..u.iso_count as usize {
            let v = isovalue(u, k);
            if (state.prev_s < v) != (s < v) {
                let t_hit =
                    refine_crossing(inp, m, v, (state.prev_t, state.prev_s - v), (t, s - v));
                let p = position_at(m, t_hit);
                if next.first_hit.w < 0.0 {
                    next.first_hit = p.extend(t_hit);
                }
                if deferred {
                    next.acc = Vec4::new(0.0, 0.0, 0.0, 1.0);
                    return next;
                }
                let surface = Vec4::from(u.iso_colors[k]);
                let lit = match inp.light {
                    Some(li) if li.shading == 1 => crate::lighting::illuminate(
                        inp,
                        &li,
                        p,
                        crate::lighting::voxel_gradient(inp, &li, p),
                        surface.truncate(),
                        m.view_dir,
                        m.rotation,
                        true,
                    ),
                    _ => shade_surface(surface.truncate(), scene_gradient(inp, p), m.view_dir),
                };
                next.acc = composite(next.acc, lit, surface.w);
            }
        }
    }
    if mode == RenderMode::Hybrid {
        let src = classify(inp, s);
        let corrected = if fraction == 1.0 {
            src.w
        } else {
            1.0 - (1.0 - src.w).max(0.0).powf(fraction)
        };
        // Only behind the first surface.
        let alpha = if next.first_hit.w >= 0.0 {
            corrected
        } else {
            0.0
        };
        let rgb = match inp.light {
            Some(li) if li.shading == 1 && alpha > 0.0 => {
                let p = position_at(m, t);
                let g = crate::lighting::voxel_gradient(inp, &li, p);
                crate::lighting::illuminate(
                    inp,
                    &li,
                    p,
                    g,
                    src.truncate(),
                    m.view_dir,
                    m.rotation,
                    false,
                )
            }
            Some(li) if alpha > 0.0 => {
                crate::lighting::ambient_of(inp, &li, position_at(m, t), false) * src.truncate()
            }
            _ => src.truncate(),
        };
        next.acc = composite(next.acc, rgb, alpha);
    }
    next.prev_t = t;
    next.prev_s = s;
    next.prev_step = Some(step);
    next
}

pub fn march_surfaces(inp: &Inputs<'_>, m: &RayMarch, mode: RenderMode) -> SurfaceMarch {
    let u = inp.u;
    let mut state = SurfaceMarch {
        acc: Vec4::ZERO,
        prev_t: 0.0,
        prev_s: 0.0,
        prev_step: None,
        first_hit: Vec4::new(0.0, 0.0, 0.0, -1.0),
    };
    let resample = |state: &mut SurfaceMarch, step: u32| {
        let t = step_t(m, step);
        state.prev_t = t;
        state.prev_s = normalised_scalar(inp, position_at(m, t));
        state.prev_step = Some(step);
    };
    let mut i = 0;
    while i < m.full_steps && state.acc.w < u.ert_threshold {
        // Every step of the segment, its hole too (crossings between consecutive samples).
        let Segment { start, end, .. } = next_segment(inp, m, i);
        i = start;
        if i < end && i > 0 && state.prev_step != Some(i - 1) {
            resample(&mut state, i - 1);
        }
        while i < end && state.acc.w < u.ert_threshold {
            // Adaptive sampling: the way from the previous sample to step i's in
            // iso_substeps parts; a crossing ends the step.
            let t_i = step_t(m, i);
            let t_prev = state.prev_t;
            let parts = if state.prev_step.is_some() {
                u.iso_substeps
            } else {
                1
            };
            for j in 1..=parts {
                let t = if j == parts {
                    t_i
                } else {
                    t_prev + (t_i - t_prev) * j as f32 / parts as f32
                };
                let s = normalised_scalar(inp, position_at(m, t));
                let crossed = state.prev_step.is_some()
                    && (0..u.iso_count as usize).any(|k| {
                        let v = isovalue(u, k);
                        (state.prev_s < v) != (s < v)
                    });
                state = surface_sample(inp, m, mode, state, i, t, 1.0);
                if crossed {
                    break;
                }
            }
            i += 1;
        }
        i = i.max(end);
    }
    if m.last_fraction > 0.0 && state.acc.w < u.ert_threshold {
        if m.full_steps > 0 && state.prev_step != Some(m.full_steps - 1) {
            resample(&mut state, m.full_steps - 1);
        }
        state = surface_sample(
            inp,
            m,
            mode,
            state,
            m.full_steps,
            last_step_t(m),
            m.last_fraction,
        );
    }
    state
}

pub fn march_projection(inp: &Inputs<'_>, m: &RayMarch, mode: RenderMode) -> f32 {
    let id = mode.shader_id();
    let reduce = |best: f32, s: f32| if id == 1 { best.max(s) } else { best.min(s) };
    let mut best = if id == 2 { 2.0 } else { -1.0 };
    let mut sum = 0.0;
    for i in 0..m.full_steps {
        let s = normalised_scalar(inp, step_position(m, i));
        best = reduce(best, s);
        sum += s;
    }
    let mut weight = m.full_steps as f32;
    if m.last_fraction > 0.0 {
        let s = normalised_scalar(inp, last_step_position(m));
        best = reduce(best, s);
        sum += s * m.last_fraction;
        weight += m.last_fraction;
    }
    if weight <= 0.0 {
        return -1.0;
    }
    if id == 3 { sum / weight } else { best }
}

/// One pixel of `raycast_main`.
pub fn raycast_main(inp: &Inputs<'_>, mode: RenderMode, pixel: [u32; 2]) -> [f32; 4] {
    let m = setup_march_with(inp.u, inp.geometry.as_ref(), pixel);
    let mut acc = Vec4::ZERO;
    if mode == RenderMode::Dvr {
        acc = march_dvr(inp, &m);
    } else if mode.draws_isosurfaces() {
        acc = march_surfaces(inp, &m, mode).acc;
    } else {
        let s = march_projection(inp, &m, mode);
        if s >= 0.0 {
            let c = classify(inp, s);
            acc = (c.truncate() * c.w).extend(c.w);
        }
    }
    (acc + (1.0 - acc.w) * behind_volume(inp, pixel)).to_array()
}

/// The first surface hit of `pixel` (what `raycast_main` stores in `surface_hits`).
pub fn first_surface_hit(inp: &Inputs<'_>, mode: RenderMode, pixel: [u32; 2]) -> Vec4 {
    if !mode.draws_isosurfaces() {
        return Vec4::new(0.0, 0.0, 0.0, -1.0);
    }
    march_surfaces(
        inp,
        &setup_march_with(inp.u, inp.geometry.as_ref(), pixel),
        mode,
    )
    .first_hit
}

/// The whole image, row-major from the top. With deferred shading: the G-buffer
/// pass, then `deferred::shade_deferred_main` per pixel.
pub fn render(inp: &Inputs<'_>, mode: RenderMode) -> Vec<[f32; 4]> {
    let [w, h] = inp.u.image_size;
    (0..h)
        .flat_map(|y| (0..w).map(move |x| [x, y]))
        .map(|p| {
            if inp.u.deferred == 1 {
                let hit = first_surface_hit(inp, mode, p);
                crate::deferred::shade_deferred_main(inp, hit, p)
            } else {
                raycast_main(inp, mode, p)
            }
        })
        .collect()
}

/// One pixel of `fetch_ceiling_main`: the same fetches, summed.
pub fn fetch_ceiling_main(inp: &Inputs<'_>, pixel: [u32; 2]) -> [f32; 4] {
    let m = setup_march(inp.u, pixel);
    let mut sum = 0.0;
    for i in 0..m.full_steps {
        sum += sample_volume(inp.texels, step_position(&m, i));
    }
    if m.last_fraction > 0.0 {
        sum += sample_volume(inp.texels, last_step_position(&m));
    }
    [sum * 1e-3, 0.0, 0.0, 1.0]
}

/// Samples taken per frame without early termination: full steps plus the last
/// partial one, summed over pixels. Used to turn frame times into samples/s.
pub fn count_samples(u: &RaycastUniforms) -> u64 {
    let [w, h] = u.image_size;
    let mut total = 0u64;
    for y in 0..h {
        for x in 0..w {
            let m = setup_march(u, [x, y]);
            total += u64::from(m.full_steps) + u64::from(m.last_fraction > 0.0);
        }
    }
    total
}

/// Samples a DVR frame takes with skipping, early termination aside: the full
/// steps of its segments (occupied runs and the narrow gaps between them) less their
/// holes, plus the last partial step, summed over pixels.
pub fn count_samples_skipping(inp: &Inputs<'_>) -> u64 {
    let [w, h] = inp.u.image_size;
    let mut total = 0u64;
    for y in 0..h {
        for x in 0..w {
            let m = setup_march(inp.u, [x, y]);
            let mut i = 0;
            while i < m.full_steps {
                let segment = next_segment(inp, &m, i);
                total += u64::from(segment.end - segment.start)
                    - u64::from(segment.hole_end - segment.hole_start);
                i = segment.end.max(segment.start);
            }
            total += u64::from(m.last_fraction > 0.0);
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_intersection_handles_parallel_and_missing_rays() {
        let unit = |o, d| intersect_box(o, d, Vec3::ZERO, Vec3::ONE);
        let hit = unit(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
        assert!((hit.x - 1.0).abs() < 1e-6 && (hit.y - 2.0).abs() < 1e-6);
        let miss = unit(Vec3::new(2.0, 0.5, -1.0), Vec3::Z);
        assert!(miss.x > miss.y);
        let behind = unit(Vec3::new(0.5, 0.5, 3.0), Vec3::Z);
        assert!(behind.y < 0.0);
    }

    #[test]
    fn hash_is_stable() {
        // Pinned values: the WGSL twin must produce the same sequence.
        assert_eq!(pcg_hash(0), 129708002);
        let r = pixel_random([3, 7], 1);
        assert!((0.0..1.0).contains(&r));
    }
}
