// Global light propagation by local piecewise integration (Hernell, Ljung &
// Ynnerman 2008; tutorial, "Global Light Propagation"), shared by its three
// kernels: the local segments (global_light_segments.wgsl), the shadow volume
// representation (global_light_svr.wgsl) and the in-scattering
// (global_light_scatter.wgsl). All light is the key light's, I0 = 1: the ray caster
// multiplies by its colour, so a colour change recomputes nothing.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/shadow_rays.wgsl"
#import "common/global_uniforms.wgsl"

@group(2) @binding(0) var global_out: texture_storage_3d<rgba16float, write>;
// T_lp = 1 − α_lp per map voxel (RGB).
@group(2) @binding(1) var segments: texture_3d<f32>;
// T_g = 1 − α_g per SVR voxel (RGB).
@group(2) @binding(2) var svr: texture_3d<f32>;
// The in-scattering map of `first` directions.
@group(2) @binding(3) var scatter_previous: texture_3d<f32>;
@group(2) @binding(4) var<uniform> global_uniforms: GlobalUniforms;
// Read once per invocation into `gl` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl); arrays are read from the block.
var<private> gl: GlobalUniforms;

fn read_global_uniforms() {
    gl = global_uniforms;
}

fn tex_from_scene3() -> mat3x3<f32> {
    return mat3x3<f32>(u.tex_from_scene[0].xyz, u.tex_from_scene[1].xyz, u.tex_from_scene[2].xyz);
}

// Texture position of a map voxel's centre.
fn map_voxel_position(v: vec3<u32>) -> vec3<f32> {
    return (vec3<f32>(v) + 0.5) / vec3<f32>(gl.map_dims);
}

// Texture position of an SVR voxel's centre (clamped into the volume).
fn svr_voxel_position(v: vec3<u32>) -> vec3<f32> {
    let voxel = (vec3<f32>(v) + 0.5) * gl.svr_downsample;
    return clamp(voxel / u.volume_dims, vec3<f32>(0.0), vec3<f32>(1.0));
}

// Volume texture coordinates → SVR texture coordinates.
fn svr_scale() -> vec3<f32> {
    return u.volume_dims / (vec3<f32>(gl.svr_dims) * gl.svr_downsample);
}

fn inside_volume(p: vec3<f32>) -> bool {
    return all(p >= vec3<f32>(0.0)) && all(p <= vec3<f32>(1.0));
}

// I_d(s0) = (1 − α_g(s1)) (1 − α_lp(s0)), s1 = s0 + L·l. Past the light (a point
// light nearer than L) or out of the volume towards it, s0's segment is all there is.
fn direct_light(p: vec3<f32>) -> vec3<f32> {
    let to = to_light(0u, p, 0u, 1u, 0.0);
    let local = textureSampleLevel(segments, linear_clamp, p, 0.0).rgb;
    let s1 = p + tex_from_scene3() * to.xyz * gl.segment_scene;
    if to.w <= gl.segment_scene || !inside_volume(s1) {
        return local;
    }
    return local * textureSampleLevel(svr, linear_clamp, s1 * svr_scale(), 0.0).rgb;
}
