// The path tracer's building blocks (lumivox_scene::path_tracing; PBRT, "Volume
// Scattering"): random numbers, the TF's medium, delta and ratio tracking through
// the brick grid's majorants, the Henyey–Greenstein phase function, and sampling
// of the environment.
// Twin: lumivox_reference::path_tracing.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/path_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"
#import "common/hash.wgsl"

const PT_PI: f32 = 3.14159265359;
const PT_TAU: f32 = 6.28318530718;
// Far more tracking steps than any ray through a 4096³ volume needs.
const MAX_TRACKING_STEPS: u32 = 65536u;
// Below this transmittance ratio tracking plays Russian roulette.
const ROULETTE_TRANSMITTANCE: f32 = 0.05;

// σ_t per voxel of a table opacity α.
fn extinction_of(alpha: f32) -> f32 {
    return -log(max(1.0 - alpha, 1e-6)) * pt.sigma_per_depth;
}

// The medium at texture position p: albedo (rgb, the TF colour) and σ_t (a);
// nothing outside the crop box and the clip planes.
fn medium_at(p: vec3<f32>) -> vec4<f32> {
    let src = classify(normalised_scalar(p));
    let sigma = select(0.0, extinction_of(src.a), kept(p));
    return vec4<f32>(clamp(src.rgb, vec3<f32>(0.0), vec3<f32>(1.0)), sigma);
}

struct MajorantCell {
    // σ̄ of the brick, per voxel.
    majorant: f32,
    // Where the ray leaves the brick (or the segment ends).
    t_exit: f32,
}

// The brick the ray o + t d is in just after t (one step of a 3D DDA through the
// grid; the nudge of 10⁻⁴ brick keeps it moving at faces), its majorant and exit.
fn majorant_cell(o: vec3<f32>, d: vec3<f32>, t: f32, t_end: f32) -> MajorantCell {
    let cells = u.volume_dims / f32(u.brick_size);
    let g0 = o * cells;
    let gd = d * cells;
    let nudge = 1e-4 / max(length(gd), 1e-20);
    let g = g0 + gd * (t + nudge);
    let cell = min(vec3<u32>(max(floor(g), vec3<f32>(0.0))), u.brick_grid - 1u);
    let safe = select(gd, vec3<f32>(1e-20), abs(gd) < vec3<f32>(1e-20));
    let face = select(vec3<f32>(cell), vec3<f32>(cell) + 1.0, safe > vec3<f32>(0.0));
    let t_face = (face - g0) / safe;
    let t_exit = min(min(min(t_face.x, t_face.y), t_face.z), t_end);
    let alpha_max = textureLoad(brick_alpha_max, cell, 0).r;
    return MajorantCell(extinction_of(alpha_max), max(t_exit, t + nudge));
}

struct TrackingStep {
    t: f32,
    // σ̄ of the brick the step was in.
    majorant: f32,
    // true: t is a tentative collision; false: the exit of a brick (or the end).
    tentative: bool,
}

// One step of tracking from t on (t0, t1) of o + t d: the next tentative collision,
// exponential with the brick's rate σ̄ (per voxel; `voxels_per_t` converts), or the
// brick's exit when it lies beyond (memorylessness: the next step restarts there).
fn tracking_step(o: vec3<f32>, d: vec3<f32>, t: f32, t1: f32, voxels_per_t: f32, state: ptr<function, u32>) -> TrackingStep {
    let cell = majorant_cell(o, d, t, t1);
    if cell.majorant <= 0.0 {
        return TrackingStep(cell.t_exit, 0.0, false);
    }
    let t_c = t - log(1.0 - next_random(state)) / (cell.majorant * voxels_per_t);
    if t_c >= cell.t_exit {
        return TrackingStep(cell.t_exit, cell.majorant, false);
    }
    return TrackingStep(t_c, cell.majorant, true);
}

// Delta tracking (Woodcock): the first real collision on (t0, t1), or −1 when the
// ray leaves; a tentative collision is real with probability σ_t / σ̄.
fn sample_collision(o: vec3<f32>, d: vec3<f32>, t0: f32, t1: f32, voxels_per_t: f32, state: ptr<function, u32>) -> f32 {
    var t = t0;
    for (var k = 0u; k < MAX_TRACKING_STEPS && t < t1; k++) {
        let step = tracking_step(o, d, t, t1, voxels_per_t, state);
        t = step.t;
        if step.tentative && next_random(state) * step.majorant < medium_at(o + d * t).a {
            return t;
        }
    }
    return -1.0;
}

