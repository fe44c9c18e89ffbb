// Sampling a multiresolution volume (tutorial, "Memory Management", Ljung et al.
// 2004, 2006): volume_tex is then the packed atlas of 16³ blocks, each at its
// level, and block_index holds per block its atlas offset and level (or, for a
// block the TF leaves empty, its mean in x and level EMPTY_LEVEL). The CPU twin is
// lumivox_multires::Atlas::sample; lumivox_scene::multires has the formulas.
//
// Intrablock sampling: the nearest block, its local position clamped to the sample
// boundary [δ, 1 − δ], δ = 1/(2e) for e samples per axis, then one trilinear fetch
// inside the block's samples.
//
// Interblock interpolation: the normalised sum over the eight blocks around the
// nearest block corner,
//     φ(p) = Σ_b ω_b φ_b(p) / Σ_b ω_b,   ω_b = Π_axes (e or 1 − e),
// with e(ρ, δ_i, δ_j) the edge weight of the edge joining b to its neighbour
// along that axis.
//
// The same sampling reads the gradient atlas (gradient_tex when a multiresolution
// volume has precomputed gradients): per texel ∇s (xyz; w unused), in the value
// atlas's layout. multires_fetch takes the atlas and what an empty block's mean
// is scaled by: VALUE_MEAN for values, zero for gradients (a constant has none).

#import "common/raycast_bindings.wgsl"

// 0: volume_tex is a plain volume; 1 intrablock; 2, 3, 4 interblock with the
// minimum-distance, boundary-split, maximum-distance edge weight
// (BlockInterpolation::shader_id); 5 an atlas with replicated samples
// (lumivox_multires::Atlas::replicated); fixed per pipeline.
override MULTIRES: u32 = 0u;

@group(0) @binding(10) var block_index: texture_3d<u32>;

const BLOCK_EDGE: f32 = 16.0;
const EMPTY_LEVEL: u32 = 7u;

// The index texel of block b (inside the grid).
fn block_entry(b: vec3<i32>) -> vec4<u32> {
    return textureLoad(block_index, b, 0);
}

fn clamp_block(b: vec3<i32>) -> vec3<i32> {
    return clamp(b, vec3<i32>(0), vec3<i32>(textureDimensions(block_index)) - 1);
}

// Samples per axis: 16 / 2^l, one for an empty block.
fn samples_per_axis(entry: vec4<u32>) -> f32 {
    return select(BLOCK_EDGE / f32(1u << entry.w), 1.0, entry.w == EMPTY_LEVEL);
}

// An empty block's sample: its mean in the value atlas's r; ∇ = 0.
const VALUE_MEAN: vec4<f32> = vec4<f32>(1.0, 0.0, 0.0, 0.0);
const GRADIENT_MEAN: vec4<f32> = vec4<f32>(0.0);

// Block b's sample of atlas at voxel position v, clamped to its sample boundary.
fn block_sample(atlas: texture_3d<f32>, b: vec3<i32>, entry: vec4<u32>, v: vec3<f32>, mean_channel: vec4<f32>) -> vec4<f32> {
    if entry.w == EMPTY_LEVEL {
        return mean_channel * (f32(entry.x) / 65535.0);
    }
    let e = samples_per_axis(entry);
    let delta = 0.5 / e;
    let local = clamp((v - vec3<f32>(b) * BLOCK_EDGE) / BLOCK_EDGE, vec3<f32>(delta), vec3<f32>(1.0 - delta));
    let texel = vec3<f32>(entry.xyz) + local * e;
    return textureSampleLevel(atlas, linear_clamp, texel / vec3<f32>(textureDimensions(atlas)), 0.0);
}

// Weight of the upper block j of an edge at signed distance rho (voxels) from the
// face it shares with the lower block i, their insets delta_i, delta_j in voxels.
fn edge_weight(rho: f32, delta_i: f32, delta_j: f32) -> f32 {
    if MULTIRES == 2u {
        let d = min(delta_i, delta_j);
        return saturate((rho + d) / (2.0 * d));
    }
    if MULTIRES == 3u {
        return select(0.5 + 0.5 * saturate(rho / delta_j), 0.5 * saturate((rho + delta_i) / delta_i), rho < 0.0);
    }
    return saturate((rho + delta_i) / (delta_i + delta_j));
}

// Block k ∈ 0..8 of the eight around block corner c (bit a of k: the upper block
// along axis a), clamped to the grid.
fn corner_block(c: vec3<i32>, k: u32) -> vec3<i32> {
    return clamp_block(c - 1 + vec3<i32>(vec3<u32>(k & 1u, (k >> 1u) & 1u, k >> 2u)));
}

