// Local piecewise integration (Hernell et al. 2008): at every map voxel x the
// transmittance of the segment from x towards the key light,
//     T_lp(x) = 1 − α_lp(x) = Π_n (1 − α(x_n)),  x_n on [x, x + min(L, d)·l]
// (d the distance to a point light), by the shadow rays' march (steps of
// shadow_step_voxels, coloured by colored_shadows, leaping empty bricks).
// Empty space: a voxel whose brick is more bricks from anything visible than the
// segment can cross has T_lp = 1 without a march.

#import "common/global_light.wgsl"

fn segment_reaches_visible(p: vec3<f32>) -> bool {
    if light.shadow_skip == 0u {
        return true;
    }
    let cell = min(vec3<u32>(p * u.volume_dims / f32(u.brick_size)), u.brick_grid - 1u);
    let reach = u32(ceil(max_voxels_of_segment() / f32(u.brick_size))) + 1u;
    return textureLoad(brick_distance, vec3<i32>(cell), 0).r <= reach;
}

// The most voxels along any axis a segment of L scene units crosses.
fn max_voxels_of_segment() -> f32 {
    // Texture axis a moves by row_a(M) · d per unit scene direction d.
    let m = transpose(tex_from_scene3());
    let per_scene = vec3<f32>(length(m[0]), length(m[1]), length(m[2])) * u.volume_dims;
    return gl.segment_scene * max(max(per_scene.x, per_scene.y), per_scene.z);
}

@compute @workgroup_size(4, 4, 4)
fn global_light_segments_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    read_global_uniforms();
    if any(gid >= gl.map_dims) {
        return;
    }
    let p = map_voxel_position(gid);
    var t = vec3<f32>(1.0);
    let to = to_light(0u, p, 0u, 1u, 0.0);
    // (A point light at the voxel's centre: no segment.)
    if to.w > 0.0 && segment_reaches_visible(p) {
        t = shadow_transmittance(p, vec4<f32>(to.xyz, min(gl.segment_scene, to.w)), false);
    }
    textureStore(global_out, gid, vec4<f32>(t, 1.0));
}
