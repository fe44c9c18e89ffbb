// The LAO kernel's uniform block (lao_map.wgsl, bind group 2, binding 2).
// Keep in sync with `LaoUniforms` in crates/lumivox-scene/src/occlusion_data.rs
// (a test compares every member offset).

const MAX_LAO_DIRECTIONS: u32 = 64u;
const EMISSION_TABLE_LEN: u32 = 256u;

struct LaoUniforms {
    // ω_k in scene space (w unused).
    directions: array<vec4<f32>, 64>,
    // The TF's emission strengths e(v), v = i / (N − 1), four per element.
    emission: array<vec4<f32>, 64>,
    map_dims: vec3<u32>,
    // Directions already in the map, and those this dispatch adds.
    first: u32,
    count: u32,
    // M.
    samples: u32,
    // 1: light enters at the sphere's boundary only.
    boundary: u32,
    // R_Ω and a, scene units.
    radius_scene: f32,
    start_scene: f32,
    // The step (voxels) the TF table's opacities are for.
    table_step_voxels: f32,
    _pad1: u32,
    _pad2: u32,
}
