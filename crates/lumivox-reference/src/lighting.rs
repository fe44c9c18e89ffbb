//! Twin of `common/gradients.wgsl`, `common/shadow_rays.wgsl`,
//! `common/light_space.wgsl` and `common/illumination.wgsl`. Keep in step with the WGSL.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4, Vec4Swizzles};
use lumivox_scene::gpu_data::LightingUniforms;

use crate::raycast::{
    Inputs, MAX_STEPS, RayMarch, Segment, classify, clip_segment, intersect_box,
    last_step_position, next_segment, normalised_scalar, past_hole, step_position,
};

/// The lit pipeline's inputs: the uniform block, the specialisation constants and
/// the caches the frame reads (each `None` where its mode does not read it).
#[derive(Debug, Clone, Copy)]
pub struct LightInputs<'a> {
    pub l: &'a LightingUniforms,
    /// `SHADING`, `GRADIENT`, `SHADOWS` (`RaycastVariant`).
    pub shading: u32,
    pub gradient: u32,
    pub shadows: u32,
    /// The precomputed gradient volume (volume dims).
    pub gradients: Option<&'a [[f32; 4]]>,
    /// The shadow volume (`l.shadow_volume_dims`).
    pub shadow_volume: Option<&'a [[f32; 4]]>,
    /// The shadow map's depths (`l.map_size`²).
    pub shadow_map: Option<&'a [f32]>,
    /// The deep shadow map's keys (`l.map_size`² × `l.dsm_keys`).
    pub deep_shadow_map: Option<&'a [[f32; 4]]>,
    /// `AMBIENT` (`RaycastVariant`), and where its light comes from when 1.
    pub ambient: u32,
    pub ambient_source: Option<crate::occlusion::AmbientSource<'a>>,
    /// `GLOBAL`, and the in-scattering map it reads (data, dims).
    pub global: u32,
    pub global_map: Option<(&'a [[f32; 4]], [u32; 3])>,
    /// `ENVIRONMENT`, and the maps as uploaded.
    pub environment: u32,
    pub environment_maps: Option<&'a lumivox_scene::environment::PreparedEnvironment>,
    /// `LIGHT_MAP`, and the light map (`l.shadow_volume_dims`).
    pub light_map: u32,
    pub light_map_data: Option<&'a [[f32; 4]]>,
}

// ---- common/environment.wgsl ----

/// `env_xi`: Hammersley point k of n, shifted modulo 1.
pub fn env_xi(k: u32, n: u32, shift: Vec2) -> Vec2 {
    let h = Vec2::new(
        (k as f32 + 0.5) / n as f32,
        k.reverse_bits() as f32 / 4_294_967_296.0,
    );
    (h + shift).fract()
}

pub fn env_shift(rotation: f32) -> Vec2 {
    let a = crate::raycast::pcg_hash(rotation.to_bits());
    let b = crate::raycast::pcg_hash(a);
    Vec2::new((a >> 8) as f32, (b >> 8) as f32) * (1.0 / 16_777_216.0)
}

