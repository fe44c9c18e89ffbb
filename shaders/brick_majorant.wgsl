// The path tracer's majorant grid: per brick the largest table opacity any sample
// inside it can have, over the table entries its value range reaches (the same
// entries brick_classify.wgsl counts: ⌊x_lo⌋ − 1 ..= ⌊x_hi⌋ + 2 at x = s·(N − 1)).
// A sample interpolates two neighbouring entries, so it never exceeds their
// maximum; σ̄ = −ln(1 − α_max) / Δ bounds σ_t in the brick.

#import "common/brick_uniforms.wgsl"
#import "common/tf_table.wgsl"

@group(0) @binding(1) var<storage, read> minmax: array<vec2<f32>>;
// The ray caster's TF table (common/classify.wgsl): a texel fetch per entry, which
// lavapipe vectorises where it loads a storage buffer lane by lane.
@group(0) @binding(2) var tf_table: texture_1d<f32>;
// The grid the path tracer reads (common/path_bindings.wgsl).
@group(0) @binding(3) var alpha_max: texture_storage_3d<r32float, write>;

fn table_alpha(k: u32) -> f32 {
    return textureLoad(tf_table, k, 0).a;
}

@compute @workgroup_size(64, 1, 1)
fn brick_majorant_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_brick_uniforms();
    let count = b.brick_grid.x * b.brick_grid.y * b.brick_grid.z;
    if gid.x >= count {
        return;
    }
    let range = minmax[gid.x];
    let ends = clamp(range * b.value_scale + b.value_offset, vec2<f32>(0.0), vec2<f32>(1.0));
    let scale = f32(TF_TABLE_LEN - 1u);
    let first = max(u32(min(ends.x, ends.y) * scale), 1u) - 1u;
    let last = min(u32(max(ends.x, ends.y) * scale) + 2u, TF_TABLE_LEN - 1u);
    var a = 0.0;
    for (var k = first; k <= last; k++) {
        a = max(a, table_alpha(k));
    }
    let g = b.brick_grid;
    let c = vec3<u32>(gid.x % g.x, (gid.x / g.x) % g.y, gid.x / (g.x * g.y));
    textureStore(alpha_max, c, vec4<f32>(a, 0.0, 0.0, 0.0));
}
