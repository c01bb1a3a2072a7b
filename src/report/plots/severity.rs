//! The severity plot: the sampling distributions behind the paired test, and the severity of
//! its decision as a function of the discrepancy.

use super::axes::{nice_ticks, ticked};
use super::{
    GRID, MINOR, OBSERVED, PLOT_LIMIT, SEV, TUNED, anchored, font, message, min_max, px, render, sw,
};
use crate::analysis::stats::{Comparison, Decision, fmt_g};
use crate::report::ReportError;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Left: the sampling distribution of x̄ under H0 (μ = 0) and under μ = Δ, with the cut-off
/// c, the observed x̄, the type I error α, the power at Δ and the severity at Δ as shaded
/// areas. Right: the severity of the decision as a function of the discrepancy, with the
/// power curve for comparison.
pub fn severity(c: &Comparison, title: &str) -> Result<String, ReportError> {
    render(1100, 500, |root| {
        let t = c.test();
        let se = t.std_error;
        let huge = [c.mean_diff, c.cutoff, se, c.delta.unwrap_or(0.0)]
            .iter()
            .any(|v| !v.is_finite() || v.abs() > PLOT_LIMIT);
        if huge {
            return message(
                root,
                title,
                "the differences are too large (or not finite) to draw their distribution",
            );
        }
        if !(se > 0.0 && se.is_finite()) {
            // The message carries the title: drawn once.
            return message(
                root,
                title,
                &format!(
                    "every paired difference equals x̄ = {} (s_d = 0): no sampling distribution \
                     to draw; the severity of \"μ > μ'\" is 1 below x̄ and 0 above",
                    fmt_g(c.mean_diff)
                ),
            );
        }
        root.draw(&Text::new(
            title.to_string(),
            (px(550), px(20)),
            anchored(19, HPos::Center, VPos::Center),
        ))?;
        let body = root.margin(px(35), 0, 0, 0);
        let (left, right) = body.split_horizontally(px(550));
        let delta = c.delta;
        let density = |x: f64, mu: f64| t.density_at(x, mu);
        // ── left panel
        let focus = [0.0, c.mean_diff, c.cutoff, delta.unwrap_or(0.0)];
        let (flo, fhi) = min_max(&focus);
        let (xlo, xhi) = (flo - 3.5 * se, fhi + 3.5 * se);
        let peak = density(0.0, 0.0);
        // Head room above the curves for the legend; ticks above the peak are not labelled.
        let ymax = peak * 1.8;
        let mut chart = ChartBuilder::on(&left)
            .caption("error, power and severity at the observed mean", font(14))
            .margin(px(12))
            .x_label_area_size(px(45))
            .y_label_area_size(px(60))
            .build_cartesian_2d(
                xlo..xhi,
                ticked(0.0..ymax, nice_ticks(0.0, peak * 1.05, 5), Vec::new()),
            )?;
        chart
            .configure_mesh()
            .light_line_style(MINOR.stroke_width(sw(1)))
            .bold_line_style(GRID.stroke_width(sw(1)))
            .axis_style(BLACK.stroke_width(sw(1)))
            .set_all_tick_mark_size(px(5))
            .x_max_light_lines(4)
            .x_desc("mean difference x̄ (default − tuned)")
            .y_desc("density of x̄")
            .x_label_formatter(&|v| fmt_g(*v))
            .y_label_formatter(&|v| fmt_g(*v))
            .label_style(font(12))
            .axis_desc_style(font(13))
            .draw()?;
        let grid = |a: f64, b: f64| -> Vec<f64> {
            (0..=300).map(|i| a + (b - a) * i as f64 / 300.0).collect()
        };
        let area = |a: f64, b: f64, mu: f64| -> Vec<(f64, f64)> {
            let mut pts = vec![(a, 0.0)];
            pts.extend(grid(a, b).into_iter().map(|x| (x, density(x, mu))));
            pts.push((b, 0.0));
            pts
        };
        // Severity (a light fill) underneath, α (red) on top of it, power as hatching, so
        // all three stay visible where they overlap.
        if let (Some(d), Some(s)) = (delta, c.severity) {
            let (a, b) = match c.decision {
                Decision::Reject => (xlo, c.mean_diff.min(xhi)),
                Decision::FailToReject => (c.mean_diff.max(xlo), xhi),
            };
            chart
                .draw_series(std::iter::once(Polygon::new(
                    area(a, b, d),
                    SEV.mix(0.3).filled(),
                )))?
                .label(format!("severity at Δ: {}", fmt_g(s)))
                .legend(|(x, y)| {
                    Rectangle::new(
                        [(x, y - px(6)), (x + px(18), y + px(6))],
                        SEV.mix(0.4).filled(),
                    )
                });
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                area(c.cutoff.max(xlo), xhi, 0.0),
                RED.mix(0.55).filled(),
            )))?
            .label(format!("type I error α = {}", fmt_g(c.alpha)))
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - px(6)), (x + px(18), y + px(6))],
                    RED.mix(0.55).filled(),
                )
            });
        if let (Some(d), Some(p)) = (delta, c.power) {
            let start = c.cutoff.max(xlo);
            let hatch: Vec<PathElement<(f64, f64)>> = grid(start, xhi)
                .into_iter()
                .step_by(6)
                .map(|x| {
                    PathElement::new(
                        vec![(x, 0.0), (x, density(x, d))],
                        TUNED.mix(0.6).stroke_width(sw(1)),
                    )
                })
                .collect();
            chart
                .draw_series(hatch)?
                .label(format!("power at Δ = {}: {}", fmt_g(d), fmt_g(p)))
                .legend(|(x, y)| {
                    PathElement::new(
                        vec![(x + px(3), y - px(6)), (x + px(3), y + px(6))],
                        TUNED.stroke_width(sw(2)),
                    )
                });
        }
        let xs = grid(xlo, xhi);
        chart
            .draw_series(LineSeries::new(
                xs.iter().map(|&x| (x, density(x, 0.0))),
                BLACK.stroke_width(sw(2)),
            ))?
            .label("x̄ under H0: μ = 0")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + px(18), y)], BLACK.stroke_width(sw(2)))
            });
        if let Some(d) = delta {
            chart
                .draw_series(LineSeries::new(
                    xs.iter().map(|&x| (x, density(x, d))),
                    TUNED.stroke_width(sw(2)),
                ))?
                .label(format!("x̄ under μ = Δ = {}", fmt_g(d)))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + px(18), y)], TUNED.stroke_width(sw(2)))
                });
        }
        chart
            .draw_series(DashedLineSeries::new(
                vec![(c.cutoff, 0.0), (c.cutoff, peak * 1.05)],
                px(6) as u32,
                px(4) as u32,
                RED.stroke_width(sw(2)),
            ))?
            .label(format!("cut-off c = {}", fmt_g(c.cutoff)))
            .legend(|(x, y)| {
                DashedPathElement::new(
                    vec![(x, y), (x + px(18), y)],
                    px(4) as u32,
                    px(2) as u32,
                    RED.stroke_width(sw(2)),
                )
            });
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(c.mean_diff, 0.0), (c.mean_diff, peak * 1.05)],
                OBSERVED.stroke_width(sw(3)),
            )))?
            .label(format!("observed x̄ = {}", fmt_g(c.mean_diff)))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + px(18), y)], OBSERVED.stroke_width(sw(3)))
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(11))
            .margin(px(10))
            .legend_area_size(px(30))
            .draw()?;

        // ── right panel
        let (mlo, mhi) = min_max(&[0.0, c.mean_diff, delta.unwrap_or(c.mean_diff)]);
        let (mlo, mhi) = (mlo - 3.0 * se, mhi + 3.0 * se);
        let claim = match c.decision {
            Decision::Reject => "μ > μ'",
            Decision::FailToReject => "μ ≤ μ'",
        };
        let mut chart = ChartBuilder::on(&right)
            .caption(
                format!(
                    "severity of \"{claim}\" as a function of μ' ({})",
                    c.decision.label()
                ),
                font(14),
            )
            .margin(px(12))
            .x_label_area_size(px(45))
            .y_label_area_size(px(50))
            .build_cartesian_2d(
                mlo..mhi,
                ticked(0.0..1.45, vec![0.0, 0.25, 0.5, 0.75, 1.0], Vec::new()),
            )?;
        chart
            .configure_mesh()
            .light_line_style(MINOR.stroke_width(sw(1)))
            .bold_line_style(GRID.stroke_width(sw(1)))
            .axis_style(BLACK.stroke_width(sw(1)))
            .set_all_tick_mark_size(px(5))
            .x_max_light_lines(4)
            .x_desc("discrepancy μ' (default − tuned)")
            .y_desc("probability")
            .x_label_formatter(&|v| fmt_g(*v))
            .y_label_formatter(&|v| fmt_g(*v))
            .label_style(font(12))
            .axis_desc_style(font(14))
            .draw()?;
        let ms = grid(mlo, mhi);
        chart
            .draw_series(LineSeries::new(
                ms.iter().map(|&m| (m, t.severity_at(m))),
                SEV.stroke_width(sw(3)),
            ))?
            .label(format!("severity of \"{claim}\""))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + px(18), y)], SEV.stroke_width(sw(3)))
            });
        chart
            .draw_series(DashedLineSeries::new(
                ms.iter().map(|&m| (m, t.power_at(m))),
                px(6) as u32,
                px(4) as u32,
                TUNED.stroke_width(sw(2)),
            ))?
            .label("power of the test at μ'")
            .legend(|(x, y)| {
                DashedPathElement::new(
                    vec![(x, y), (x + px(18), y)],
                    px(4) as u32,
                    px(2) as u32,
                    TUNED.stroke_width(sw(2)),
                )
            });
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(c.mean_diff, 0.0), (c.mean_diff, 1.05)],
                OBSERVED.stroke_width(sw(2)),
            )))?
            .label(format!("observed x̄ = {}", fmt_g(c.mean_diff)))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + px(18), y)], OBSERVED.stroke_width(sw(2)))
            });
        chart.draw_series(DashedLineSeries::new(
            vec![(mlo, 0.5), (mhi, 0.5)],
            px(3) as u32,
            px(3) as u32,
            RGBColor(150, 150, 150).stroke_width(sw(1)),
        ))?;
        if let (Some(d), Some(s)) = (delta, c.severity) {
            chart
                .draw_series(std::iter::once(Circle::new((d, s), px(6), SEV.filled())))?
                .label(format!("Δ = {}: severity {}", fmt_g(d), fmt_g(s)))
                .legend(|(x, y)| Circle::new((x + px(9), y), px(5), SEV.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(11))
            .margin(px(10))
            .legend_area_size(px(30))
            .draw()?;
        Ok(())
    })
}
