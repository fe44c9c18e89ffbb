//! The transfer-function editor: control points over a log-scaled histogram.
//!
//! The x axis is the normalised scalar `v ∈ [0, 1]` the value range maps the data
//! to (labelled in data units), the y axis is opacity. The histogram behind the
//! points is the volume's, rebinned to the current value range and drawn as
//! `log(1 + count)`, so that the small peaks of bone or contrast show next to the
//! huge one of air. Drag a point to move it, click empty space to add one (its
//! colour is the TF's colour there), right-click a point to delete it, and edit the
//! selected point's colour with the picker below.

use egui::{Color32, Pos2, Rect, Sense, Shape, Stroke, Vec2, pos2};
use lumivox::TransferFunction;
use lumivox::volume::Histogram;

/// Bins of the displayed histogram.
pub const DISPLAY_BINS: usize = 128;
/// How close (pixels) a press must be to grab a point.
const GRAB_RADIUS: f32 = 9.0;

/// `log(1 + count)` per display bin over `[lo, hi]` (data units), scaled so that
/// the largest bin is 1.
pub fn log_histogram(histogram: &Histogram, range: [f64; 2]) -> Vec<f32> {
    let mut bins = vec![0f64; DISPLAY_BINS];
    let n = histogram.counts.len().max(1);
    let width = (histogram.hi - histogram.lo) / n as f64;
    let [lo, hi] = range;
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    for (i, &count) in histogram.counts.iter().enumerate() {
        let centre = histogram.lo + (i as f64 + 0.5) * width;
        let t = (centre - lo) / span;
        if (0.0..1.0).contains(&t) {
            bins[(t * DISPLAY_BINS as f64) as usize] += count as f64;
        }
    }
    let logs: Vec<f64> = bins.iter().map(|c| c.ln_1p()).collect();
    let max = logs
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    logs.iter().map(|l| (l / max) as f32).collect()
}

#[derive(Debug, Default)]
pub struct TfEditor {
    pub selected: Option<usize>,
    dragging: Option<usize>,
    /// The top of the opacity axis: small opacities are the useful ones in DVR.
    pub opacity_max: f32,
}

fn to_color(rgb: [f32; 3]) -> Color32 {
    let [r, g, b] = rgb.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
    Color32::from_rgb(r, g, b)
}

impl TfEditor {
    pub fn new() -> Self {
        Self {
            opacity_max: 1.0,
            ..Default::default()
        }
    }

