// The Chebyshev distance, in bricks, from every brick to the nearest occupied one,
// capped at MAX_BRICK_DISTANCE: the distance map that lets a ray leap over a whole
// empty neighbourhood at once instead of one brick per step (tutorial, "Empty Space
// Skipping"; a chessboard distance transform as in Sramek & Kaufman 2000).
//
// The transform is separable; three passes, one per axis (override AXIS), each
//     d'(x) = min over |k| ≤ D of max(|k|, d(x + k e_axis)),   capped at D,
// starting from d = 0 for occupied bricks and D for empty ones. The result is
// exactly min(D, true distance). A brick at distance d ≥ 1 is the centre of a cube
// of (2d − 1)³ bricks that are all empty (common/bricks.wgsl leaps over it).

#import "common/brick_uniforms.wgsl"

override AXIS: u32 = 0u;
// Keep equal to lumivox_scene::bricks::MAX_BRICK_DISTANCE.
const MAX_BRICK_DISTANCE: i32 = 8;

// Pass x reads the occupancy flags, passes y and z the previous pass's distances,
// each as a grid texture: every invocation reads 2D + 1 bricks, and lavapipe fetches
// a texel for all lanes at once where it loads a storage buffer lane by lane (a TF
// change on a 32³ brick grid took 7.2-7.6 ms with buffers, the passes nearly all of
// it; docs/performance.md).
@group(0) @binding(1) var source: texture_3d<u32>;
// This pass's result: the next pass's source, or after pass z the ray loop's map.
@group(0) @binding(2) var result: texture_storage_3d<r32uint, write>;

fn source_distance(c: vec3<i32>) -> i32 {
    let v = textureLoad(source, c, 0).r;
    if AXIS == 0u {
        return select(MAX_BRICK_DISTANCE, 0, v != 0u);
    }
    return i32(v);
}

@compute @workgroup_size(64, 1, 1)
fn brick_distance_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_brick_uniforms();
    let g = b.brick_grid;
    if gid.x >= g.x * g.y * g.z {
        return;
    }
    let c = vec3<i32>(vec3<u32>(gid.x % g.x, (gid.x / g.x) % g.y, gid.x / (g.x * g.y)));
    let n = i32(g[AXIS]);
    let lo = max(c[AXIS] - MAX_BRICK_DISTANCE, 0);
    let hi = min(c[AXIS] + MAX_BRICK_DISTANCE, n - 1);
    var d = MAX_BRICK_DISTANCE;
    for (var k = lo; k <= hi; k++) {
        var p = c;
        p[AXIS] = k;
        d = min(d, max(abs(k - c[AXIS]), source_distance(p)));
    }
    textureStore(result, c, vec4<u32>(u32(d), 0u, 0u, 0u));
}
