// Deterministic per-pixel pseudo-random numbers (PCG hash, O'Neill 2014;
// Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 2020).

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// A number in [0, 1) for this pixel and frame.
fn pixel_random(pixel: vec2<u32>, frame: u32) -> f32 {
    let h = pcg_hash(pixel.x + pcg_hash(pixel.y + pcg_hash(frame)));
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

// Each pixel and frame draws its own sequence: state ← pcg(state).
fn rng_seed(pixel: vec2<u32>, frame: u32) -> u32 {
    return pcg_hash(pixel.x + pcg_hash(pixel.y + pcg_hash(frame ^ 0x9e3779b9u)));
}

fn next_random(state: ptr<function, u32>) -> f32 {
    *state = pcg_hash(*state);
    return f32(*state >> 8u) * (1.0 / 16777216.0);
}