pub fn env_lobe_direction(l: &LightingUniforms, r: Vec3, shininess: f32, xi: Vec2) -> Vec3 {
    let (t, b) = lumivox_scene::environment::basis_around(r);
    let phi = std::f32::consts::TAU * xi.y;
    if l.env_sampling == 1 {
        let z = 1.0 - 2.0 * xi.x;
        let s = (1.0 - z * z).max(0.0).sqrt();
        let p = Vec3::new(s * phi.cos(), s * phi.sin(), z);
        return lumivox_scene::environment::cone_blend_direction(r, p, l.env_cone_alpha);
    }
    let cos_theta = xi.x.powf(1.0 / (shininess + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    sin_theta * phi.cos() * t + sin_theta * phi.sin() * b + cos_theta * r
}

pub fn env_specular(
    l: &LightingUniforms,
    env: &lumivox_scene::environment::PreparedEnvironment,
    n: Vec3,
    view_dir: Vec3,
    shininess: f32,
    rotation: f32,
) -> Vec3 {
    let r = (view_dir - 2.0 * n.dot(view_dir) * n).normalize();
    let shift = env_shift(rotation);
    let mut sum = Vec3::ZERO;
    for k in 0..l.env_samples {
        let d = env_lobe_direction(l, r, shininess, env_xi(k, l.env_samples, shift));
        if n.dot(d) > 0.0 {
            sum += env.radiance.lookup(d);
        }
    }
    sum / l.env_samples.max(1) as f32
}

/// The ambient light at p (on an isosurface or not): 1, or ambient occlusion's.
pub fn ambient_of(inp: &Inputs<'_>, li: &LightInputs<'_>, p: Vec3, on_surface: bool) -> Vec3 {
    if li.ambient == 0 {
        return Vec3::ONE;
    }
    let source = li
        .ambient_source
        .as_ref()
        .expect("AMBIENT 1 and 2 read their source");
    crate::occlusion::ambient_light(li.l, source, inp, p, on_surface)
}

/// Trilinear, clamp-to-edge interpolation of a 4-channel texture at `p`.
pub fn sample4(data: &[[f32; 4]], dims: [u32; 3], p: Vec3) -> Vec4 {
    let n = [dims[0] as i64, dims[1] as i64, dims[2] as i64];
    let x = p * Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) - 0.5;
    let base = x.floor();
    let f = x - base;
    let i0 = [base.x as i64, base.y as i64, base.z as i64];
    let at = |dx: i64, dy: i64, dz: i64| {
        let c = |i: i64, d: usize| (i0[d] + i).clamp(0, n[d] - 1) as usize;
        Vec4::from(data[c(dx, 0) + n[0] as usize * (c(dy, 1) + n[1] as usize * c(dz, 2))])
    };
    let x00 = at(0, 0, 0).lerp(at(1, 0, 0), f.x);
    let x10 = at(0, 1, 0).lerp(at(1, 1, 0), f.x);
    let x01 = at(0, 0, 1).lerp(at(1, 0, 1), f.x);
    let x11 = at(0, 1, 1).lerp(at(1, 1, 1), f.x);
    x00.lerp(x10, f.y).lerp(x01.lerp(x11, f.y), f.z)
}

pub fn tex_from_scene3(inp: &Inputs<'_>) -> Mat3 {
    Mat3::from_mat4(Mat4::from_cols_array_2d(&inp.u.tex_from_scene))
}

// ---- common/gradients.wgsl ----

pub fn central_gradient(inp: &Inputs<'_>, p: Vec3) -> Vec3 {
    let h = 1.0 / Vec3::from(inp.u.volume_dims);
    let s = |q: Vec3| normalised_scalar(inp, q);
    let (dx, dy, dz) = (
        Vec3::new(h.x, 0.0, 0.0),
        Vec3::new(0.0, h.y, 0.0),
        Vec3::new(0.0, 0.0, h.z),
    );
    0.5 * Vec3::new(
        s(p + dx) - s(p - dx),
        s(p + dy) - s(p - dy),
        s(p + dz) - s(p - dz),
    )
}

fn sobel_weight(offset: i32) -> f32 {
    if offset == 0 { 2.0 } else { 1.0 }
}

pub fn sobel_gradient(inp: &Inputs<'_>, p: Vec3) -> Vec3 {
    let h = 1.0 / Vec3::from(inp.u.volume_dims);
    let mut g = Vec3::ZERO;
    for k in -1..=1 {
        for j in -1..=1 {
            for i in -1..=1 {
                if i == 0 && j == 0 && k == 0 {
                    continue;
                }
                let s = normalised_scalar(inp, p + Vec3::new(i as f32, j as f32, k as f32) * h);
                g += s * Vec3::new(
                    i as f32 * sobel_weight(j) * sobel_weight(k),
                    j as f32 * sobel_weight(i) * sobel_weight(k),
                    k as f32 * sobel_weight(i) * sobel_weight(j),
                );
            }
        }
    }
    g / 32.0
}

/// `gradient_volume_sample`: the precomputed ∇s (xyz) at p, from the gradient
/// volume (the value in w) or a multiresolution volume's gradient atlas.
pub fn gradient_volume_sample(inp: &Inputs<'_>, li: &LightInputs<'_>, p: Vec3) -> Vec4 {
    if let Some(m) = inp.multires {
        return Vec4::from(
            m.atlas
                .sample_gradient(p.to_array(), m.sampling.interpolation),
        );
    }
    let data = li.gradients.expect("GRADIENT 2 reads the gradient volume");
    sample4(data, inp.texels.dims, p)
}

pub fn voxel_gradient(inp: &Inputs<'_>, li: &LightInputs<'_>, p: Vec3) -> Vec3 {
    match li.gradient {
        2 => gradient_volume_sample(inp, li, p).truncate() * inp.u.value_scale,
        1 => sobel_gradient(inp, p),
        _ => central_gradient(inp, p),
    }
}

#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub s: f32,
    pub gradient: Vec3,
}

