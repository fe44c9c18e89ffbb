// Shadow rays (tutorial, "Shadow Rays"): from a point towards a light, the
// transmittance of the TF's medium, marched in steps of Δs = shadow_step_voxels.
//
// The baked table's opacity a is for a step of Δ = table_step_voxels (the ray step
// when the mode composites, the TF's opacity unit otherwise), so a step of Δs
// has optical depth τ = −ln(1 − a) · Δs / Δ, and T = exp(−Σ τ). With coloured
// shadows (the tutorial's colour bleeding) each channel's extinction is scaled by
//     f_c = 1 + b · (mean(c) − c_c),   b = colored_shadows ∈ [0, 1],
// so light through red material stays red while the mean extinction is that of the
// opacity. The opaque variant is blocked (T = 0) at the first sample whose table
// opacity reaches opaque_alpha, from opaque_bias_voxels on (so that a sample just
// inside an opaque surface is not shadowed by that surface). Rays stop once every channel is below 1 %, and leap
// over empty bricks with the same segments as the primary rays (common/bricks.wgsl).
//
// Lights with a size are sampled on a disc facing the point: a spiral of n points
// (r = √((k + ½)/n), φ = k · golden angle + rotation), the rotation varying per pixel
// or voxel so that too few samples give noise, not banding.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"
#import "common/bricks.wgsl"

// T below exp(−4.6) ≈ 1 % in every channel ends a shadow ray.
const OPAQUE_DEPTH: f32 = 4.6;
const GOLDEN_ANGLE: f32 = 2.39996323;

// 0: every light of the frame is directional, so the point-light code is left out
// (a branch costs its body in lockstep even when no lane takes it); 1: any kind.
// Kernels that do not set it handle every kind.
override POINT_LIGHTS: u32 = 1u;

// Whether light j is a point light (never, when POINT_LIGHTS = 0).
fn is_point_light(j: u32) -> bool {
    return POINT_LIGHTS == 1u && light.lights[j].vector.w > 0.5;
}

// The unit direction (scene space) towards light j from texture position p (xyz)
// and the distance to the light (w; 3.4e38 for directional), for sample k of n on
// the light's disc. Only point lights need p's scene position.
fn to_light(j: u32, p: vec3<f32>, k: u32, n: u32, rotation: f32) -> vec4<f32> {
    let l = light.lights[j];
    let point = is_point_light(j);
    var d = l.vector.xyz;
    var dist = 3.4e38;
    var x = vec3<f32>(0.0);
    if point {
        x = (light.scene_from_tex * vec4<f32>(p, 1.0)).xyz;
        d = l.vector.xyz - x;
        dist = length(d);
        d = d / max(dist, 1e-20);
    }
    let size = l.radiance.a;
    if n > 1u && size > 0.0 {
        let r = sqrt((f32(k) + 0.5) / f32(n));
        let phi = f32(k) * GOLDEN_ANGLE + rotation;
        let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(d.x) > 0.7);
        let e1 = normalize(cross(d, helper));
        let e2 = cross(d, e1);
        let disc = size * r * (cos(phi) * e1 + sin(phi) * e2);
        if point {
            let towards = l.vector.xyz + disc - x;
            dist = length(towards);
            d = towards / max(dist, 1e-20);
        } else {
            d = normalize(d + disc);
        }
    }
    return vec4<f32>(d, dist);
}

fn chroma_factors(c: vec3<f32>) -> vec3<f32> {
    let mean = (c.r + c.g + c.b) / 3.0;
    return vec3<f32>(1.0) + light.colored_shadows * (vec3<f32>(mean) - c);
}

// Optical depth (per channel) of a step of `voxels` at texture position p.
fn step_optical_depth(p: vec3<f32>, voxels: f32, opaque: bool) -> vec3<f32> {
    let src = classify(normalised_scalar(p));
    if opaque {
        return select(vec3<f32>(0.0), vec3<f32>(1e30), src.a >= light.opaque_alpha);
    }
    let tau = -log(max(1.0 - src.a, 1e-6)) * voxels / light.table_step_voxels;
    return tau * chroma_factors(src.rgb);
}

fn min3(v: vec3<f32>) -> f32 {
    return min(min(v.x, v.y), v.z);
}

// The march from texture position p along `dir` (texture units per t) up to t_far,
// cut to the crop box and the clip planes; it starts `skip_voxels` from p.
fn shadow_march(p: vec3<f32>, dir: vec3<f32>, t_far: f32, skip_voxels: f32) -> RayMarch {
    var seg = clip_segment(p, dir, intersect_box(p, dir, u.crop_min, u.crop_max));
    let voxels_per_t = voxels_along(dir);
    seg.x = max(seg.x, skip_voxels / voxels_per_t);
    seg.y = min(seg.y, t_far);
    let steps = min(max(seg.y - seg.x, 0.0) * voxels_per_t / light.shadow_step_voxels, MAX_STEPS);
    var m: RayMarch;
    m.origin = p;
    m.dir = dir;
    m.view_dir = dir;
    m.t_start = seg.x;
    m.dt = light.shadow_step_voxels / voxels_per_t;
    m.full_steps = u32(floor(steps));
    m.last_fraction = steps - floor(steps);
    m.offset = 0.5;
    m.rotation = 0.0;
    return m;
}

// RGB transmittance from texture position p to the light along scene direction
// `to.xyz`, `to.w` scene units away.
fn shadow_transmittance(p: vec3<f32>, to: vec4<f32>, opaque: bool) -> vec3<f32> {
    let tex_from_scene3 = mat3x3<f32>(u.tex_from_scene[0].xyz, u.tex_from_scene[1].xyz, u.tex_from_scene[2].xyz);
    let skip = select(0.0, light.opaque_bias_voxels, opaque);
    let m = shadow_march(p, tex_from_scene3 * to.xyz, to.w, skip);
    var depth = vec3<f32>(0.0);
    var i = 0u;
    while i < m.full_steps && min3(depth) < OPAQUE_DEPTH {
        var segment = Segment(i, m.full_steps, i, i);
        if light.shadow_skip == 1u {
            segment = next_segment(m, i);
        }
        for (i = segment.start; i < segment.end && min3(depth) < OPAQUE_DEPTH; i++) {
            i = past_hole(segment, i);
            depth += step_optical_depth(step_position(m, i), light.shadow_step_voxels, opaque);
        }
        i = max(i, segment.end);
    }
    if m.last_fraction > 0.0 && min3(depth) < OPAQUE_DEPTH {
        depth += step_optical_depth(
            last_step_position(m),
            light.shadow_step_voxels * m.last_fraction,
            opaque,
        );
    }
    return exp(-depth);
}

// The mean transmittance towards light j over its disc samples.
fn soft_transmittance(j: u32, p: vec3<f32>, rotation: f32, opaque: bool) -> vec3<f32> {
    let n = select(1u, light.soft_samples, light.lights[j].radiance.a > 0.0);
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < n; k++) {
        sum += shadow_transmittance(p, to_light(j, p, k, n, rotation), opaque);
    }
    return sum / f32(n);
}
