//! Twins of `shaders/brick_minmax.wgsl` and `shaders/brick_classify.wgsl`.

use lumivox_scene::TF_TABLE_LEN;
use lumivox_scene::bricks::{BrickLayout, opacity_prefix};
use lumivox_scene::gpu_data::{BrickUniforms, ClassifyBy, RaycastUniforms};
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
                _ => true,
            };
            u32::from(occupied)
        })
        .collect()
}

/// The occupancy grid a DVR frame with uniforms `u` and TF table `table` uses:
/// min–max, then classification by opacity, as the renderer runs them.
pub fn dvr_occupancy(
    texels: &Texels<'_>,
    layout: &BrickLayout,
    u: &RaycastUniforms,
    table: &[[f32; 4]],
) -> Vec<u32> {
    let b = BrickUniforms::new(
        layout,
        ClassifyBy::Opacity,
        u.value_scale,
        u.value_offset,
        &[],
    );
    brick_classify(&b, &brick_minmax(texels, layout), &opacity_prefix(table))
}