pub fn fetch_sample(inp: &Inputs<'_>, p: Vec3) -> Sample {
    // A multiresolution volume's gradient atlas does not carry the value:
    // sample_color fetches ∇ for lit samples.
    let light = inp.light.filter(|li| li.shading == 1 && li.gradient == 2);
    if let Some(li) = light.filter(|_| inp.multires.is_none()) {
        let t = gradient_volume_sample(inp, &li, p);
        return Sample {
            s: (t.w * inp.u.value_scale + inp.u.value_offset).clamp(0.0, 1.0),
            gradient: t.truncate() * inp.u.value_scale,
        };
    }
    Sample {
        s: normalised_scalar(inp, p),
        gradient: Vec3::ZERO,
    }
}

pub fn scene_gradient_from_voxel(inp: &Inputs<'_>, g: Vec3) -> Vec3 {
    tex_from_scene3(inp).transpose() * (g * Vec3::from(inp.u.volume_dims))
}

// ---- common/shadow_rays.wgsl ----

pub const OPAQUE_DEPTH: f32 = 4.6;
const GOLDEN_ANGLE: f32 = 2.399_963_2;

pub fn to_light(l: &LightingUniforms, j: usize, p: Vec3, k: u32, n: u32, rotation: f32) -> Vec4 {
    let light = &l.lights[j];
    let vector = Vec4::from(light.vector);
    let point = vector.w > 0.5;
    let mut d = vector.truncate();
    let mut dist = 3.4e38;
    let mut x = Vec3::ZERO;
    if point {
        x = Mat4::from_cols_array_2d(&l.scene_from_tex).transform_point3(p);
        d = vector.truncate() - x;
        dist = d.length();
        d /= dist.max(1e-20);
    }
    let size = light.radiance[3];
    if n > 1 && size > 0.0 {
        let r = ((k as f32 + 0.5) / n as f32).sqrt();
        let phi = k as f32 * GOLDEN_ANGLE + rotation;
        let helper = if d.x.abs() > 0.7 { Vec3::Y } else { Vec3::X };
        let e1 = d.cross(helper).normalize();
        let e2 = d.cross(e1);
        let disc = size * r * (phi.cos() * e1 + phi.sin() * e2);
        if point {
            let towards = vector.truncate() + disc - x;
            dist = towards.length();
            d = towards / dist.max(1e-20);
        } else {
            d = (d + disc).normalize();
        }
    }
    d.extend(dist)
}

pub fn chroma_factors(l: &LightingUniforms, c: Vec3) -> Vec3 {
    let mean = (c.x + c.y + c.z) / 3.0;
    Vec3::ONE + l.colored_shadows * (Vec3::splat(mean) - c)
}

pub fn step_optical_depth(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    p: Vec3,
    voxels: f32,
    opaque: bool,
) -> Vec3 {
    let src = classify(inp, normalised_scalar(inp, p));
    if opaque {
        return if src.w >= l.opaque_alpha {
            Vec3::splat(1e30)
        } else {
            Vec3::ZERO
        };
    }
    let tau = -(1.0 - src.w).max(1e-6).ln() * voxels / l.table_step_voxels;
    tau * chroma_factors(l, src.truncate())
}

