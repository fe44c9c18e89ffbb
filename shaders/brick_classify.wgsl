// Classifies every brick as empty or occupied for the current transfer function or
// isovalues, in O(1) per brick (tutorial, "Empty Space Skipping"):
//
// - TF: the brick's texel range [lo, hi] maps to the normalised range [s_lo, s_hi]
//   and to table positions x = s·(N − 1). A sample at x interpolates entries ⌊x⌋
//   and ⌊x⌋ + 1, so the brick is occupied iff an entry in [⌊x_lo⌋, ⌊x_hi⌋ + 1] has
//   opacity > 0: with the prefix count P[k] = #{ j < k : α_j > 0 } that is
//       P[⌊x_hi⌋ + 2] − P[⌊x_lo⌋] > 0,
//   widened by one entry on each side for rounding.
// - Isovalues: occupied iff some isovalue lies in [s_lo, s_hi]. A crossing between
//   two samples in different bricks lies in one of them, inside its range.
// - Hybrid: either.

#import "common/brick_uniforms.wgsl"
#import "common/tf_table.wgsl"

@group(0) @binding(1) var<storage, read> minmax: array<vec2<f32>>;
// P[0..=N]: how many table entries before k have non-zero opacity.
@group(0) @binding(2) var<storage, read> opacity_prefix: array<u32, TF_TABLE_LEN + 1u>;
@group(0) @binding(3) var<storage, read_write> occupancy: array<u32>;
// The same flags as a grid, which the first distance pass reads (brick_distance.wgsl).
@group(0) @binding(4) var occupancy_grid: texture_storage_3d<r32uint, write>;

fn occupied_by_tf(s_lo: f32, s_hi: f32) -> bool {
    let scale = f32(TF_TABLE_LEN - 1u);
    // Entries ⌊x_lo⌋ ..= ⌊x_hi⌋ + 1, widened by one on each side.
    let first = max(u32(s_lo * scale), 1u) - 1u;
    let last = min(u32(s_hi * scale) + 2u, TF_TABLE_LEN - 1u);
    return opacity_prefix[last + 1u] - opacity_prefix[first] > 0u;
}

fn occupied_by_iso(s_lo: f32, s_hi: f32) -> bool {
    var hit = false;
    for (var k = 0u; k < b.iso_count; k++) {
        let v = brick_uniforms.iso_values[k / 4u][k % 4u];
        hit = hit || (v >= s_lo && v <= s_hi);
    }
    return hit;
}

@compute @workgroup_size(64, 1, 1)
fn brick_classify_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_brick_uniforms();
    let count = b.brick_grid.x * b.brick_grid.y * b.brick_grid.z;
    if gid.x >= count {
        return;
    }
    let range = minmax[gid.x];
    let ends = clamp(range * b.value_scale + b.value_offset, vec2<f32>(0.0), vec2<f32>(1.0));
    let s_lo = min(ends.x, ends.y);
    let s_hi = max(ends.x, ends.y);
    var occupied = true;
    if b.classify_by == 0u {
        occupied = occupied_by_tf(s_lo, s_hi);
    } else if b.classify_by == 1u {
        occupied = occupied_by_iso(s_lo, s_hi);
    } else if b.classify_by == 3u {
        occupied = occupied_by_tf(s_lo, s_hi) || occupied_by_iso(s_lo, s_hi);
    }
    occupancy[gid.x] = u32(occupied);
    let g = b.brick_grid;
    let c = vec3<u32>(gid.x % g.x, (gid.x / g.x) % g.y, gid.x / (g.x * g.y));
    textureStore(occupancy_grid, c, vec4<u32>(u32(occupied), 0u, 0u, 0u));
}
