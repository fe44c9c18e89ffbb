// Empty-space skipping over the brick occupancy grid (tutorial, "Empty Space
// Skipping"; the brick grid is described in lumivox_scene::bricks).
//
// A ray's samples are grouped into runs: the consecutive steps whose samples lie in
// one brick. The run starting at step i ends at the first step whose sample lies at
// or beyond the brick's exit t_exit along the ray,
//     t_start + (k + offset) · dt ≥ t_exit   ⇔   k = ⌈(t_exit − t_start) / dt − offset⌉,
// which is one step of a 3D DDA through the grid. An empty brick at distance d from
// the nearest occupied one (brick_distance.wgsl) sits in the middle of an empty cube
// of (2d − 1)³ bricks, so its run leaps to the exit of that cube. DVR samples whole
// segments of runs (next_segment), stepping over the longest empty stretch inside
// each (its hole), as do shadow rays; the iso modes walk the same segments, hole
// included, since they compare consecutive samples. Either way the samples taken
// sit exactly where they would without skipping.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"

// Empty bricks this close (in bricks) to an occupied one do not end a segment.
const MERGED_GAP: u32 = 2u;

struct BrickRun {
    end: u32,         // first step after the run
    occupied: bool,
    narrow_gap: bool, // empty, within MERGED_GAP bricks of an occupied one
}

fn brick_run(m: RayMarch, i: u32) -> BrickRun {
    var run: BrickRun;
    run.end = m.full_steps;
    run.occupied = true;
    run.narrow_gap = false;
    if u.skip == 0u {
        return run;
    }
    // In grid units (one brick = 1) the ray is g(t) = g0 + t · gd.
    let cells = u.volume_dims / f32(u.brick_size);
    let g0 = m.origin * cells;
    let gd = m.dir * cells;
    let g = g0 + gd * step_t(m, i);
    let cell = min(vec3<u32>(max(floor(g), vec3<f32>(0.0))), u.brick_grid - 1u);
    let d = textureLoad(brick_distance, vec3<i32>(cell), 0).r;
    run.occupied = d == 0u;
    run.narrow_gap = d <= MERGED_GAP;
    // The far side of the empty cube around the cell, [cell − (d − 1), cell + d):
    // per axis the face the ray is heading for, t = (face − g0) / gd; the exit is the
    // nearest of the three. (Zero components are nudged to ±huge.)
    let reach = f32(max(d, 1u) - 1u);
    let lo = max(vec3<f32>(cell) - reach, vec3<f32>(0.0));
    let hi = min(vec3<f32>(cell) + 1.0 + reach, cells);
    let safe = select(gd, vec3<f32>(1e-20), abs(gd) < vec3<f32>(1e-20));
    let face = select(lo, hi, safe > vec3<f32>(0.0));
    let t_face = (face - g0) / safe;
    let t_exit = min(min(t_face.x, t_face.y), t_face.z);
    let k = ceil((t_exit - m.t_start) / m.dt - m.offset);
    run.end = clamp(u32(clamp(k, 0.0, MAX_STEPS)), i + 1u, m.full_steps);
    return run;
}

// A segment of steps worth sampling, [start, end), and the longest run of empty
// steps inside it, [hole_start, hole_end) (empty when hole_start = hole_end): the
// narrow gaps keep one segment across empty bricks near occupied ones, but a ray
// that runs alongside occupied bricks can cross many of them before it meets one.
struct Segment {
    start: u32,
    end: u32,
    hole_start: u32,
    hole_end: u32,
}

// The next segment from step `first_step`: it starts at the next occupied run and
// goes on through occupied runs and narrow gaps (empty bricks within MERGED_GAP of
// an occupied one), ending after its last occupied run, before the first wider
// gap. Its empty steps contribute nothing, but one plain sample loop per segment
// costs far less in lockstep than one loop per brick (measured: with every brick
// occupied, a loop per brick was 1.7× slower than no skipping), and a sample loop
// that steps over the segment's hole (past_hole) costs one select per step where a
// loop per gap would make the lanes wait for each other at every gap.
// start = end = full_steps when nothing is left.
fn next_segment(m: RayMarch, first_step: u32) -> Segment {
    var i = first_step;
    var start = m.full_steps;
    while i < m.full_steps {
        let run = brick_run(m, i);
        if run.occupied {
            start = i;
            break;
        }
        i = run.end;
    }
    var segment = Segment(start, start, start, start);
    while i < m.full_steps {
        let run = brick_run(m, i);
        if !run.occupied && !run.narrow_gap {
            break;
        }
        // An occupied run closes the gap since the last one, [end, i).
        let longer = run.occupied && i - segment.end > segment.hole_end - segment.hole_start;
        segment.hole_start = select(segment.hole_start, segment.end, longer);
        segment.hole_end = select(segment.hole_end, i, longer);
        segment.end = select(segment.end, run.end, run.occupied);
        i = run.end;
    }
    return segment;
}

// The step to sample at step i of a segment: i, or the hole's end where i is in it.
fn past_hole(segment: Segment, i: u32) -> u32 {
    return select(i, segment.hole_end, i >= segment.hole_start && i < segment.hole_end);
}
