// The shadow volume representation (Hernell et al. 2008): at every SVR voxel x,
// coarser than the volume, the global transmittance to the key light chained from
// the local segments,
//     T_g(x) = 1 − α_g(x) = Π_k T_lp(x + k·L·l),   k = 0 .. ⌈t_exit / L⌉ − 1
// where t_exit is where the line towards the light leaves the crop box (or reaches
// a point light): one trilinear lookup per segment, not one fetch per sample.

#import "common/global_light.wgsl"

@compute @workgroup_size(4, 4, 4)
fn global_light_svr_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    read_global_uniforms();
    if any(gid >= gl.svr_dims) {
        return;
    }
    let p = svr_voxel_position(gid);
    let to = to_light(0u, p, 0u, 1u, 0.0);
    let dir = tex_from_scene3() * to.xyz;
    let t_exit = min(intersect_box(p, dir, u.crop_min, u.crop_max).y, to.w);
    let n = u32(clamp(ceil(t_exit / gl.segment_scene), 0.0, MAX_STEPS));
    var t = vec3<f32>(1.0);
    for (var k = 0u; k < n && max(max(t.x, t.y), t.z) > 1e-4; k++) {
        let x = p + dir * (f32(k) * gl.segment_scene);
        t *= textureSampleLevel(segments, linear_clamp, x, 0.0).rgb;
    }
    textureStore(global_out, gid, vec4<f32>(t, 1.0));
}
