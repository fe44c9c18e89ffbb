// The key light's view of the volume, shared by the shadow map and the deep shadow
// map (tutorial, "Shadow Maps", "Deep Shadow Maps"). Texel (i, j) of an S × S map
// looks along one ray from the light, through a ∈ [−1, 1] = 2 (i + ½) / S − 1 (b
// likewise): parallel rays of a directional light over a square that covers the
// volume's bounding sphere, or a frustum from a point light that covers it. Depth is
// the ray parameter t in texture units (unit directions), so a point p maps back to
//     parallel     (a, b) = ((p − o) · U, (p − o) · V) / extent,  t = (p − o) · W
//     perspective  (a, b) = (d · U, d · V) / (d · W · extent),    t = |d|, d = p − o.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/ray.wgsl"

struct LightTexelRay {
    origin: vec3<f32>,
    dir: vec3<f32>,
}

fn light_texel_ray(texel: vec2<u32>) -> LightTexelRay {
    let ab = 2.0 * (vec2<f32>(texel) + 0.5) / f32(light.map_size) - 1.0;
    let across = light.light_extent * (ab.x * light.light_u + ab.y * light.light_v);
    var r: LightTexelRay;
    if light.light_perspective == 1u {
        r.origin = light.light_origin;
        r.dir = normalize(light.light_w + across);
    } else {
        r.origin = light.light_origin + across;
        r.dir = light.light_w;
    }
    return r;
}

// The steps along a texel's ray, cut to the crop box and the clip planes, on a grid
// shared by all texels: step k is centred at t = (k + ½) Δt, from the texel's
// origin, however far in the volume starts. (Steps counted from the entry instead
// would put each texel's samples at another phase of the surfaces they cross, and
// the cache would stripe where the entry depth varies.) t_start is the first step's
// beginning; every step is whole.
fn light_texel_march(texel: vec2<u32>) -> RayMarch {
    let r = light_texel_ray(texel);
    let seg = clip_segment(r.origin, r.dir, intersect_box(r.origin, r.dir, u.crop_min, u.crop_max));
    let voxels_per_t = voxels_along(r.dir);
    let dt = light.shadow_step_voxels / voxels_per_t;
    let first = ceil(max(seg.x, 0.0) / dt - 0.5);
    let last = floor(seg.y / dt - 0.5);
    var m: RayMarch;
    m.origin = r.origin;
    m.dir = r.dir;
    m.view_dir = r.dir;
    m.t_start = first * dt;
    m.dt = dt;
    m.full_steps = u32(clamp(last - first + 1.0, 0.0, MAX_STEPS));
    m.last_fraction = 0.0;
    m.offset = 0.5;
    m.rotation = 0.0;
    return m;
}

// Continuous texel coordinates (texel centres at integers) and depth of p.
fn light_coords(p: vec3<f32>) -> vec3<f32> {
    let d = p - light.light_origin;
    var ab: vec2<f32>;
    var t: f32;
    if light.light_perspective == 1u {
        ab = vec2<f32>(dot(d, light.light_u), dot(d, light.light_v))
            / (max(dot(d, light.light_w), 1e-20) * light.light_extent);
        t = length(d);
    } else {
        ab = vec2<f32>(dot(d, light.light_u), dot(d, light.light_v)) / light.light_extent;
        t = dot(d, light.light_w);
    }
    let size = f32(light.map_size);
    return vec3<f32>((ab + 1.0) * 0.5 * size - 0.5, t);
}

fn clamp_texel(x: vec2<i32>) -> vec2<i32> {
    return clamp(x, vec2<i32>(0), vec2<i32>(i32(light.map_size) - 1));
}

// Texel i's share of a box 2r + 1 texels wide centred at continuous coordinate
// base + f, over texels base − r … base + r + 1: the end texels are cut by f.
fn pcf_weight(i: i32, r: i32, f: f32) -> f32 {
    return select(select(1.0, f, i == r + 1), 1.0 - f, i == -r);
}

// Percentage-closer filtering: the share of a box of (2r + 1)² texels around p whose
// first hits are not in front of p by more than the bias, the box's edge texels
// weighted by how much of them it covers (r = 0: bilinear, 4 texels).
fn shadow_map_visibility(p: vec3<f32>) -> f32 {
    let c = light_coords(p);
    let base = floor(c.xy);
    let f = c.xy - base;
    let corner = vec2<i32>(base);
    let r = i32(light.pcf_radius);
    var lit = 0.0;
    for (var y = -r; y <= r + 1; y++) {
        for (var x = -r; x <= r + 1; x++) {
            let first_hit = textureLoad(shadow_map, clamp_texel(corner + vec2<i32>(x, y)), 0).r;
            let w = pcf_weight(x, r, f.x) * pcf_weight(y, r, f.y);
            lit += select(0.0, w, c.z <= first_hit + light.map_bias);
        }
    }
    let side = f32(2 * r + 1);
    return lit / (side * side);
}

// One texel's piecewise-linear transmittance at depth t: 1 before its first key,
// linear between keys, its last key's value after it (unused keys have t = 3.4e38),
// clamped to [0, 1]. The keys' depths rise, unused keys last, so the first key at or
// beyond t (where a walk from key 1 would stop: at an unused key, or at the first
// with t ≤ t_k) is found by bisection, in ⌈log2 N⌉ texel loads instead of up to N
// (lanes run in lockstep, so a walk costs its longest lane).
fn dsm_texel(texel: vec2<i32>, t: f32) -> vec3<f32> {
    let n = light.dsm_keys;
    // The first k in [1, n) with t ≤ t_k, or n when there is none.
    var lo = 1u;
    var hi = n;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        let beyond = t <= textureLoad(dsm, texel, mid, 0).x;
        hi = select(hi, mid, beyond);
        lo = select(mid + 1u, lo, beyond);
    }
    let prev = textureLoad(dsm, texel, lo - 1u, 0);
    let key = textureLoad(dsm, texel, min(lo, n - 1u), 0);
    let w = (t - prev.x) / max(key.x - prev.x, 1e-20);
    let between = lo < n && key.x < 3.0e38;
    let value = select(prev.yzw, mix(prev.yzw, key.yzw, w), between);
    let before_first = lo == 1u && t <= prev.x;
    return select(clamp(value, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0), before_first);
}

// Bilinear interpolation of the four texels around p.
fn deep_shadow_transmittance(p: vec3<f32>) -> vec3<f32> {
    let c = light_coords(p);
    let base = floor(c.xy);
    let f = c.xy - base;
    let i = vec2<i32>(base);
    let t00 = dsm_texel(clamp_texel(i), c.z);
    let t10 = dsm_texel(clamp_texel(i + vec2<i32>(1, 0)), c.z);
    let t01 = dsm_texel(clamp_texel(i + vec2<i32>(0, 1)), c.z);
    let t11 = dsm_texel(clamp_texel(i + vec2<i32>(1, 1)), c.z);
    return mix(mix(t00, t10, f.x), mix(t01, t11, f.x), f.y);
}
