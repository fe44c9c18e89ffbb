// The uniform block of the brick kernels (brick_minmax.wgsl, brick_classify.wgsl).
// Keep in sync with `BrickUniforms` in crates/lumivox-scene/src/gpu_data.rs.

struct BrickUniforms {
    volume_dims: vec3<u32>,
    brick_size: u32,
    brick_grid: vec3<u32>,
    // 0: by TF opacity; 1: by isovalues; 2: every brick occupied; 3: opacity or isovalues.
    classify_by: u32,
    value_scale: f32,
    value_offset: f32,
    iso_count: u32,
    _pad0: u32,
    // Normalised isovalues, four per vector.
    iso_values: array<vec4<f32>, 2>,
}
