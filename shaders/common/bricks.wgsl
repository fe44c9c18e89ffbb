// Empty-space skipping over the brick occupancy grid (tutorial, "Empty Space
// Skipping"; the brick grid is described in lumivox_scene::bricks).
//
// A ray's samples are grouped into runs: the consecutive steps whose samples lie in
// one brick. The run starting at step i ends at the first step whose sample lies at
// or beyond the brick's exit t_exit along the ray,
//     t_start + (k + offset) · dt ≥ t_exit   ⇔   k = ⌈(t_exit − t_start) / dt − offset⌉,
// which is one step of a 3D DDA through the grid. An empty brick at distance d from
// the nearest occupied one (brick_distance.wgsl) sits in the middle of an empty cube
// of (2d − 1)³ bricks, so its run leaps to the exit of that cube. Empty runs are
// jumped over whole; the samples that are taken sit exactly where they would
// without skipping.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"

struct BrickRun {
    end: u32,       // first step after the run
    occupied: bool,
}

fn brick_run(m: RayMarch, i: u32) -> BrickRun {
    var run: BrickRun;
    run.end = m.full_steps;
    run.occupied = true;
    if u.skip == 0u {
        return run;
    }
    // Bricks per unit of texture space along each axis.
    let cells = u.volume_dims / f32(u.brick_size);
    let g = step_position(m, i) * cells;
    let cell = min(vec3<u32>(max(floor(g), vec3<f32>(0.0))), u.brick_grid - 1u);
    let d = brick_distance[cell.x + u.brick_grid.x * (cell.y + u.brick_grid.y * cell.z)];
    run.occupied = d == 0u;
    // The empty cube around the cell: [cell − (d − 1), cell + d) in bricks.
    let reach = f32(max(d, 1u) - 1u);
    let lo = max(vec3<f32>(cell) - reach, vec3<f32>(0.0)) / cells;
    let hi = min((vec3<f32>(cell) + 1.0 + reach) / cells, vec3<f32>(1.0));
    let t_exit = intersect_box(m.origin, m.dir, lo, hi).y;
    let k = ceil((t_exit - m.t_start) / m.dt - m.offset);
    run.end = clamp(u32(clamp(k, 0.0, MAX_STEPS)), i + 1u, m.full_steps);
    return run;
}