// Ratio tracking: T on (t0, t1) as the product of (1 − σ_t / σ̄) over tentative
// collisions; below ROULETTE_TRANSMITTANCE it goes on with probability ½ and
// weight 2, so dark rays end early without bias.
fn transmittance(o: vec3<f32>, d: vec3<f32>, t0: f32, t1: f32, voxels_per_t: f32, state: ptr<function, u32>) -> f32 {
    var t = t0;
    var tr = 1.0;
    for (var k = 0u; k < MAX_TRACKING_STEPS && t < t1 && tr > 0.0; k++) {
        let step = tracking_step(o, d, t, t1, voxels_per_t, state);
        t = step.t;
        if step.tentative {
            tr *= max(1.0 - medium_at(o + d * t).a / step.majorant, 0.0);
            if tr < ROULETTE_TRANSMITTANCE {
                tr = select(0.0, 2.0 * tr, next_random(state) < 0.5);
            }
        }
    }
    return tr;
}

// f(μ) = (1 − g²) / (1 + g² − 2gμ)^{3/2}: 4π times the density.
fn phase_hg(mu: f32) -> f32 {
    let g = pt.anisotropy;
    return (1.0 - g * g) / pow(max(1.0 + g * g - 2.0 * g * mu, 1e-6), 1.5);
}

fn phase_pdf(mu: f32) -> f32 {
    return phase_hg(mu) / (4.0 * PT_PI);
}

fn basis_tangent(n: vec3<f32>) -> vec3<f32> {
    let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.7);
    return normalize(cross(n, helper));
}

// A direction scattered from propagation direction d, density phase_pdf:
//     μ = (1 + g² − ((1 − g²) / (1 − g + 2gξ₁))²) / (2g),  φ = 2π ξ₂.
fn sample_phase(d: vec3<f32>, xi1: f32, xi2: f32) -> vec3<f32> {
    let g = pt.anisotropy;
    var mu = 1.0 - 2.0 * xi1;
    if abs(g) >= 1e-3 {
        let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi1);
        mu = (1.0 + g * g - s * s) / (2.0 * g);
    }
    mu = clamp(mu, -1.0, 1.0);
    let sin_theta = sqrt(max(1.0 - mu * mu, 0.0));
    let phi = PT_TAU * xi2;
    let t = basis_tangent(d);
    let b = cross(d, t);
    return sin_theta * cos(phi) * t + sin_theta * sin(phi) * b + mu * d;
}

// The first index i in [lo, hi) with env_cdf[i + 1] > x.
fn find_interval(lo: u32, hi: u32, x: f32) -> u32 {
    var first = lo;
    var count = hi - lo;
    while count > 0u {
        let step = count / 2u;
        let mid = first + step;
        if env_cdf[mid + 1u] <= x {
            first = mid + 1u;
            count -= step + 1u;
        } else {
            count = step;
        }
    }
    return min(first, hi - 1u);
}

fn env_cell_solid_angle(row: u32) -> f32 {
    let h = f32(pt.env_grid_h);
    return PT_TAU / f32(pt.env_grid_w) * (cos(PT_PI * f32(row) / h) - cos(PT_PI * f32(row + 1u) / h));
}

struct EnvSample {
    dir: vec3<f32>,
    pdf: f32,
}

// A direction by the environment's importance (lumivox_scene::environment_sampling).
fn sample_environment(xi: vec2<f32>) -> EnvSample {
    let gw = pt.env_grid_w;
    let gh = pt.env_grid_h;
    let r = find_interval(0u, gh, xi.x);
    let row_p = env_cdf[r + 1u] - env_cdf[r];
    let lo = gh + 1u + r * (gw + 1u);
    let c = find_interval(lo, lo + gw, xi.y) - lo;
    let cell_p = env_cdf[lo + c + 1u] - env_cdf[lo + c];
    let fx = clamp((xi.y - env_cdf[lo + c]) / max(cell_p, 1e-30), 0.0, 1.0);
    let fy = clamp((xi.x - env_cdf[r]) / max(row_p, 1e-30), 0.0, 1.0);
    let cos0 = cos(PT_PI * f32(r) / f32(gh));
    let cos1 = cos(PT_PI * f32(r + 1u) / f32(gh));
    let cos_theta = clamp(cos0 + (cos1 - cos0) * fy, -1.0, 1.0);
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    let phi = -PT_TAU * (f32(c) + fx) / f32(gw);
    let dir = vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
    return EnvSample(dir, row_p * cell_p / env_cell_solid_angle(r));
}

fn environment_pdf(d: vec3<f32>) -> f32 {
    let gw = pt.env_grid_w;
    let gh = pt.env_grid_h;
    var uu = -atan2(d.y, d.x) / PT_TAU;
    uu = uu - floor(uu);
    let v = acos(clamp(d.z, -1.0, 1.0)) / PT_PI;
    let c = min(u32(uu * f32(gw)), gw - 1u);
    let r = min(u32(v * f32(gh)), gh - 1u);
    let lo = gh + 1u + r * (gw + 1u);
    let p = (env_cdf[r + 1u] - env_cdf[r]) * (env_cdf[lo + c + 1u] - env_cdf[lo + c]);
    return p / env_cell_solid_angle(r);
}

// The power heuristic's weight of a strategy of density a against one of b.
fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    return a2 / max(a2 + b * b, 1e-30);
}