pub fn shadow_march(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    p: Vec3,
    dir: Vec3,
    t_far: f32,
    skip_voxels: f32,
) -> RayMarch {
    let u = inp.u;
    let mut seg = clip_segment(
        u,
        p,
        dir,
        intersect_box(p, dir, Vec3::from(u.crop_min), Vec3::from(u.crop_max)),
    );
    let voxels_per_t = u.voxels_along(dir);
    seg.x = seg.x.max(skip_voxels / voxels_per_t);
    seg.y = seg.y.min(t_far);
    let steps = ((seg.y - seg.x).max(0.0) * voxels_per_t / l.shadow_step_voxels).min(MAX_STEPS);
    RayMarch {
        origin: p,
        dir,
        view_dir: dir,
        t_start: seg.x,
        dt: l.shadow_step_voxels / voxels_per_t,
        full_steps: steps.floor() as u32,
        last_fraction: steps - steps.floor(),
        offset: 0.5,
        rotation: 0.0,
    }
}

fn min3(v: Vec3) -> f32 {
    v.min_element()
}

pub fn shadow_transmittance(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    p: Vec3,
    to: Vec4,
    opaque: bool,
) -> Vec3 {
    let skip = if opaque { l.opaque_bias_voxels } else { 0.0 };
    let m = shadow_march(inp, l, p, tex_from_scene3(inp) * to.truncate(), to.w, skip);
    let mut depth = Vec3::ZERO;
    let mut i = 0;
    while i < m.full_steps && min3(depth) < OPAQUE_DEPTH {
        let segment = if l.shadow_skip == 1 {
            next_segment(inp, &m, i)
        } else {
            Segment {
                start: i,
                end: m.full_steps,
                hole_start: i,
                hole_end: i,
            }
        };
        i = segment.start;
        while i < segment.end && min3(depth) < OPAQUE_DEPTH {
            i = past_hole(&segment, i);
            depth += step_optical_depth(inp, l, step_position(&m, i), l.shadow_step_voxels, opaque);
            i += 1;
        }
        i = i.max(segment.end);
    }
    if m.last_fraction > 0.0 && min3(depth) < OPAQUE_DEPTH {
        depth += step_optical_depth(
            inp,
            l,
            last_step_position(&m),
            l.shadow_step_voxels * m.last_fraction,
            opaque,
        );
    }
    (-depth).exp()
}

pub fn soft_transmittance(
    inp: &Inputs<'_>,
    l: &LightingUniforms,
    j: usize,
    p: Vec3,
    rotation: f32,
    opaque: bool,
) -> Vec3 {
    let n = if l.lights[j].radiance[3] > 0.0 {
        l.soft_samples
    } else {
        1
    };
    let mut sum = Vec3::ZERO;
    for k in 0..n {
        sum += shadow_transmittance(inp, l, p, to_light(l, j, p, k, n, rotation), opaque);
    }
    sum / n as f32
}

// ---- common/light_space.wgsl ----

pub fn light_texel_ray(l: &LightingUniforms, texel: [u32; 2]) -> (Vec3, Vec3) {
    let ab = 2.0 * (Vec2::new(texel[0] as f32, texel[1] as f32) + 0.5) / l.map_size as f32 - 1.0;
    let across = l.light_extent * (ab.x * Vec3::from(l.light_u) + ab.y * Vec3::from(l.light_v));
    if l.light_perspective == 1 {
        (
            Vec3::from(l.light_origin),
            (Vec3::from(l.light_w) + across).normalize(),
        )
    } else {
        (Vec3::from(l.light_origin) + across, Vec3::from(l.light_w))
    }
}

pub fn light_texel_march(inp: &Inputs<'_>, l: &LightingUniforms, texel: [u32; 2]) -> RayMarch {
    let u = inp.u;
    let (origin, dir) = light_texel_ray(l, texel);
    let seg = clip_segment(
        u,
        origin,
        dir,
        intersect_box(origin, dir, Vec3::from(u.crop_min), Vec3::from(u.crop_max)),
    );
    let voxels_per_t = u.voxels_along(dir);
    let dt = l.shadow_step_voxels / voxels_per_t;
    let first = (seg.x.max(0.0) / dt - 0.5).ceil();
    let last = (seg.y / dt - 0.5).floor();
    RayMarch {
        origin,
        dir,
        view_dir: dir,
        t_start: first * dt,
        dt,
        full_steps: (last - first + 1.0).clamp(0.0, MAX_STEPS) as u32,
        last_fraction: 0.0,
        offset: 0.5,
        rotation: 0.0,
    }
}

