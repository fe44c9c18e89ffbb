// Single-pass compute ray casting, one thread per pixel.
//
// Emission–absorption DVR composites front to back in f32 (tutorial, "Single-Pass
// Ray-Casting"):
//     C ← C + (1 − A) · a_i · c_i,   A ← A + (1 − A) · a_i
// with a_i from a table already corrected for the step length, and stops early once
// A ≥ ert_threshold ("Early ray termination"); it jumps over bricks the TF leaves
// empty (common/bricks.wgsl). The projection modes reduce the
// scalar along the ray (max, min, length-weighted mean) and classify the result.
// Finally what is behind shows through: out = C + (1 − A) · behind, with behind the
// host's geometry over the background where it drew any (rays end at its depth).
// With SHADING = 1 every composited sample and surface is lit by the frame's lights
// and shadowed by its shadow mode (common/illumination.wgsl); with AMBIENT = 1 local
// ambient occlusion lights the ambient term, or the whole sample without shading.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"
#import "common/bricks.wgsl"
#import "common/isosurface.wgsl"
#import "common/illumination.wgsl"

// 0 DVR, 1 MIP, 2 MinIP, 3 average, 4 iso, 5 hybrid, 6 iso first hit into the
// G-buffer only, for deferred shading (RenderSettings::raycast_kernel_id); fixed per
// pipeline.
override RENDER_MODE: u32 = 0u;
// Adaptive sampling of multiresolution volumes (DVR): in a block at level l a step
// spans min(2^l, ADAPTIVE_STEPS) base steps (1: off); fixed per pipeline.
override ADAPTIVE_STEPS: u32 = 1u;

fn composite(acc: vec4<f32>, color: vec3<f32>, alpha: f32) -> vec4<f32> {
    return acc + (1.0 - acc.a) * vec4<f32>(color * alpha, alpha);
}

// Adaptive sampling: the base steps one sample spans from step i, at p, in a block
// at level l: min(2^l, ADAPTIVE_STEPS), but never past the block's far face (the
// steps whose samples lie before the ray leaves it) nor the segment's end.
fn adaptive_steps(m: RayMarch, p: vec3<f32>, i: u32, segment_end: u32) -> u32 {
    let v = clamp(p, vec3<f32>(0.0), vec3<f32>(1.0)) * u.volume_dims;
    let b = clamp_block(vec3<i32>(floor(v / BLOCK_EDGE)));
    let lo = vec3<f32>(b) * BLOCK_EDGE / u.volume_dims;
    let hi = min(vec3<f32>(b + 1) * BLOCK_EDGE / u.volume_dims, vec3<f32>(1.0));
    let t_exit = intersect_box(m.origin, m.dir, lo, hi).y;
    let in_block = u32(max(floor((t_exit - step_t(m, i)) / m.dt), 0.0)) + 1u;
    return min(min(min(1u << block_level(p), ADAPTIVE_STEPS), segment_end - i), in_block);
}

fn march_dvr(m: RayMarch) -> vec4<f32> {
    var acc = vec4<f32>(0.0);
    let view = view_of(m.view_dir);
    var i = 0u;
    while i < m.full_steps && acc.a < u.ert_threshold {
        let segment = next_segment(m, i);
        i = segment.start;
        while i < segment.end && acc.a < u.ert_threshold {
            i = past_hole(segment, i);
            var p = step_position(m, i);
            // k base steps at once where the block is coarse, sampled at their
            // middle, with the opacity of a k-times longer step: 1 − (1 − a)^k.
            var k = 1u;
            if ADAPTIVE_STEPS > 1u {
                k = adaptive_steps(m, p, i, segment.end);
                p = position_at(m, step_t(m, i) + 0.5 * f32(k - 1u) * m.dt);
            }
            let smp = fetch_sample(p);
            let src = classify(smp.s);
            let alpha = select(src.a, 1.0 - pow(max(1.0 - src.a, 0.0), f32(k)), k > 1u && src.a < 1.0);
            acc = composite(acc, sample_color(p, smp, src, m, view), alpha);
            i += k;
        }
        i = max(i, segment.end);
    }
    if m.last_fraction > 0.0 && acc.a < u.ert_threshold {
        let p = last_step_position(m);
        let smp = fetch_sample(p);
        let src = classify(smp.s);
        // a' = 1 − (1 − a_Δ)^f for a step of f·Δ voxels.
        let alpha = 1.0 - pow(max(1.0 - src.a, 0.0), m.last_fraction);
        acc = composite(acc, sample_color(p, smp, src, m, view), alpha);
    }
    return acc;
}

