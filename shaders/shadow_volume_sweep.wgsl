// The shadow volume built by a sweep (Behrens & Ratering 1998): slices of the shadow
// volume across the axis the light travels most along, one dispatch each, in the
// order the light meets them. A voxel centre p of slice k looks back one slice along
// the light to q = p + l / |l_axis| (l towards the light, in shadow-voxel units), on
// slice k − 1, and
//     T(p) = T(q) · exp(−Σ τ over p → q)
// with T(q) interpolated bilinearly in slice k − 1 (1 outside the volume: light
// enters unattenuated) and τ as for shadow rays (common/shadow_rays.wgsl), the
// segment cut into steps of at most shadow_step_voxels. A light with a size sweeps
// its n disc directions side by side and stores their mean. Directional lights only
// (every voxel must look back along the same direction), up to 30° wide.
//
// With LIGHT_MAP = 1 the sweep builds the light map (lumivox_scene::light_map)
// instead: each slice texel also carries the forward-scattered light
//     I(p) = B_r[I](q) · exp(−Σ τ (1 − s c)),   r = tan θ_blur · |p − q|
// (B_r: the previous slice's indirect light over a disc of radius r, 7 taps) and
// the output is mix(T, I, s).

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/shadow_rays.wgsl"

struct SweepStep {
    // This dispatch's place in the sweep order (0: the slice nearest the light).
    order: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

override LIGHT_MAP: u32 = 0u;

@group(2) @binding(0) var shadow_out: texture_storage_3d<rgba16float, write>;
// Two slices (this one, the one before) × n directions × (T, and I for the light
// map) of RGB light.
@group(2) @binding(1) var<storage, read_write> slices: array<vec4<f32>>;
@group(2) @binding(2) var<uniform> sweep_uniforms: SweepStep;
// Read once per invocation into `sweep` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl).
var<private> sweep: SweepStep;

fn read_sweep_uniforms() {
    sweep = sweep_uniforms;
}

// The other two axes of the sweep axis, and the axis itself, as a permutation.
fn axes() -> vec3<u32> {
    return vec3<u32>((light.sweep_axis + 1u) % 3u, (light.sweep_axis + 2u) % 3u, light.sweep_axis);
}

fn slice_dims() -> vec2<u32> {
    let a = axes();
    return vec2<u32>(light.shadow_volume_dims[a.x], light.shadow_volume_dims[a.y]);
}

// Directions swept side by side: the light's disc samples, or its centre alone.
fn sweep_directions() -> u32 {
    return select(1u, light.soft_samples, light.lights[0].radiance.a > 0.0);
}

fn slice_channels() -> u32 {
    return select(1u, 2u, LIGHT_MAP == 1u);
}

fn slice_index(ping: u32, direction: u32, channel: u32, texel: vec2<u32>) -> u32 {
    let d = slice_dims();
    let plane = (ping * sweep_directions() + direction) * slice_channels() + channel;
    return (plane * d.y + texel.y) * d.x + texel.x;
}

// Channel `channel` (0 T, 1 I) of the previous slice at continuous texel position c
// (centres at integers); 1 outside it.
fn previous_slice(ping: u32, direction: u32, channel: u32, c: vec2<f32>) -> vec3<f32> {
    let d = vec2<i32>(slice_dims());
    let base = floor(c);
    let f = c - base;
    var t = vec3<f32>(0.0);
    for (var k = 0u; k < 4u; k++) {
        let o = vec2<i32>(i32(k & 1u), i32(k >> 1u));
        let texel = vec2<i32>(base) + o;
        let w = select(1.0 - f.x, f.x, o.x == 1) * select(1.0 - f.y, f.y, o.y == 1);
        let inside = all(texel >= vec2<i32>(0)) && all(texel < d);
        let value = select(vec3<f32>(1.0), slices[slice_index(ping, direction, channel, vec2<u32>(max(texel, vec2<i32>(0))))].xyz, inside);
        t += w * value;
    }
    return t;
}

// B_r[I] at c: a quarter at c, an eighth at each of six points at radius r.
fn blurred_indirect(ping: u32, direction: u32, c: vec2<f32>, r: f32) -> vec3<f32> {
    var sum = 0.25 * previous_slice(ping, direction, 1u, c);
    for (var k = 0u; k < 6u; k++) {
        let a = f32(k) * 1.04719755;
        sum += 0.125 * previous_slice(ping, direction, 1u, c + r * vec2<f32>(cos(a), sin(a)));
    }
    return sum;
}

@compute @workgroup_size(8, 8, 1)
fn shadow_volume_sweep_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    read_sweep_uniforms();
    let d = slice_dims();
    if any(gid.xy >= d) {
        return;
    }
    let a = axes();
    let n_dirs = sweep_directions();
    let depth = light.shadow_volume_dims[a.z];
    let tex_from_scene3 = mat3x3<f32>(u.tex_from_scene[0].xyz, u.tex_from_scene[1].xyz, u.tex_from_scene[2].xyz);
    // Shadow-voxel units per texture unit.
    let sv_per_tex = u.volume_dims / light.shadow_volume_downsample;
    let centre_dir = tex_from_scene3 * light.lights[0].vector.xyz * sv_per_tex;
    // The light arrives from the + side of the axis when it points there.
    let from_plus = centre_dir[a.z] > 0.0;
    let k = select(sweep.order, depth - 1u - sweep.order, from_plus);
    var v = vec3<u32>(0u);
    v[a.x] = gid.x;
    v[a.y] = gid.y;
    v[a.z] = k;
    let p_sv = vec3<f32>(v) + 0.5;
    let ping = sweep.order % 2u;
    var mean = vec3<f32>(0.0);
    for (var s = 0u; s < n_dirs; s++) {
        let l = tex_from_scene3 * to_light(0u, vec3<f32>(0.0), s, n_dirs, 0.0).xyz * sv_per_tex;
        let back = l / max(abs(l[a.z]), 1e-6);
        let q_sv = p_sv + back;
        var t = vec3<f32>(1.0);
        var indirect = vec3<f32>(1.0);
        let q_slice = vec2<f32>(q_sv[a.x], q_sv[a.y]) - 0.5;
        if sweep.order > 0u {
            t = previous_slice(1u - ping, s, 0u, q_slice);
            if LIGHT_MAP == 1u {
                indirect = blurred_indirect(1u - ping, s, q_slice, light.light_map_spread * length(back));
            }
        }
        // Volume voxels from p to q, in sub-steps.
        let length_voxels = voxels_along(back / sv_per_tex);
        // (Bounded: the validated light width keeps every direction ≥ 5° off the slices.)
        let parts = clamp(u32(ceil(length_voxels / light.shadow_step_voxels)), 1u, 256u);
        var optical = vec3<f32>(0.0);
        var optical_indirect = vec3<f32>(0.0);
        for (var i = 0u; i < parts; i++) {
            let x_sv = mix(p_sv, q_sv, (f32(i) + 0.5) / f32(parts));
            let x = x_sv / sv_per_tex;
            if kept(x) {
                // step_optical_depth, with the indirect light's share.
                let src = classify(normalised_scalar(x));
                let tau = -log(max(1.0 - src.a, 1e-6)) * (length_voxels / f32(parts)) / light.table_step_voxels;
                optical += tau * chroma_factors(src.rgb);
                let albedo = clamp(src.rgb, vec3<f32>(0.0), vec3<f32>(1.0));
                optical_indirect += tau * (1.0 - light.light_map_scattering * albedo);
            }
        }
        t *= exp(-optical);
        slices[slice_index(ping, s, 0u, gid.xy)] = vec4<f32>(t, 1.0);
        if LIGHT_MAP == 1u {
            indirect *= exp(-optical_indirect);
            slices[slice_index(ping, s, 1u, gid.xy)] = vec4<f32>(indirect, 1.0);
            mean += mix(t, indirect, light.light_map_scattering);
        } else {
            mean += t;
        }
    }
    textureStore(shadow_out, v, vec4<f32>(mean / f32(n_dirs), 1.0));
}
