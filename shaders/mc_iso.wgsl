// Monte-Carlo isosurface ray casting, the shading pass (lumivox_scene::mc_iso;
// Rezk-Salama 2007): the G-buffer pass (raycast.wgsl, RENDER_MODE 6, primary rays
// through a random point of each pixel) left each pixel's first hit; here S
// secondary rays light it from the environment:
//     c_out = (1 − k_t) k_d c D(n) + k_t c M + k_s S
// D the irradiance map at the normal, S the mean radiance over Phong-lobe
// directions around the reflected view ray, and M the mean of S scattering paths
// that enter through the transmissive lobe around −n, cross the inside with
// absorption c^(a·d) to the next isosurface, scatter there into the lobe around
// their direction, and sample the environment when they leave the volume (the
// irradiance around their direction when out of events; or, with
// squared_absorption, stop at the next surface and take T² D(n)).

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/isosurface.wgsl"
#import "common/environment.wgsl"
#import "common/hash.wgsl"

struct McIsoUniforms {
    // S.
    secondary: u32,
    max_events: u32,
    // 1: stop at the next surface and square the absorption.
    squared_absorption: u32,
    _pad0: u32,
    // k_t, a and the transmissive lobe's exponent m.
    translucency: f32,
    absorption: f32,
    lobe_exponent: f32,
    _pad1: f32,
}

@group(0) @binding(7) var gbuffer: texture_2d<f32>;
@group(2) @binding(0) var<uniform> mc_iso_uniforms: McIsoUniforms;
// Read once per invocation into `mc` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl).
var<private> mc: McIsoUniforms;

fn read_mc_iso_uniforms() {
    mc = mc_iso_uniforms;
}

fn lowest_isovalue() -> f32 {
    var v = isovalue(0u);
    for (var k = 1u; k < u.iso_count; k++) {
        v = min(v, isovalue(k));
    }
    return v;
}

// A direction of the Phong lobe of exponent m around the unit axis:
// θ = acos ξ₁^(1/(m+1)), φ = 2π ξ₂.
fn lobe_direction(axis: vec3<f32>, m: f32, xi1: f32, xi2: f32) -> vec3<f32> {
    let t = basis_t(axis);
    let b = cross(axis, t);
    let cos_theta = pow(xi1, 1.0 / (m + 1.0));
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    let phi = TAU * xi2;
    return sin_theta * cos(phi) * t + sin_theta * sin(phi) * b + cos_theta * axis;
}

// The unit normal at texture position p facing along `towards` (the gradient's
// line; `towards` itself where the gradient vanishes).
fn facing_normal(p: vec3<f32>, towards: vec3<f32>) -> vec3<f32> {
    let g = scene_gradient(p);
    let len = length(g);
    if len <= 1e-12 {
        return towards;
    }
    let n = g / len;
    return select(-n, n, dot(n, towards) >= 0.0);
}

struct NextSurface {
    found: bool,
    // Texture position of the crossing (or where the ray left the volume).
    p: vec3<f32>,
    // Voxels travelled inside the outermost surface.
    inside_voxels: f32,
}