pub fn light_coords(l: &LightingUniforms, p: Vec3) -> Vec3 {
    let d = p - Vec3::from(l.light_origin);
    let (lu, lv, lw) = (
        Vec3::from(l.light_u),
        Vec3::from(l.light_v),
        Vec3::from(l.light_w),
    );
    let (ab, t) = if l.light_perspective == 1 {
        (
            Vec2::new(d.dot(lu), d.dot(lv)) / (d.dot(lw).max(1e-20) * l.light_extent),
            d.length(),
        )
    } else {
        (Vec2::new(d.dot(lu), d.dot(lv)) / l.light_extent, d.dot(lw))
    };
    let size = l.map_size as f32;
    ((ab + 1.0) * 0.5 * size - 0.5).extend(t)
}

fn clamp_texel(l: &LightingUniforms, x: [i32; 2]) -> usize {
    let last = l.map_size as i32 - 1;
    let (cx, cy) = (x[0].clamp(0, last), x[1].clamp(0, last));
    (cy as u32 * l.map_size + cx as u32) as usize
}

fn pcf_weight(i: i32, r: i32, f: f32) -> f32 {
    if i == -r {
        1.0 - f
    } else if i == r + 1 {
        f
    } else {
        1.0
    }
}

pub fn shadow_map_visibility(l: &LightingUniforms, map: &[f32], p: Vec3) -> f32 {
    let c = light_coords(l, p);
    let base = Vec2::new(c.x.floor(), c.y.floor());
    let f = Vec2::new(c.x, c.y) - base;
    let corner = [base.x as i32, base.y as i32];
    let r = l.pcf_radius as i32;
    let mut lit = 0.0;
    for y in -r..=r + 1 {
        for x in -r..=r + 1 {
            let first_hit = map[clamp_texel(l, [corner[0] + x, corner[1] + y])];
            let w = pcf_weight(x, r, f.x) * pcf_weight(y, r, f.y);
            if c.z <= first_hit + l.map_bias {
                lit += w;
            }
        }
    }
    let side = (2 * r + 1) as f32;
    lit / (side * side)
}

/// One texel's transmittance at depth `t` from its keys: 1 before the first, linear
/// between keys, the last used key's value after it. The first key at or beyond `t`
/// (unused keys, at 3.4e38, come last) is found by bisection, as on the GPU.
pub fn dsm_texel(keys: &[[f32; 4]], t: f32) -> Vec3 {
    let n = keys.len();
    // The first k in [1, n) with t ≤ t_k, or n when there is none.
    let (mut lo, mut hi) = (1, n);
    while lo < hi {
        let mid = (lo + hi) / 2;
        let beyond = t <= keys[mid][0];
        hi = if beyond { mid } else { hi };
        lo = if beyond { lo } else { mid + 1 };
    }
    let prev = Vec4::from(keys[lo - 1]);
    let key = Vec4::from(keys[lo.min(n - 1)]);
    let w = (t - prev.x) / (key.x - prev.x).max(1e-20);
    let between = lo < n && key.x < 3.0e38;
    let value = if between {
        prev.yzw().lerp(key.yzw(), w)
    } else {
        prev.yzw()
    };
    if lo == 1 && t <= prev.x {
        return Vec3::ONE;
    }
    value.clamp(Vec3::ZERO, Vec3::ONE)
}

pub fn deep_shadow_transmittance(l: &LightingUniforms, dsm: &[[f32; 4]], p: Vec3) -> Vec3 {
    let c = light_coords(l, p);
    let base = Vec2::new(c.x.floor(), c.y.floor());
    let f = Vec2::new(c.x, c.y) - base;
    let i = [base.x as i32, base.y as i32];
    let n = l.dsm_keys as usize;
    let texel = |dx: i32, dy: i32| {
        let at = clamp_texel(l, [i[0] + dx, i[1] + dy]) * n;
        dsm_texel(&dsm[at..at + n], c.z)
    };
    let (t00, t10, t01, t11) = (texel(0, 0), texel(1, 0), texel(0, 1), texel(1, 1));
    t00.lerp(t10, f.x).lerp(t01.lerp(t11, f.x), f.y)
}

// ---- common/illumination.wgsl ----