// What a surface march carries from one sample to the next.
struct SurfaceMarch {
    acc: vec4<f32>,
    prev_t: f32,
    prev_s: f32,
    // The step the previous sample belongs to; NO_STEP when there is none.
    prev_step: u32,
    // The first surface crossed: texture-space position and t (t < 0: none yet).
    first_hit: vec4<f32>,
}

const NO_STEP: u32 = 0xffffffffu;

// Whether some surface lies between the previous sample and s.
fn crosses_a_surface(state: SurfaceMarch, s: f32) -> bool {
    var crossed = false;
    for (var k = 0u; k < u.iso_count; k++) {
        let v = isovalue(k);
        crossed = crossed || ((state.prev_s < v) != (s < v));
    }
    return crossed && state.prev_step != NO_STEP;
}

// The surfaces crossed between the previous sample and (t, s), refined and shaded,
// composited in isovalue order.
fn composite_surfaces(m: RayMarch, view: View, state: SurfaceMarch, t: f32, s: f32) -> SurfaceMarch {
    var next = state;
    for (var k = 0u; k < u.iso_count; k++) {
        let v = isovalue(k);
        if (state.prev_s < v) != (s < v) {
            let t_hit = refine_crossing(m, v, state.prev_t, state.prev_s - v, t, s - v);
            let p = position_at(m, t_hit);
            if next.first_hit.w < 0.0 {
                next.first_hit = vec4<f32>(p, t_hit);
            }
            if RENDER_MODE == 6u {
                // G-buffer only: the first hit ends the ray; shade_deferred.wgsl shades it.
                next.acc = vec4<f32>(0.0, 0.0, 0.0, 1.0);
                return next;
            }
            let surface = raycast_uniforms.iso_colors[k];
            var lit: vec3<f32>;
            if SHADING == 1u {
                lit = illuminate(p, voxel_gradient(p), surface.rgb, view, m.rotation, true);
            } else {
                lit = shade_surface(surface.rgb, scene_gradient(p), m.view_dir);
            }
            next.acc = composite(next.acc, lit, surface.a);
        }
    }
    return next;
}

// The sample (t, s) of step `step` after its surfaces: for hybrid, once a surface
// has been hit, the DVR sample (lit when SHADING = 1), its opacity corrected for a
// step of `fraction` · Δ; then it becomes the previous sample.
fn volume_sample(m: RayMarch, view: View, state: SurfaceMarch, step: u32, t: f32, s: f32, fraction: f32) -> SurfaceMarch {
    var next = state;
    if RENDER_MODE == 5u {
        let src = classify(s);
        let corrected = select(1.0 - pow(max(1.0 - src.a, 0.0), fraction), src.a, fraction == 1.0);
        let alpha = select(0.0, corrected, state.first_hit.w >= 0.0);
        var rgb = src.rgb;
        if alpha > 0.0 {
            let p = position_at(m, t);
            if SHADING == 1u {
                rgb = illuminate(p, voxel_gradient(p), src.rgb, view, m.rotation, false);
            } else {
                rgb = ambient_light(p, false) * src.rgb;
            }
        }
        next.acc = composite(next.acc, rgb, alpha);
    }
    next.prev_t = t;
    next.prev_s = s;
    next.prev_step = step;
    return next;
}

fn resample_previous(m: RayMarch, state: SurfaceMarch, step: u32) -> SurfaceMarch {
    var next = state;
    next.prev_t = step_t(m, step);
    next.prev_s = normalised_scalar(position_at(m, next.prev_t));
    next.prev_step = step;
    return next;
}

