// Bind group 2 of the path tracer (see lumivox-render's path-tracing pass).
// Keep `PathUniforms` in sync with crates/lumivox-scene/src/path_data.rs (a test
// compares every member offset).

struct PathUniforms {
    // g of the Henyey–Greenstein phase function.
    anisotropy: f32,
    max_bounces: u32,
    roulette_bounces: u32,
    // 1: the environment lights the medium.
    environment: u32,
    env_intensity: f32,
    // The environment's importance grid.
    env_grid_w: u32,
    env_grid_h: u32,
    // 1 / Δ: σ_t = −ln(1 − α) / Δ per voxel.
    sigma_per_depth: f32,
}

@group(2) @binding(0) var<uniform> path_uniforms: PathUniforms;
// Read once per invocation into `pt` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl).
var<private> pt: PathUniforms;

fn read_path_uniforms() {
    pt = path_uniforms;
}

// Per brick: the largest table opacity any sample in it can have (brick_majorant.wgsl),
// a grid texture: the tracker reads it at every brick it enters, and lavapipe
// fetches a texel for all lanes at once where it loads a storage buffer lane by lane.
@group(2) @binding(1) var brick_alpha_max: texture_3d<f32>;
// The environment's sampling CDFs: env_grid_h + 1 row values, then env_grid_w + 1
// values per row (EnvironmentImportance::gpu_words).
@group(2) @binding(2) var<storage, read> env_cdf: array<f32>;