pub fn light_visibility(
    inp: &Inputs<'_>,
    li: &LightInputs<'_>,
    j: usize,
    p: Vec3,
    rotation: f32,
) -> Vec3 {
    let l = li.l;
    if li.light_map == 1 && j == 0 {
        let data = li.light_map_data.expect("LIGHT_MAP 1 reads the light map");
        return sample4(
            data,
            l.shadow_volume_dims,
            p * Vec3::from(l.shadow_volume_scale),
        )
        .truncate();
    }
    if li.global == 1 && j == 0 {
        let (data, dims) = li.global_map.expect("GLOBAL 1 reads the in-scattering map");
        let scattered = sample4(data, dims, p).truncate();
        return Vec3::splat(l.global_bias) + (1.0 - l.global_bias) * scattered;
    }
    if li.shadows == 1 || li.shadows == 2 {
        return soft_transmittance(inp, l, j, p, rotation, li.shadows == 2);
    }
    if j != 0 || li.shadows == 0 {
        return Vec3::ONE;
    }
    match li.shadows {
        3 => {
            let data = li.shadow_volume.expect("SHADOWS 3 reads the shadow volume");
            sample4(
                data,
                l.shadow_volume_dims,
                p * Vec3::from(l.shadow_volume_scale),
            )
            .truncate()
        }
        4 => Vec3::splat(shadow_map_visibility(
            l,
            li.shadow_map.expect("SHADOWS 4 reads the shadow map"),
            p,
        )),
        _ => deep_shadow_transmittance(
            l,
            li.deep_shadow_map
                .expect("SHADOWS 5 reads the deep shadow map"),
            p,
        ),
    }
}