// A block's inset δ in voxels: half its sample spacing.
fn block_inset(b: vec3<i32>) -> f32 {
    return 0.5 * BLOCK_EDGE / samples_per_axis(block_entry(b));
}

// Sample replication (the comparison for interblock interpolation): block b's
// slot holds its e³ samples and a layer of its neighbours' on each side, (e + 2)³
// texels from entry.xyz, so one trilinear fetch inside the slot crosses its faces.
// Block-local position q ∈ [0, 1] is texel 1 + q·e of the slot.
// (Values only: a replicated atlas is lit with gradients taken on the fly.)
fn replicated_texel(v: vec3<f32>) -> f32 {
    let b = clamp_block(vec3<i32>(floor(v / BLOCK_EDGE)));
    let entry = block_entry(b);
    if entry.w == EMPTY_LEVEL {
        return f32(entry.x) / 65535.0;
    }
    let local = clamp((v - vec3<f32>(b) * BLOCK_EDGE) / BLOCK_EDGE, vec3<f32>(0.0), vec3<f32>(1.0));
    let texel = vec3<f32>(entry.xyz) + 1.0 + local * samples_per_axis(entry);
    return textureSampleLevel(volume_tex, linear_clamp, texel / vec3<f32>(textureDimensions(volume_tex)), 0.0).r;
}

// The raw atlas value at volume texture position p.
fn multires_texel(p: vec3<f32>) -> f32 {
    if MULTIRES == 5u {
        return replicated_texel(clamp(p, vec3<f32>(0.0), vec3<f32>(1.0)) * u.volume_dims);
    }
    return multires_fetch(volume_tex, p, VALUE_MEAN).r;
}

// atlas (volume_tex or the gradient atlas) sampled at volume texture position p,
// intrablock or with interblock interpolation.
fn multires_fetch(atlas: texture_3d<f32>, p: vec3<f32>, mean_channel: vec4<f32>) -> vec4<f32> {
    let v = clamp(p, vec3<f32>(0.0), vec3<f32>(1.0)) * u.volume_dims;
    if MULTIRES == 1u {
        let b = clamp_block(vec3<i32>(floor(v / BLOCK_EDGE)));
        return block_sample(atlas, b, block_entry(b), v, mean_channel);
    }
    // The nearest block corner c, between blocks c − 1 and c on each axis, and p's
    // signed distance from it in voxels.
    let c = vec3<i32>(round(v / BLOCK_EDGE));
    let rho = v - vec3<f32>(c) * BLOCK_EDGE;
    // The eight insets: blocks 0..3 in lower, 4..7 in upper.
    let lower = vec4<f32>(
        block_inset(corner_block(c, 0u)),
        block_inset(corner_block(c, 1u)),
        block_inset(corner_block(c, 2u)),
        block_inset(corner_block(c, 3u)),
    );
    let upper = vec4<f32>(
        block_inset(corner_block(c, 4u)),
        block_inset(corner_block(c, 5u)),
        block_inset(corner_block(c, 6u)),
        block_inset(corner_block(c, 7u)),
    );
    var sum = vec4<f32>(0.0);
    var weights = 0.0;
    // 8, as a count the shader compiler cannot see (the index has one mip level):
    // unrolled, the eight fetches of every call multiply the kernel's code, and a
    // lit kernel calls this seven times per sample (value and gradient).
    let corners = 8u * textureNumLevels(block_index);
    for (var k = 0u; k < corners; k++) {
        var w = 1.0;
        for (var a = 0u; a < 3u; a++) {
            let bit = 1u << a;
            let i = k & ~bit;
            let j = k | bit;
            let delta_i = select(lower[i & 3u], upper[i & 3u], i >= 4u);
            let delta_j = select(lower[j & 3u], upper[j & 3u], j >= 4u);
            let e = edge_weight(rho[a], delta_i, delta_j);
            w *= select(1.0 - e, e, (k & bit) != 0u);
        }
        if w > 0.0 {
            let b = corner_block(c, k);
            sum += w * block_sample(atlas, b, block_entry(b), v, mean_channel);
        }
        weights += w;
    }
    return sum / max(weights, 1e-6);
}

// The level of the block holding p (4 for an empty one): what adaptive sampling
// scales the step by.
fn block_level(p: vec3<f32>) -> u32 {
    let v = clamp(p, vec3<f32>(0.0), vec3<f32>(1.0)) * u.volume_dims;
    let level = block_entry(clamp_block(vec3<i32>(floor(v / BLOCK_EDGE)))).w;
    return select(level, 4u, level == EMPTY_LEVEL);
}
