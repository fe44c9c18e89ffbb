// The precomputed gradient volume in rgba32float (common/gradient_filter.wgsl): for
// 16-bit unorm and f32 volumes, whose values f16 would round.

#import "common/raycast_bindings.wgsl"
#import "common/gradient_filter.wgsl"

@group(2) @binding(0) var gradient_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(4, 4, 4)
fn gradient_volume_f32_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    if any(vec3<f32>(gid) >= u.volume_dims) {
        return;
    }
    textureStore(gradient_out, vec3<i32>(gid), gradient_texel(vec3<i32>(gid)));
}
