// Single-pass compute ray casting, one thread per pixel.
//
// Emission–absorption DVR composites front to back in f32 (tutorial, "Single-Pass
// Ray-Casting"):
//     C ← C + (1 − A) · a_i · c_i,   A ← A + (1 − A) · a_i
// with a_i from a table already corrected for the step length, and stops early once
// A ≥ ert_threshold ("Early ray termination"); it jumps over bricks the TF leaves
// empty (common/bricks.wgsl). The projection modes reduce the
// scalar along the ray (max, min, length-weighted mean) and classify the result.
// Finally the background shows through: out = C + (1 − A) · background.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"
#import "common/bricks.wgsl"

// 0 DVR, 1 MIP, 2 MinIP, 3 average (RenderMode::shader_id); fixed per pipeline.
override RENDER_MODE: u32 = 0u;

fn composite(acc: vec4<f32>, color: vec3<f32>, alpha: f32) -> vec4<f32> {
    return acc + (1.0 - acc.a) * vec4<f32>(color * alpha, alpha);
}

fn march_dvr(m: RayMarch) -> vec4<f32> {
    var acc = vec4<f32>(0.0);
    // Early ray termination is part of the loop conditions: the loops already end
    // per lane, and a separate exit path per sample would cost more. An empty run
    // starts at its own end, so it is skipped without a branch.
    var i = 0u;
    while i < m.full_steps && acc.a < u.ert_threshold {
        let run = brick_run(m, i);
        i = select(run.end, i, run.occupied);
        for (; i < run.end && acc.a < u.ert_threshold; i++) {
            let src = classify(normalised_scalar(step_position(m, i)));
            acc = composite(acc, src.rgb, src.a);
        }
    }
    if m.last_fraction > 0.0 && acc.a < u.ert_threshold {
        let src = classify(normalised_scalar(last_step_position(m)));
        // a' = 1 − (1 − a_Δ)^f for a step of f·Δ voxels.
        let alpha = 1.0 - pow(max(1.0 - src.a, 0.0), m.last_fraction);
        acc = composite(acc, src.rgb, alpha);
    }
    return acc;
}

// The reduced scalar along the ray, or a negative value when the ray missed.
fn march_projection(m: RayMarch) -> f32 {
    var best = select(-1.0, 2.0, RENDER_MODE == 2u);
    var sum = 0.0;
    for (var i = 0u; i < m.full_steps; i++) {
        let s = normalised_scalar(step_position(m, i));
        best = select(min(best, s), max(best, s), RENDER_MODE == 1u);
        sum += s;
    }
    var weight = f32(m.full_steps);
    if m.last_fraction > 0.0 {
        let s = normalised_scalar(last_step_position(m));
        best = select(min(best, s), max(best, s), RENDER_MODE == 1u);
        sum += s * m.last_fraction;
        weight += m.last_fraction;
    }
    if weight <= 0.0 {
        return -1.0;
    }
    return select(best, sum / weight, RENDER_MODE == 3u);
}

@compute @workgroup_size(8, 8, 1)
fn raycast_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= u.image_size) {
        return;
    }
    let m = setup_march(gid.xy);
    var acc = vec4<f32>(0.0);
    if RENDER_MODE == 0u {
        acc = march_dvr(m);
    } else {
        let s = march_projection(m);
        if s >= 0.0 {
            let c = classify(s);
            acc = vec4<f32>(c.rgb * c.a, c.a);
        }
    }
    let out = acc + (1.0 - acc.a) * u.background;
    textureStore(output_linear, gid.xy, out);
}
