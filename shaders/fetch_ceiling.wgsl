// Performance ceiling for ray casting: the same rays, steps and trilinear fetches as
// raycast.wgsl (volume_texel, in the volume's layout), with no classification,
// compositing or early termination. The sum is written out only so the fetches
// cannot be optimised away.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"

@compute @workgroup_size(8, 8, 1)
fn fetch_ceiling_main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
) {
    read_raycast_uniforms();
    let pixel = tile_pixel(group, groups, local);
    if any(pixel >= u.image_size) {
        return;
    }
    let m = setup_march(pixel);
    var sum = 0.0;
    for (var i = 0u; i < m.full_steps; i++) {
        sum += volume_texel(step_position(m, i));
    }
    if m.last_fraction > 0.0 {
        sum += volume_texel(last_step_position(m));
    }
    textureStore(output_linear, pixel, vec4<f32>(sum * 1e-3, 0.0, 0.0, 1.0));
}
