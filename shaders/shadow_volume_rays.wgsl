// The shadow volume (Behrens & Ratering 1998; tutorial, "3D Texture Caching") built
// by rays: at the centre of every shadow-volume voxel, the key light's transmittance
// by the same soft shadow rays the "rays" mode casts per sample
// (common/shadow_rays.wgsl), for any light. The ray caster then reads it with one
// trilinear fetch per sample.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/shadow_rays.wgsl"
#import "common/hash.wgsl"

@group(2) @binding(0) var shadow_out: texture_storage_3d<rgba16float, write>;

// Texture position of shadow-volume voxel v's centre (clamped into the volume).
fn shadow_voxel_position(v: vec3<u32>) -> vec3<f32> {
    let voxel = (vec3<f32>(v) + 0.5) * light.shadow_volume_downsample;
    return clamp(voxel / u.volume_dims, vec3<f32>(0.0), vec3<f32>(1.0));
}

@compute @workgroup_size(4, 4, 4)
fn shadow_volume_rays_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    if any(gid >= light.shadow_volume_dims) {
        return;
    }
    let p = shadow_voxel_position(gid);
    let rotation = 6.2831853 * pixel_random(gid.xy, gid.z);
    let t = soft_transmittance(0u, p, rotation, false);
    textureStore(shadow_out, gid, vec4<f32>(t, 1.0));
}
