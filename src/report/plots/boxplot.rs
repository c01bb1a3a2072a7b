//! The validation boxplot: tuned vs. default, every replicate, paired replicates joined.

use super::{
    DEFAULT, GRID, MINOR, TUNED, anchored, font, message, min_max, padded, px, render, sw,
};
use crate::analysis::describe::box_stats;
use crate::analysis::stats::fmt_g;
use crate::analysis::validation::Samples;
use crate::report::ReportError;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Tuned vs. default validation results: a box per configuration, every replicate as a dot,
/// the mean as a diamond, paired replicates joined by thin lines, failures counted.
pub fn validation_boxplot(samples: &Samples, title: &str) -> Result<String, ReportError> {
    render(760, 540, |root| {
        let arms = [
            ("default", &samples.default, samples.default_done, DEFAULT),
            ("tuned", &samples.tuned, samples.tuned_done, TUNED),
        ];
        let all: Vec<f64> = arms.iter().flat_map(|a| Samples::ok(a.1)).collect();
        if all.is_empty() {
            return message(root, title, "no successful validation run to plot");
        }
        let (lo, hi) = min_max(&all);
        let (lo, hi) = padded(lo, hi, 0.08);
        let labels: Vec<String> = arms
            .iter()
            .map(|(name, arm, done, _)| {
                let failed = Samples::failed(arm, *done);
                let n = Samples::ok(arm).len();
                if failed > 0 {
                    format!("{name} (n = {n}, {failed} failed)")
                } else {
                    format!("{name} (n = {n})")
                }
            })
            .collect();
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(20))
            .margin(px(15))
            .x_label_area_size(px(75))
            .y_label_area_size(px(75))
            .build_cartesian_2d(-0.6f64..1.6f64, lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(MINOR.stroke_width(sw(1)))
            .bold_line_style(GRID.stroke_width(sw(1)))
            .axis_style(BLACK.stroke_width(sw(1)))
            .set_all_tick_mark_size(px(5))
            .y_max_light_lines(4)
            .y_desc("objective y in validation (smaller is better)")
            .x_labels(0)
            .y_label_formatter(&|v| fmt_g(*v))
            .label_style(font(14))
            .axis_desc_style(font(15))
            .draw()?;
        // Paired replicates (same seed) joined, so common random numbers are visible.
        let jitter = |i: usize| ((i * 37) % 11) as f64 / 11.0 * 0.16 - 0.08;
        for (i, (d, t)) in samples.default.iter().zip(&samples.tuned).enumerate() {
            if let (Some(d), Some(t)) = (d, t) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(jitter(i), *d), (1.0 + jitter(i), *t)],
                    RGBColor(150, 150, 150).mix(0.5).stroke_width(sw(1)),
                )))?;
            }
        }
        for (pos, (_, arm, _, colour)) in arms.iter().enumerate() {
            let values = Samples::ok(arm);
            let Some(b) = box_stats(&values) else {
                continue;
            };
            let c = pos as f64;
            let w = 0.25;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(c - w, b.q1), (c + w, b.q3)],
                colour.mix(0.25).filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![
                    (c - w, b.q1),
                    (c + w, b.q1),
                    (c + w, b.q3),
                    (c - w, b.q3),
                    (c - w, b.q1),
                ],
                colour.stroke_width(sw(2)),
            )))?;
            let line = |pts: Vec<(f64, f64)>, width: u32| {
                PathElement::new(pts, colour.stroke_width(sw(width)))
            };
            chart.draw_series([
                line(vec![(c - w, b.median), (c + w, b.median)], 3),
                line(vec![(c, b.q3), (c, b.high)], 1),
                line(vec![(c, b.q1), (c, b.low)], 1),
                line(vec![(c - w / 2.0, b.high), (c + w / 2.0, b.high)], 1),
                line(vec![(c - w / 2.0, b.low), (c + w / 2.0, b.low)], 1),
            ])?;
            chart.draw_series(arm.iter().enumerate().filter_map(|(i, v)| {
                v.map(|y| Circle::new((c + jitter(i), y), px(4), colour.mix(0.8).filled()))
            }))?;
            chart.draw_series(
                b.outliers
                    .iter()
                    .map(|&y| Circle::new((c, y), px(6), BLACK.stroke_width(sw(1)))),
            )?;
            let (mx, my) = chart.backend_coord(&(c, b.mean));
            let d = px(7);
            root.draw(&Polygon::new(
                vec![(mx, my - d), (mx + d, my), (mx, my + d), (mx - d, my)],
                WHITE.filled(),
            ))?;
            root.draw(&PathElement::new(
                vec![
                    (mx, my - d),
                    (mx + d, my),
                    (mx, my + d),
                    (mx - d, my),
                    (mx, my - d),
                ],
                BLACK.stroke_width(sw(2)),
            ))?;
        }
        // Category labels under the boxes (the x axis has no numeric meaning).
        for (pos, label) in labels.iter().enumerate() {
            let (lx, ly) = chart.backend_coord(&(pos as f64, lo));
            root.draw(&Text::new(
                label.clone(),
                (lx, ly + px(18)),
                anchored(14, HPos::Center, VPos::Center),
            ))?;
        }
        // A small key for the marks, under the category labels.
        let (w, h) = root.dim_in_pixel();
        for (i, line) in [
            "box: quartiles and median; whiskers: most extreme values within 1.5 IQR",
            "◇ mean; ○ outlier; grey lines join the replicates that share a seed",
        ]
        .iter()
        .enumerate()
        {
            root.draw(&Text::new(
                line.to_string(),
                (w as i32 / 2, h as i32 - px(30 - 16 * i as i32)),
                anchored(11, HPos::Center, VPos::Center).color(&RGBColor(80, 80, 80)),
            ))?;
        }
        Ok(())
    })
}
