// Ray setup for single-pass ray casting: camera ray, procedural ray–box
// intersection (tutorial, "Procedural Ray Setup/Term."; Röttger et al. 2003), clipping
// by the crop box and up to six planes, and the division of the kept segment into
// sampling steps.
//
// The segment [t_start, t_exit] inside the texture cube is L voxels long, a voxel
// being the smallest voxel side in the world (voxels_along), so that an anisotropic
// volume's material is equally dense whichever way a ray runs. It is cut into
// floor(L / Δ) full steps of Δ = step_len_voxels and one last step of fraction
// f = L/Δ − floor(L/Δ). Each step is represented by one sample at fraction `offset`
// through it (½ without jitter), and the last step's opacity is corrected for its
// shorter length, so a homogeneous segment composites to exactly (1 − a)^(L / unit)
// whatever Δ is.

#import "common/raycast_bindings.wgsl"
#import "common/hash.wgsl"

struct CameraRay {
    origin: vec3<f32>,
    dir: vec3<f32>,
    t_near: f32,
}

// The ray through the centre of `pixel` (y down) in scene space.
fn camera_ray(pixel: vec2<u32>) -> CameraRay {
    return camera_ray_at(pixel, vec2<f32>(0.5));
}

// Where in its pixel the frame's camera ray passes: the centre, or with
// pixel_jitter a random point per pixel and frame.
fn primary_offset(pixel: vec2<u32>) -> vec2<f32> {
    if u.pixel_jitter == 0u {
        return vec2<f32>(0.5);
    }
    return vec2<f32>(pixel_random(pixel, u.frame_index ^ 0x68bc21ebu), pixel_random(pixel, u.frame_index ^ 0x02e5be93u));
}

// The ray through the point `offset` ∈ [0, 1)² of `pixel`.
fn camera_ray_at(pixel: vec2<u32>, offset: vec2<f32>) -> CameraRay {
    let size = vec2<f32>(u.image_size);
    let ndc = vec2<f32>(
        2.0 * (f32(pixel.x) + offset.x) / size.x - 1.0,
        1.0 - 2.0 * (f32(pixel.y) + offset.y) / size.y,
    );
    let plane = ndc.x * u.half_width * u.right + ndc.y * u.half_height * u.up;
    var ray: CameraRay;
    if u.orthographic == 1u {
        ray.origin = u.eye + plane;
        ray.dir = u.forward;
        ray.t_near = u.near;
    } else {
        ray.origin = u.eye;
        ray.dir = normalize(u.forward + plane);
        ray.t_near = u.near / dot(ray.dir, u.forward);
    }
    return ray;
}

