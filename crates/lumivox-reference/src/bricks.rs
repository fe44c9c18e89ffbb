//! Twins of `shaders/brick_minmax.wgsl` and `shaders/brick_classify.wgsl`.

use lumivox_scene::RenderMode;
use lumivox_scene::TF_TABLE_LEN;
use lumivox_scene::bricks::{BrickLayout, MAX_BRICK_DISTANCE, opacity_prefix};
use lumivox_scene::gpu_data::{BrickUniforms, RaycastUniforms};
use lumivox_scene::texels::Texels;

/// `brick_minmax_main` for every brick: the (min, max) texel over its apron range.
pub fn brick_minmax(texels: &Texels<'_>, layout: &BrickLayout) -> Vec<[f32; 2]> {
    let [nx, ny, _] = texels.dims.map(|d| d as usize);
    let mut out = vec![[0.0; 2]; layout.count()];
    for bz in 0..layout.grid[2] {
        for by in 0..layout.grid[1] {
            for bx in 0..layout.grid[0] {
                let [[x0, x1], [y0, y1], [z0, z1]] = layout.apron_range([bx, by, bz]);
                let mut range = [f32::MAX, f32::MIN];
                for z in z0..=z1 {
                    for y in y0..=y1 {
                        for x in x0..=x1 {
                            let v = texels.texel(x as usize + nx * (y as usize + ny * z as usize));
                            range = [range[0].min(v), range[1].max(v)];
                        }
                    }
                }
                out[layout.index([bx, by, bz])] = range;
            }
        }
    }
    out
}

fn occupied_by_tf(prefix: &[u32], s_lo: f32, s_hi: f32) -> bool {
    let n = TF_TABLE_LEN as u32;
    let scale = (n - 1) as f32;
    let first = ((s_lo * scale) as u32).max(1) - 1;
    let last = ((s_hi * scale) as u32 + 2).min(n - 1);
    prefix[last as usize + 1] - prefix[first as usize] > 0
}

fn occupied_by_iso(b: &BrickUniforms, s_lo: f32, s_hi: f32) -> bool {
    (0..b.iso_count as usize).any(|k| {
        let v = b.iso_values[k / 4][k % 4];
        v >= s_lo && v <= s_hi
    })
}

/// `brick_classify_main` for every brick.
pub fn brick_classify(b: &BrickUniforms, minmax: &[[f32; 2]], prefix: &[u32]) -> Vec<u32> {
    minmax
        .iter()
        .map(|range| {
            let end = |v: f32| (v * b.value_scale + b.value_offset).clamp(0.0, 1.0);
            let (a, c) = (end(range[0]), end(range[1]));
            let (s_lo, s_hi) = (a.min(c), a.max(c));
            let occupied = match b.classify_by {
                0 => occupied_by_tf(prefix, s_lo, s_hi),
                1 => occupied_by_iso(b, s_lo, s_hi),
                3 => occupied_by_tf(prefix, s_lo, s_hi) || occupied_by_iso(b, s_lo, s_hi),
                _ => true,
            };
            u32::from(occupied)
        })
        .collect()
}

/// `brick_distance_main` for one axis: `source` holds occupancy flags for axis 0,
/// the previous pass's distances otherwise.
pub fn brick_distance_pass(layout: &BrickLayout, axis: usize, source: &[u32]) -> Vec<u32> {
    let g = layout.grid.map(|v| v as i32);
    let cap = MAX_BRICK_DISTANCE as i32;
    let source_distance = |c: [i32; 3]| {
        let v = source[layout.index(c.map(|x| x as u32))];
        if axis == 0 {
            if v != 0 { 0 } else { cap }
        } else {
            v as i32
        }
    };
    (0..layout.count())
        .map(|i| {
            let i = i as i32;
            let c = [i % g[0], (i / g[0]) % g[1], i / (g[0] * g[1])];
            let lo = (c[axis] - cap).max(0);
            let hi = (c[axis] + cap).min(g[axis] - 1);
            let mut d = cap;
            for k in lo..=hi {
                let mut p = c;
                p[axis] = k;
                d = d.min((k - c[axis]).abs().max(source_distance(p)));
            }
            d as u32
        })
        .collect()
}

/// The three passes: occupancy flags to the capped Chebyshev distance map.
pub fn brick_distance(layout: &BrickLayout, occupancy: &[u32]) -> Vec<u32> {
    let x = brick_distance_pass(layout, 0, occupancy);
    let y = brick_distance_pass(layout, 1, &x);
    brick_distance_pass(layout, 2, &y)
}

/// The occupancy flags and the distance map a frame in `mode` with uniforms `u` and
/// TF table `table` uses: min–max, classification, distance passes, as the renderer
/// runs them.
pub fn frame_bricks(
    texels: &Texels<'_>,
    layout: &BrickLayout,
    u: &RaycastUniforms,
    table: &[[f32; 4]],
    mode: RenderMode,
) -> (Vec<u32>, Vec<u32>) {
    let b = BrickUniforms::for_frame(layout, mode.classify_by(), u);
    let occupancy = brick_classify(&b, &brick_minmax(texels, layout), &opacity_prefix(table));
    let distance = brick_distance(layout, &occupancy);
    (occupancy, distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_the_capped_chebyshev_distance() {
        let layout = BrickLayout::new([40 * 4, 3 * 4, 2 * 4], 4);
        let mut occupancy = vec![0; layout.count()];
        occupancy[layout.index([5, 1, 0])] = 1;
        let d = brick_distance(&layout, &occupancy);
        for z in 0..2u32 {
            for y in 0..3u32 {
                for x in 0..40u32 {
                    let want = (x as i32 - 5)
                        .abs()
                        .max((y as i32 - 1).abs())
                        .max(z as i32)
                        .min(MAX_BRICK_DISTANCE as i32);
                    assert_eq!(d[layout.index([x, y, z])], want as u32, "{x} {y} {z}");
                }
            }
        }
        // Nothing occupied: the cap everywhere.
        assert!(
            brick_distance(&layout, &vec![0; layout.count()])
                .iter()
                .all(|&v| v == MAX_BRICK_DISTANCE)
        );
    }
}
