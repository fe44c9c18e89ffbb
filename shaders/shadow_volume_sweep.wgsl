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

@group(2) @binding(0) var shadow_out: texture_storage_3d<rgba16float, write>;
// Two slices (this one, the one before) × n directions of RGB transmittance.
@group(2) @binding(1) var<storage, read_write> slices: array<vec4<f32>>;
@group(2) @binding(2) var<uniform> sweep: SweepStep;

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

fn slice_index(ping: u32, direction: u32, texel: vec2<u32>) -> u32 {
    let d = slice_dims();
    return ((ping * sweep_directions() + direction) * d.y + texel.y) * d.x + texel.x;
}

// Transmittance of the previous slice at continuous texel position c (centres at
// integers); 1 outside it.
fn previous_slice(ping: u32, direction: u32, c: vec2<f32>) -> vec3<f32> {
    let d = vec2<i32>(slice_dims());
    let base = floor(c);
    let f = c - base;
    var t = vec3<f32>(0.0);
    for (var k = 0u; k < 4u; k++) {
        let o = vec2<i32>(i32(k & 1u), i32(k >> 1u));
        let texel = vec2<i32>(base) + o;
        let w = select(1.0 - f.x, f.x, o.x == 1) * select(1.0 - f.y, f.y, o.y == 1);
        let inside = all(texel >= vec2<i32>(0)) && all(texel < d);
        let value = select(vec3<f32>(1.0), slices[slice_index(ping, direction, vec2<u32>(max(texel, vec2<i32>(0))))].xyz, inside);
        t += w * value;
    }
    return t;
}

@compute @workgroup_size(8, 8, 1)
fn shadow_volume_sweep_main(@builtin(global_invocation_id) gid: vec3<u32>) {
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
        if sweep.order > 0u {
            t = previous_slice(1u - ping, s, vec2<f32>(q_sv[a.x], q_sv[a.y]) - 0.5);
        }
        // Volume voxels from p to q, in sub-steps.
        let length_voxels = length(back * light.shadow_volume_downsample);
        // (Bounded: the validated light width keeps every direction ≥ 5° off the slices.)
        let parts = clamp(u32(ceil(length_voxels / light.shadow_step_voxels)), 1u, 256u);
        var optical = vec3<f32>(0.0);
        for (var i = 0u; i < parts; i++) {
            let x_sv = mix(p_sv, q_sv, (f32(i) + 0.5) / f32(parts));
            let x = x_sv / sv_per_tex;
            if kept(x) {
                optical += step_optical_depth(x, length_voxels / f32(parts), false);
            }
        }
        t *= exp(-optical);
        slices[slice_index(ping, s, gid.xy)] = vec4<f32>(t, 1.0);
        mean += t;
    }
    textureStore(shadow_out, v, vec4<f32>(mean / f32(n_dirs), 1.0));
}
