// The uniform block of the brick kernels (brick_minmax.wgsl, brick_classify.wgsl,
// brick_distance.wgsl, brick_majorant.wgsl), bound at group 0, binding 0.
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

@group(0) @binding(0) var<uniform> brick_uniforms: BrickUniforms;
// Read once per invocation into `b` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl); arrays are read from the block.
var<private> b: BrickUniforms;

fn read_brick_uniforms() {
    b = brick_uniforms;
}
