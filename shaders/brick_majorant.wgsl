// The path tracer's majorant grid: per brick the largest table opacity any sample
// inside it can have, over the table entries its value range reaches (the same
// entries brick_classify.wgsl counts: ⌊x_lo⌋ − 1 ..= ⌊x_hi⌋ + 2 at x = s·(N − 1)).
// A sample interpolates two neighbouring entries, so it never exceeds their
// maximum; σ̄ = −ln(1 − α_max) / Δ bounds σ_t in the brick.

#import "common/brick_uniforms.wgsl"
#import "common/tf_table.wgsl"

@group(0) @binding(1) var<storage, read> minmax: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> tf_pairs: array<vec4<u32>, TF_TABLE_LEN>;
@group(0) @binding(3) var<storage, read_write> alpha_max: array<f32>;

// Entry k's opacity: the a of the first half of pair k.
fn table_alpha(k: u32) -> f32 {
    return unpack2x16float(tf_pairs[k].y).y;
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
    alpha_max[gid.x] = a;
}