// From texture position x (on a surface) along scene direction d: the next
// isosurface crossing, refined, and the voxels inside on the way.
fn next_surface(x: vec3<f32>, d: vec3<f32>) -> NextSurface {
    var m: RayMarch;
    m.origin = x;
    m.dir = (u.tex_from_scene * vec4<f32>(d, 0.0)).xyz;
    m.view_dir = d;
    let exit = clip_segment(x, m.dir, intersect_box(x, m.dir, u.crop_min, u.crop_max)).y;
    let voxels_per_t = voxels_along(m.dir);
    let dt = u.step_len_voxels / voxels_per_t;
    let lowest = lowest_isovalue();
    var out = NextSurface(false, position_at(m, max(exit, 0.0)), 0.0);
    // Leave the surface the path starts on by half a step.
    var t_prev = 0.5 * dt;
    var s_prev = normalised_scalar(position_at(m, t_prev));
    let steps = min(u32(max(exit - t_prev, 0.0) / dt), u32(MAX_STEPS));
    for (var i = 1u; i <= steps; i++) {
        let t = t_prev + dt;
        let s = normalised_scalar(position_at(m, t));
        var crossed = false;
        var v = 0.0;
        for (var k = 0u; k < u.iso_count; k++) {
            let vk = isovalue(k);
            let c = (s_prev < vk) != (s < vk);
            v = select(v, vk, c && !crossed);
            crossed = crossed || c;
        }
        if crossed {
            let t_hit = refine_crossing(m, v, t_prev, s_prev - v, t, s - v);
            let inside = select(0.0, 1.0, s_prev >= lowest);
            out.inside_voxels += inside * (t_hit - t_prev) * voxels_per_t;
            out.found = true;
            out.p = position_at(m, t_hit);
            return out;
        }
        out.inside_voxels += select(0.0, 1.0, 0.5 * (s_prev + s) >= lowest) * u.step_len_voxels;
        t_prev = t;
        s_prev = s;
    }
    return out;
}

// One scattering path from the hit p with outward normal n (facing the viewer)
// and surface colour c.
fn scattered_light(p: vec3<f32>, n: vec3<f32>, c: vec3<f32>, state: ptr<function, u32>) -> vec3<f32> {
    let log_c = log(max(c, vec3<f32>(1e-3)));
    var x = p;
    var d = lobe_direction(-n, mc.lobe_exponent, next_random(state), next_random(state));
    var w = vec3<f32>(1.0);
    for (var e = 0u; e < mc.max_events; e++) {
        let h = next_surface(x, d);
        w *= exp(mc.absorption * h.inside_voxels * log_c);
        if mc.squared_absorption == 1u {
            return w * w * light.env_intensity * env_lookup(env_irradiance, n);
        }
        if !h.found {
            return w * light.env_intensity * env_lookup(env_map, d);
        }
        let forward = facing_normal(h.p, d);
        d = lobe_direction(forward, mc.lobe_exponent, next_random(state), next_random(state));
        x = h.p;
    }
    // Out of events: the light from around the last direction, unoccluded.
    return w * light.env_intensity * env_lookup(env_irradiance, d);
}

@compute @workgroup_size(8, 8, 1)
fn mc_iso_main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    read_mc_iso_uniforms();
    let pixel = tile_pixel(group, groups, local);
    if any(pixel >= u.image_size) {
        return;
    }
    let hit = textureLoad(gbuffer, vec2<i32>(pixel), 0);
    let behind = behind_volume(pixel);
    var out = behind;
    if hit.w >= 0.0 {
        let p = hit.xyz;
        let surface = raycast_uniforms.iso_colors[nearest_surface(normalised_scalar(p))];
        let c = surface.rgb;
        let view_dir = camera_ray_at(pixel, primary_offset(pixel)).dir;
        let n = facing_normal(p, -view_dir);
        var state = rng_seed(pixel, u.frame_index ^ 0x51ed270bu);
        let diffuse = light.env_intensity * env_lookup(env_irradiance, n);
        let r = normalize(view_dir - 2.0 * dot(n, view_dir) * n);
        var specular = vec3<f32>(0.0);
        var scattered = vec3<f32>(0.0);
        for (var k = 0u; k < mc.secondary; k++) {
            let ds = lobe_direction(r, light.shininess, next_random(&state), next_random(&state));
            specular += select(vec3<f32>(0.0), env_lookup(env_map, ds), dot(n, ds) > 0.0);
            scattered += scattered_light(p, n, c, &state);
        }
        let s_count = f32(max(mc.secondary, 1u));
        specular *= light.env_intensity / s_count;
        scattered /= s_count;
        let color = (1.0 - mc.translucency) * light.diffuse * c * diffuse
            + mc.translucency * c * scattered
            + light.specular * specular;
        out = vec4<f32>(color * surface.a, surface.a) + (1.0 - surface.a) * behind;
    }
    textureStore(output_linear, pixel, out);
}
