// Min–max of every brick, apron included (lumivox_scene::bricks): one thread per
// brick reads the texels ((size + 2)³ at most) that trilinear samples inside the
// brick can touch. Values are raw texels, before the value map, so a change of
// value range or TF needs only brick_classify.wgsl, never this pass.

#import "common/brick_uniforms.wgsl"

// The volume in its layout (VOLUME_LAYOUT, as in common/raycast_bindings.wgsl): a
// 3D texture, or slice pairs whose r holds slice z; the other is a placeholder.
override VOLUME_LAYOUT: u32 = 0u;
@group(0) @binding(1) var volume_tex: texture_3d<f32>;
@group(0) @binding(2) var<storage, read_write> minmax: array<vec2<f32>>;
@group(0) @binding(3) var volume_slices: texture_2d_array<f32>;

fn texel(c: vec3<i32>) -> f32 {
    if VOLUME_LAYOUT == 1u {
        return textureLoad(volume_slices, c.xy, c.z, 0).r;
    }
    return textureLoad(volume_tex, c, 0).r;
}

@compute @workgroup_size(4, 4, 4)
fn brick_minmax_main(@builtin(global_invocation_id) brick: vec3<u32>) {
    read_brick_uniforms();
    if any(brick >= b.brick_grid) {
        return;
    }
    let lo = max(vec3<i32>(brick * b.brick_size) - 1, vec3<i32>(0));
    let hi = min(vec3<i32>((brick + 1u) * b.brick_size), vec3<i32>(b.volume_dims) - 1);
    var range = vec2<f32>(3.4e38, -3.4e38);
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                let v = texel(vec3<i32>(x, y, z));
                range = vec2<f32>(min(range.x, v), max(range.y, v));
            }
        }
    }
    minmax[brick.x + b.brick_grid.x * (brick.y + b.brick_grid.y * brick.z)] = range;
}
