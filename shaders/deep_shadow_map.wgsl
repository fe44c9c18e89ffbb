// The deep shadow map (Lokovic & Veach 2000; built on the GPU as in Hadwiger et al.
// 2006; tutorial, "Deep Shadow Maps"). Each texel's ray from the key light
// (common/light_space.wgsl) integrates the RGB transmittance T(t) as shadow rays do
// (common/shadow_rays.wgsl), step by step on a grid shared by all texels, and keeps at most N keys (t_k, T_k) whose piecewise-
// linear interpolation stays within ε of T at every step:
//   - the first key is where the ray's first step begins, T = 1;
//   - from the last key (t_0, T_0) every sample (t, T) since bounds the slope of the
//     next segment to [(T − ε − T_0)/(t − t_0), (T + ε − T_0)/(t − t_0)] per channel;
//     the running intersection of these intervals is the cone of lines that pass
//     within ε of all of them;
//   - when a sample empties the cone, a key is placed at the previous sample on the
//     cone's middle line, and the cone restarts from it with that sample;
//   - the ray's last sample (or the first where T < 10⁻⁴) ends the texel with a key
//     on the cone, or at its own T when the keys ran out.
// Unused keys hold t = 3.4e38. Keys are not clamped to [0, 1] (that could move a
// segment away from the samples it covers); the lookup clamps. The ray caster
// interpolates the keys along depth and the four nearest texels bilinearly.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/shadow_rays.wgsl"
#import "common/light_space.wgsl"

// Key k of texel (x, y) at (x, y) in layer k.
@group(2) @binding(0) var dsm_out: texture_storage_2d_array<rgba32float, write>;

struct Compressor {
    key_t: f32,
    key_value: vec3<f32>,
    lo: vec3<f32>,
    hi: vec3<f32>,
    prev_t: f32,
    prev_value: vec3<f32>,
    count: u32,
}

fn emit(texel: vec2<u32>, c: ptr<function, Compressor>, t: f32, value: vec3<f32>) {
    textureStore(dsm_out, texel, (*c).count, vec4<f32>(t, value));
    (*c).count += 1u;
}

// Adds sample (t, value): either narrows the cone or places a key at the previous sample.
fn add_sample(texel: vec2<u32>, c: ptr<function, Compressor>, t: f32, value: vec3<f32>) {
    let eps = light.dsm_epsilon;
    let span = t - (*c).key_t;
    let lo = max((*c).lo, (value - eps - (*c).key_value) / span);
    let hi = min((*c).hi, (value + eps - (*c).key_value) / span);
    // One key stays for the end of the ray.
    if any(lo > hi) && (*c).count + 1u < light.dsm_keys {
        let slope = 0.5 * ((*c).lo + (*c).hi);
        let at = (*c).key_value + slope * ((*c).prev_t - (*c).key_t);
        emit(texel, c, (*c).prev_t, at);
        (*c).key_t = (*c).prev_t;
        (*c).key_value = at;
        let restart = t - (*c).key_t;
        (*c).lo = (value - eps - at) / restart;
        (*c).hi = (value + eps - at) / restart;
    } else {
        (*c).lo = lo;
        (*c).hi = hi;
    }
    (*c).prev_t = t;
    (*c).prev_value = value;
}

fn finish(texel: vec2<u32>, c: ptr<function, Compressor>) {
    var last = (*c).prev_value;
    if all((*c).lo <= (*c).hi) && (*c).prev_t > (*c).key_t {
        let slope = 0.5 * ((*c).lo + (*c).hi);
        last = (*c).key_value + slope * ((*c).prev_t - (*c).key_t);
    }
    if (*c).prev_t > (*c).key_t {
        emit(texel, c, (*c).prev_t, last);
    }
    for (var k = (*c).count; k < light.dsm_keys; k++) {
        textureStore(dsm_out, texel, k, vec4<f32>(3.4e38, last));
    }
}

@compute @workgroup_size(8, 8, 1)
fn deep_shadow_map_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    if any(gid.xy >= vec2<u32>(light.map_size)) {
        return;
    }
    let m = light_texel_march(gid.xy);
    var c: Compressor;
    c.key_t = m.t_start;
    c.key_value = vec3<f32>(1.0);
    c.lo = vec3<f32>(-3.4e38);
    c.hi = vec3<f32>(3.4e38);
    c.prev_t = m.t_start;
    c.prev_value = vec3<f32>(1.0);
    c.count = 0u;
    emit(gid.xy, &c, m.t_start, vec3<f32>(1.0));
    var depth = vec3<f32>(0.0);
    for (var i = 0u; i < m.full_steps; i++) {
        depth += step_optical_depth(step_position(m, i), light.shadow_step_voxels, false);
        let t_end = m.t_start + f32(i + 1u) * m.dt;
        let value = exp(-depth);
        add_sample(gid.xy, &c, t_end, value);
        if all(value < vec3<f32>(1e-4)) {
            break;
        }
    }
    finish(gid.xy, &c);
}
