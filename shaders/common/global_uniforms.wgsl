// The global-light kernels' uniform block (global_light_*.wgsl, bind group 2,
// binding 4). Keep in sync with `GlobalUniforms` in
// crates/lumivox-scene/src/global_light_data.rs (a test compares every member offset).

struct GlobalUniforms {
    // ω_j in scene space (w unused).
    directions: array<vec4<f32>, 64>,
    // The segment and in-scattering maps' voxels.
    map_dims: vec3<u32>,
    // In-scattering directions already in the map, and those this dispatch adds.
    first: u32,
    svr_dims: vec3<u32>,
    count: u32,
    // M.
    samples: u32,
    // L and R_Ω, scene units.
    segment_scene: f32,
    radius_scene: f32,
    // g of the Henyey–Greenstein phase function.
    anisotropy: f32,
    // The step (voxels) the TF table's opacities are for.
    table_step_voxels: f32,
    // Volume voxels per SVR voxel.
    svr_downsample: f32,
    _pad1: u32,
    _pad2: u32,
}