#[allow(clippy::too_many_arguments)]
pub fn illuminate(
    inp: &Inputs<'_>,
    li: &LightInputs<'_>,
    p: Vec3,
    fetched: Vec3,
    base: Vec3,
    view_dir: Vec3,
    rotation: f32,
    on_surface: bool,
) -> Vec3 {
    let l = li.l;
    let g_voxel = if li.gradient == 2 {
        fetched
    } else {
        voxel_gradient(inp, li, p)
    };
    let g = scene_gradient_from_voxel(inp, g_voxel);
    let len = g.length();
    let mut n = if len > 1e-12 {
        -g / len.max(1e-30)
    } else {
        -view_dir
    };
    if l.two_sided == 1 && n.dot(view_dir) > 0.0 {
        n = -n;
    }
    let w = if l.gradient_threshold > 0.0 {
        (g_voxel.length() / l.gradient_threshold.max(1e-30)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mut c = l.ambient * ambient_of(inp, li, p, on_surface) * base;
    if li.environment == 1 {
        let env = li
            .environment_maps
            .expect("ENVIRONMENT 1 reads the environment");
        let diffuse = Vec3::from(l.env_mean).lerp(l.env_intensity * env.irradiance.lookup(n), w);
        let shininess = if l.env_gradient_shininess == 1 {
            1.0 + (l.shininess - 1.0) * w
        } else {
            l.shininess
        };
        let specular = l.env_intensity * env_specular(l, env, n, view_dir, shininess, rotation);
        c += l.diffuse * diffuse * base + l.specular * w * specular;
    }
    for j in 0..l.light_count as usize {
        let to = to_light(l, j, p, 0, 1, 0.0).truncate();
        let n_dot_l = n.dot(to).max(0.0);
        let h = (to - view_dir).normalize();
        let specular = if n_dot_l > 0.0 {
            specular_power(l.shininess, n.dot(h).max(0.0))
        } else {
            0.0
        };
        let visibility = light_visibility(inp, li, j, p, rotation);
        let radiance = Vec3::from_slice(&l.lights[j].radiance[..3]);
        c += visibility
            * radiance
            * (l.diffuse * (1.0 + (n_dot_l - 1.0) * w) * base
                + Vec3::splat(l.specular * w * specular));
    }
    c
}

/// `specular_power`: x^shininess, by `SHININESS_BITS` squarings when the shininess
/// is a whole number (`specular_power_bits`), else by `powf`.
pub fn specular_power(shininess: f32, x: f32) -> f32 {
    let bits = lumivox_scene::gpu_data::specular_power_bits(shininess);
    if bits == 0 {
        return x.powf(shininess);
    }
    let n = shininess as u32;
    let mut power = 1.0;
    let mut x_2b = x;
    for b in 0..bits {
        if (n >> b) & 1 != 0 {
            power *= x_2b;
        }
        x_2b *= x_2b;
    }
    power
}

/// `sample_color`: lit when the frame is shaded and the sample has opacity; without
/// shading, ambient occlusion alone lights it.
pub fn sample_color(inp: &Inputs<'_>, p: Vec3, smp: Sample, src: Vec4, m: &RayMarch) -> Vec3 {
    match inp.light {
        Some(li) if li.shading == 0 && (li.global == 1 || li.light_map == 1) && src.w > 0.0 => {
            let l = li.l;
            let radiance = Vec3::from_slice(&l.lights[0].radiance[..3]);
            let key = l.diffuse * radiance * light_visibility(inp, &li, 0, p, 0.0);
            (l.ambient * ambient_of(inp, &li, p, false) + key) * src.truncate()
        }
        Some(li) if li.shading == 0 && src.w > 0.0 => {
            ambient_of(inp, &li, p, false) * src.truncate()
        }
        Some(li) if li.shading == 1 && src.w > 0.0 => {
            let g = if li.gradient == 2 && inp.multires.is_some() {
                voxel_gradient(inp, &li, p)
            } else {
                smp.gradient
            };
            illuminate(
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
        _ => src.truncate(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The squarings give what `powf` gives, to rounding: each squaring doubles the
    /// relative error it receives, so after ⌊log2 n⌋ of them it is about n · 2⁻²⁴.
    #[test]
    fn a_whole_shininess_by_squaring_is_the_power() {
        let xs = [0.0f32, 0.05, 0.3, 0.5, 0.8, 0.95, 0.99, 0.999, 0.9999, 1.0];
        let mut worst = 0.0f32;
        for n in 1..=4096u32 {
            let shininess = n as f32;
            assert!(lumivox_scene::gpu_data::specular_power_bits(shininess) > 0);
            for x in xs {
                let exact = (f64::from(x)).powi(n as i32) as f32;
                let err = (specular_power(shininess, x) - exact).abs();
                let bound = 1e-30 + exact * n as f32 * 2.0 * f32::EPSILON;
                assert!(
                    err <= bound,
                    "{x}^{n}: {} against {exact}",
                    specular_power(shininess, x)
                );
                worst = worst.max(err);
            }
        }
        assert!(worst < 2e-4, "{worst}");
    }

    /// The lookup as defined: walk the keys from the first until one is unused or at
    /// or beyond `t`.
    fn dsm_texel_walk(keys: &[[f32; 4]], t: f32) -> Vec3 {
        let mut prev = Vec4::from(keys[0]);
        if t <= prev.x {
            return Vec3::ONE;
        }
        for key in &keys[1..] {
            let key = Vec4::from(*key);
            if key.x >= 3.0e38 {
                break;
            }
            if t <= key.x {
                let w = (t - prev.x) / (key.x - prev.x).max(1e-20);
                return prev.yzw().lerp(key.yzw(), w).clamp(Vec3::ZERO, Vec3::ONE);
            }
            prev = key;
        }
        prev.yzw().clamp(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn bisection_finds_the_key_the_walk_stops_at() {
        // Every key count the settings allow, every number of used keys, and depths
        // before, on, between and after the keys.
        for n in 2..=16usize {
            for used in 1..=n {
                let keys: Vec<[f32; 4]> = (0..n)
                    .map(|k| {
                        let v = 1.0 - 0.09 * k as f32;
                        if k < used {
                            [0.5 + k as f32, v, v * 0.5, v * 0.25]
                        } else {
                            [3.4e38, 0.3, 0.2, 0.1]
                        }
                    })
                    .collect();
                for step in 0..=4 * n + 8 {
                    let t = 0.25 * step as f32 - 0.5;
                    assert_eq!(
                        dsm_texel(&keys, t),
                        dsm_texel_walk(&keys, t),
                        "{n} keys, {used} used, t = {t}"
                    );
                }
            }
        }
    }
}
