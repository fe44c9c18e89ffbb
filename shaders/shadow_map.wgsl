// The shadow map (Williams 1978; tutorial, "Shadow Maps"): for every texel of the
// key light's view (common/light_space.wgsl), the depth along its ray where the table
// opacity first reaches opaque_alpha (interpolated between the two samples around
// it), or 3.4e38 where it never does. The
// ray caster compares each sample's depth with it, percentage-closer filtered.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/shadow_rays.wgsl"
#import "common/light_space.wgsl"

@group(2) @binding(0) var shadow_map_out: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8, 1)
fn shadow_map_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    if any(gid.xy >= vec2<u32>(light.map_size)) {
        return;
    }
    let m = light_texel_march(gid.xy);
    var first_hit = 3.4e38;
    var previous = 0.0;
    for (var i = 0u; i < m.full_steps; i++) {
        let t = step_t(m, i);
        let a = classify(normalised_scalar(position_at(m, t))).a;
        if a >= light.opaque_alpha {
            // Where the opacity crosses the threshold, linearly between the samples,
            // so that the depth does not depend on where the steps happen to fall.
            let w = select((light.opaque_alpha - previous) / max(a - previous, 1e-20), 1.0, i == 0u);
            first_hit = t - (1.0 - w) * m.dt;
            break;
        }
        previous = a;
    }
    textureStore(shadow_map_out, gid.xy, vec4<f32>(first_hit, 0.0, 0.0, 0.0));
}