// Entry and exit parameters of `o + t d` through the box [lo, hi] (slab method).
// Zero direction components are nudged so that parallel rays get ±huge, not NaN.
fn intersect_box(o: vec3<f32>, d: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> vec2<f32> {
    let safe_d = select(d, vec3<f32>(1e-20), abs(d) < vec3<f32>(1e-20));
    let inv = 1.0 / safe_d;
    let t_a = (lo - o) * inv;
    let t_b = (hi - o) * inv;
    let t_min = min(t_a, t_b);
    let t_max = max(t_a, t_b);
    return vec2<f32>(max(max(t_min.x, t_min.y), t_min.z), min(min(t_max.x, t_max.y), t_max.z));
}

struct RayMarch {
    origin: vec3<f32>,    // texture space at t = 0
    dir: vec3<f32>,       // texture space per unit t
    view_dir: vec3<f32>,  // scene space, unit length
    t_start: f32,
    dt: f32,              // t per full step
    full_steps: u32,
    last_fraction: f32,   // length of the last step / Δ, in [0, 1)
    offset: f32,          // where in its step a sample sits, in [0, 1)
    rotation: f32,        // per-pixel angle that turns the light-disc samples
}

// The ray parameter where `ray` meets the host's geometry (tutorial, "Intersect
// polygonal geometry"): the depth buffer value d gives the view distance
//     perspective  v = n f / (f − d (f − n)),   orthographic  v = n + d (f − n),
// and a ray whose direction makes dot(dir, forward) with the view axis reaches it at
// t = v / dot(dir, forward) (1 for orthographic rays). Beyond the far plane (d = 1)
// nothing was drawn.
fn geometry_t(pixel: vec2<u32>, ray: CameraRay) -> f32 {
    let d = textureLoad(geometry_depth, vec2<i32>(pixel), 0);
    let n = u.geometry_near;
    let f = u.geometry_far;
    let v = select(n * f / (f - d * (f - n)), n + d * (f - n), u.orthographic == 1u);
    return select(v / dot(ray.dir, u.forward), 3.4e38, d >= 1.0);
}

// What shows through where the volume leaves light: the geometry's colour over the
// background, or the background.
fn behind_volume(pixel: vec2<u32>) -> vec4<f32> {
    if u.geometry == 0u {
        return u.background;
    }
    let g = textureLoad(geometry_color, vec2<i32>(pixel), 0);
    return g + (1.0 - g.a) * u.background;
}

// Far more steps than any texture allows; guards against runaway loops.
const MAX_STEPS: f32 = 1048576.0;

// Whether texture position p is inside the volume, the crop box and the clip planes.
fn kept(p: vec3<f32>) -> bool {
    var inside = all(p >= u.crop_min) && all(p <= u.crop_max);
    for (var k = 0u; k < u.clip_count; k++) {
        inside = inside && dot(raycast_uniforms.clip_planes[k].xyz, p) + raycast_uniforms.clip_planes[k].w >= 0.0;
    }
    return inside;
}

// Whether the ray caster can read map voxel p: with skipping on, a voxel whose
// brick is at least 2 bricks from any brick the TF leaves visible is never within
// the one map voxel that trilinear filtering reaches from a sample with opacity
// (the LAO and in-scattering maps).
fn read_by_visible_samples(p: vec3<f32>) -> bool {
    if u.skip == 0u {
        return true;
    }
    let cell = min(vec3<u32>(p * u.volume_dims / f32(u.brick_size)), u.brick_grid - 1u);
    return textureLoad(brick_distance, vec3<i32>(cell), 0).r < 2u;
}

// The part of the ray kept by the clip planes: each plane p keeps p · (x, 1) ≥ 0,
// i.e. s0 + t·rate ≥ 0 along the ray, which bounds t from one side.
fn clip_segment(origin: vec3<f32>, dir: vec3<f32>, segment: vec2<f32>) -> vec2<f32> {
    var t = segment;
    for (var k = 0u; k < u.clip_count; k++) {
        let p = raycast_uniforms.clip_planes[k];
        let s0 = dot(p.xyz, origin) + p.w;
        let rate = dot(p.xyz, dir);
        if rate > 0.0 {
            t.x = max(t.x, -s0 / rate);
        } else if rate < 0.0 {
            t.y = min(t.y, -s0 / rate);
        } else if s0 < 0.0 {
            t.y = t.x;
        }
    }
    return t;
}

fn setup_march(pixel: vec2<u32>) -> RayMarch {
    let ray = camera_ray_at(pixel, primary_offset(pixel));
    var m: RayMarch;
    m.origin = (u.tex_from_scene * vec4<f32>(ray.origin, 1.0)).xyz;
    m.dir = (u.tex_from_scene * vec4<f32>(ray.dir, 0.0)).xyz;
    m.view_dir = ray.dir;
    // The segment inside the crop box (the whole cube by default) and every clip
    // plane. Steps start exactly at its entry, so jitter cannot fray a cut surface.
    var hit = clip_segment(m.origin, m.dir, intersect_box(m.origin, m.dir, u.crop_min, u.crop_max));
    if u.geometry == 1u {
        hit.y = min(hit.y, geometry_t(pixel, ray));
    }
    m.t_start = max(hit.x, ray.t_near);
    let voxels_per_t = voxels_along(m.dir);
    let len_voxels = max(hit.y - m.t_start, 0.0) * voxels_per_t;
    let steps = min(len_voxels / u.step_len_voxels, MAX_STEPS);
    m.full_steps = u32(floor(steps));
    m.last_fraction = steps - floor(steps);
    m.dt = u.step_len_voxels / voxels_per_t;
    m.offset = 0.5;
    if u.jitter == 1u {
        m.offset = pixel_random(pixel, u.frame_index);
    }
    m.rotation = 6.2831853 * pixel_random(pixel, u.frame_index ^ 0x5bd1e995u);
    return m;
}

fn position_at(m: RayMarch, t: f32) -> vec3<f32> {
    return m.origin + m.dir * t;
}

// The ray parameter of full step i's sample.
fn step_t(m: RayMarch, i: u32) -> f32 {
    return m.t_start + (f32(i) + m.offset) * m.dt;
}

fn last_step_t(m: RayMarch) -> f32 {
    return m.t_start + (f32(m.full_steps) + m.offset * m.last_fraction) * m.dt;
}

fn step_position(m: RayMarch, i: u32) -> vec3<f32> {
    return position_at(m, step_t(m, i));
}

fn last_step_position(m: RayMarch) -> vec3<f32> {
    return position_at(m, last_step_t(m));
}