    /// Draws the editor; returns whether `tf` changed.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        tf: &mut TransferFunction,
        histogram: &[f32],
        range: [f64; 2],
    ) -> bool {
        let opacity_max = self.opacity_max.clamp(0.01, 1.0);
        let width = ui.available_width().max(120.0);
        let (rect, response) =
            ui.allocate_exact_size(Vec2::new(width, 150.0), Sense::click_and_drag());
        let response = response
            .on_hover_text("drag a point to move it · click to add · right-click to delete");
        let to_screen = |v: f32, a: f32| {
            pos2(
                rect.left() + v * rect.width(),
                rect.bottom() - (a / opacity_max).min(1.0) * rect.height(),
            )
        };
        let from_screen = |p: Pos2| {
            (
                ((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0),
                ((rect.bottom() - p.y) / rect.height() * opacity_max).clamp(0.0, 1.0),
            )
        };
        let mut changed = false;

        let nearest = |p: Pos2, tf: &TransferFunction| {
            tf.points
                .iter()
                .enumerate()
                .map(|(i, q)| (i, to_screen(q[0], q[4]).distance(p)))
                .filter(|(_, d)| *d <= GRAB_RADIUS)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)
        };

        if let Some(p) = response.interact_pointer_pos() {
            if response.drag_started_by(egui::PointerButton::Primary) {
                self.dragging = nearest(p, tf).or_else(|| {
                    let (v, a) = from_screen(p);
                    Some(insert_point(tf, v, a))
                });
                self.selected = self.dragging;
                changed = true;
            } else if response.clicked_by(egui::PointerButton::Primary) {
                self.selected = nearest(p, tf).or_else(|| {
                    let (v, a) = from_screen(p);
                    changed = true;
                    Some(insert_point(tf, v, a))
                });
            } else if response.secondary_clicked()
                && let Some(i) = nearest(p, tf)
                && tf.points.len() > 2
            {
                tf.points.remove(i);
                self.selected = None;
                changed = true;
            }
            if let Some(i) = self.dragging
                && response.dragged_by(egui::PointerButton::Primary)
                && i < tf.points.len()
            {
                let (v, a) = from_screen(p);
                tf.points[i][0] = v;
                tf.points[i][4] = a;
                let moved = sort_points(tf, i);
                self.dragging = Some(moved);
                self.selected = Some(moved);
                changed = true;
            }
        }
        if response.drag_stopped() {
            self.dragging = None;
        }

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
        let bar = rect.width() / histogram.len().max(1) as f32;
        for (i, h) in histogram.iter().enumerate() {
            let x = rect.left() + i as f32 * bar;
            painter.rect_filled(
                Rect::from_min_max(
                    pos2(x, rect.bottom() - h * rect.height()),
                    pos2(x + bar, rect.bottom()),
                ),
                0.0,
                Color32::from_gray(70),
            );
        }
        // The colour strip along the bottom: the TF's colour at full opacity.
        let strip = 8.0;
        for i in 0..64 {
            let v0 = i as f32 / 64.0;
            let c = tf.eval(v0 + 0.5 / 64.0);
            painter.rect_filled(
                Rect::from_min_max(
                    pos2(rect.left() + v0 * rect.width(), rect.bottom() - strip),
                    pos2(
                        rect.left() + (v0 + 1.0 / 64.0) * rect.width() + 0.5,
                        rect.bottom(),
                    ),
                ),
                0.0,
                to_color([c[0], c[1], c[2]]),
            );
        }
        let line: Vec<Pos2> = tf.points.iter().map(|p| to_screen(p[0], p[4])).collect();
        painter.add(Shape::line(line, Stroke::new(1.5, Color32::from_gray(230))));
        for (i, p) in tf.points.iter().enumerate() {
            let centre = to_screen(p[0], p[4]);
            let selected = self.selected == Some(i);
            painter.circle(
                centre,
                if selected { 6.0 } else { 4.5 },
                to_color([p[1], p[2], p[3]]),
                Stroke::new(if selected { 2.0 } else { 1.0 }, Color32::WHITE),
            );
        }
        let label = |v: f32| {
            let x = range[0] + f64::from(v) * (range[1] - range[0]);
            format!("{x:.0}")
        };
        painter.text(
            rect.left_top() + Vec2::new(3.0, 2.0),
            egui::Align2::LEFT_TOP,
            format!("opacity {opacity_max:.2}"),
            egui::FontId::proportional(10.0),
            Color32::from_gray(160),
        );
        ui.horizontal(|ui| {
            ui.small(label(0.0));
            ui.add_space((ui.available_width() - 40.0).max(0.0));
            ui.small(label(1.0));
        });

        if let Some(i) = self.selected.filter(|&i| i < tf.points.len()) {
            ui.horizontal(|ui| {
                let p = &mut tf.points[i];
                let mut rgb = [p[1], p[2], p[3]];
                ui.label(format!("point {}", i + 1));
                if egui::color_picker::color_edit_button_rgb(ui, &mut rgb).changed() {
                    [p[1], p[2], p[3]] = rgb;
                    changed = true;
                }
                ui.label("v");
                changed |= ui
                    .add(
                        egui::DragValue::new(&mut p[0])
                            .speed(0.002)
                            .range(0.0..=1.0)
                            .max_decimals(3),
                    )
                    .changed();
                ui.label("α");
                changed |= ui
                    .add(
                        egui::DragValue::new(&mut p[4])
                            .speed(0.002)
                            .range(0.0..=1.0)
                            .max_decimals(3),
                    )
                    .changed();
            });
            if changed {
                let moved = sort_points(tf, i);
                self.selected = Some(moved);
            }
        }
        changed
    }
}

/// Adds a point at `(v, a)` with the TF's colour there; returns its index.
pub fn insert_point(tf: &mut TransferFunction, v: f32, a: f32) -> usize {
    let c = tf.eval(v);
    tf.points.push([v, c[0], c[1], c[2], a]);
    let last = tf.points.len() - 1;
    sort_points(tf, last)
}

/// Keeps the points sorted by `v` (the TF's rule); returns where point `i` went.
fn sort_points(tf: &mut TransferFunction, i: usize) -> usize {
    let moving = tf.points[i];
    tf.points.sort_by(|a, b| a[0].total_cmp(&b[0]));
    tf.points.iter().position(|p| *p == moving).unwrap_or(i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_histogram_rebins_to_the_range() {
        let h = Histogram {
            lo: 0.0,
            hi: 100.0,
            counts: vec![1000, 0, 0, 10],
        };
        // Bins centred at 12.5, 37.5, 62.5, 87.5; the range keeps the last two.
        let bins = log_histogram(&h, [50.0, 100.0]);
        assert_eq!(bins.len(), DISPLAY_BINS);
        let total: f32 = bins.iter().sum();
        assert!(
            (total - 1.0).abs() < 1e-6,
            "only the 10-count bin is in range"
        );
        let full = log_histogram(&h, [0.0, 100.0]);
        let big = full[(0.125 * DISPLAY_BINS as f64) as usize];
        let small = full[(0.875 * DISPLAY_BINS as f64) as usize];
        assert_eq!(big, 1.0);
        assert!((small - 11f32.ln() / 1001f32.ln()).abs() < 1e-6);
    }

    #[test]
    fn inserted_points_stay_sorted_and_take_the_tf_colour() {
        let mut tf = lumivox::Preset::GreyRamp.transfer_function();
        let i = insert_point(&mut tf, 0.5, 0.2);
        assert_eq!(i, 1);
        assert!(tf.validate().is_ok());
        assert!((tf.points[1][1] - 0.5).abs() < 1e-6);
        assert_eq!(tf.points[1][4], 0.2);
    }
}