// Iso (4) and hybrid (5): surfaces in front to back order, composited with their
// opacity, and for hybrid the DVR behind the first surface ("virtual
// colonoscopy": the surface is the DVR's starting position, which then starts with
// the transmittance 1 − iso opacity). Skipped bricks are those with no isovalue (and,
// hybrid, no opacity) in their ranges; the sample before a segment that follows a
// skip is taken again, so no crossing at its border is missed.
//
// The inner loops only look for the next crossing and leave at it; refinement and
// shading run after them, once per crossing. (Inside the sample loop they would cost
// every sample: lanes run in lockstep, and a branch costs its body whether taken or
// not.)
fn march_surfaces(m: RayMarch) -> SurfaceMarch {
    var state = SurfaceMarch(vec4<f32>(0.0), 0.0, 0.0, NO_STEP, vec4<f32>(0.0, 0.0, 0.0, -1.0));
    let view = view_of(m.view_dir);
    var i = 0u;
    while i < m.full_steps && state.acc.a < u.ert_threshold {
        var crossed = false;
        var s = 0.0;
        var t = 0.0;
        while i < m.full_steps && !crossed && state.acc.a < u.ert_threshold {
            // Surfaces take every step of a segment, its hole too: a crossing is
            // found between consecutive samples.
            let segment = next_segment(m, i);
            i = segment.start;
            if i < segment.end && i > 0u && state.prev_step != i - 1u {
                state = resample_previous(m, state, i - 1u);
            }
            for (; i < segment.end && state.acc.a < u.ert_threshold; i++) {
                // Adaptive sampling: the bricks sampled here are those holding a
                // surface, and in them the way from the previous sample to step i's
                // is cut into iso_substeps parts, so that features thinner than a
                // step are not jumped over (1 for hybrid, whose DVR keeps its steps).
                let t_i = step_t(m, i);
                let t_prev = state.prev_t;
                let parts = select(1u, u.iso_substeps, state.prev_step != NO_STEP);
                for (var j = 1u; j <= parts; j++) {
                    t = select(t_prev + (t_i - t_prev) * f32(j) / f32(parts), t_i, j == parts);
                    s = normalised_scalar(position_at(m, t));
                    crossed = crosses_a_surface(state, s);
                    if crossed {
                        break;
                    }
                    state = volume_sample(m, view, state, i, t, s, 1.0);
                }
                if crossed {
                    break;
                }
            }
            i = select(max(i, segment.end), i, crossed);
        }
        if crossed {
            state = composite_surfaces(m, view, state, t, s);
            state = volume_sample(m, view, state, i, t, s, 1.0);
            i++;
        }
    }
    if m.last_fraction > 0.0 && state.acc.a < u.ert_threshold {
        if m.full_steps > 0u && state.prev_step != m.full_steps - 1u {
            state = resample_previous(m, state, m.full_steps - 1u);
        }
        let t = last_step_t(m);
        let s_last = normalised_scalar(position_at(m, t));
        if state.prev_step != NO_STEP {
            state = composite_surfaces(m, view, state, t, s_last);
        }
        state = volume_sample(m, view, state, m.full_steps, t, s_last, m.last_fraction);
    }
    return state;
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
fn raycast_main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    let pixel = tile_pixel(group, groups, local);
    if any(pixel >= u.image_size) {
        return;
    }
    let m = setup_march(pixel);
    var acc = vec4<f32>(0.0);
    var hit = vec4<f32>(0.0, 0.0, 0.0, -1.0);
    if RENDER_MODE == 0u {
        acc = march_dvr(m);
    } else if RENDER_MODE >= 4u {
        // (6: the colour written here is replaced by shade_deferred.wgsl.)
        let surfaces = march_surfaces(m);
        acc = surfaces.acc;
        hit = surfaces.first_hit;
    } else {
        let s = march_projection(m);
        if s >= 0.0 {
            let c = classify(s);
            acc = vec4<f32>(c.rgb * c.a, c.a);
        }
    }
    let out = acc + (1.0 - acc.a) * behind_volume(pixel);
    textureStore(output_linear, pixel, out);
    // Only the modes with surfaces store hits (RenderTarget::read_surface reads
    // t = −1 after the others).
    if RENDER_MODE >= 4u {
        textureStore(surface_hits, pixel, hit);
    }
}
