//! The progress plot: every tuning evaluation and the best value so far.

use super::axes::{log_ticks, ticked};
use super::{
    Area, BEST, DrawResult, FAIL, GRID, MINOR, PLOT_LIMIT, POINT, anchored, font, message, min_max,
    padded, px, render, sw, wants_log,
};
use crate::analysis::describe::improvements;
use crate::analysis::stats::fmt_g;
use crate::report::ReportError;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// One tuning evaluation for the progress plot: its number (1-based) and value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub k: usize,
    pub y: Option<f64>,
}

/// Every evaluation and the best-so-far against the evaluation count, the initial design
/// shaded, failures as red crosses along the top.
pub fn progress(steps: &[Step], initial: usize, title: &str) -> Result<String, ReportError> {
    let steps: Vec<Step> = steps
        .iter()
        .map(|s| Step {
            k: s.k,
            y: s.y.map(|y| y.clamp(-PLOT_LIMIT, PLOT_LIMIT)),
        })
        .collect();
    let steps = steps.as_slice();
    render(900 + LEGEND_WIDTH as u32, 520, |root| {
        let ok: Vec<f64> = steps.iter().filter_map(|s| s.y).collect();
        if ok.is_empty() {
            return message(
                root,
                title,
                &if steps.is_empty() {
                    "no evaluation yet".to_string()
                } else {
                    format!("no successful evaluation to plot ({} failed)", steps.len())
                },
            );
        }
        let n = steps.iter().map(|s| s.k).max().unwrap_or(1) as f64;
        let x = -0.0..n + 1.0;
        let (lo, hi) = min_max(&ok);
        if wants_log(&ok) {
            let (a, b) = (lo / 1.6, hi * 1.6);
            let (bold, light) = log_ticks(a, b);
            let y = ticked((a..b).log_scale(), bold, light);
            progress_chart(root, steps, initial, title, x, y, true)
        } else {
            let (a, b) = padded(lo, hi, 0.08);
            progress_chart(root, steps, initial, title, x, a..b, false)
        }
    })
}

/// Width of the legend column beside a plot.
const LEGEND_WIDTH: i32 = 250;

/// A legend entry's symbol.
enum Mark {
    Box(RGBAColor),
    Dashed(RGBAColor, u32),
    Line(RGBAColor, u32),
    Dot(RGBAColor),
    Cross(RGBAColor),
}

/// A legend in its own column (`area`), from `top` down: it never hides data.
fn side_legend(area: &Area, top: i32, entries: &[(Mark, String)]) -> DrawResult {
    let x = px(8);
    for (i, (mark, text)) in entries.iter().enumerate() {
        let y = px(top + 24 * i as i32);
        match mark {
            Mark::Box(c) => area.draw(&Rectangle::new(
                [(x, y - px(6)), (x + px(20), y + px(6))],
                c.filled(),
            ))?,
            Mark::Dashed(c, w) => area.draw(&DashedPathElement::new(
                vec![(x, y), (x + px(20), y)],
                px(4) as u32,
                px(3) as u32,
                c.stroke_width(sw(*w)),
            ))?,
            Mark::Line(c, w) => area.draw(&PathElement::new(
                vec![(x, y), (x + px(20), y)],
                c.stroke_width(sw(*w)),
            ))?,
            Mark::Dot(c) => area.draw(&Circle::new((x + px(10), y), px(3), c.filled()))?,
            Mark::Cross(c) => {
                area.draw(&Cross::new((x + px(10), y), px(5), c.stroke_width(sw(2))))?
            }
        }
        area.draw(&Text::new(
            text.clone(),
            (x + px(28), y),
            anchored(13, HPos::Left, VPos::Center),
        ))?;
    }
    Ok(())
}
fn progress_chart<Y>(
    root: &Area,
    steps: &[Step],
    initial: usize,
    title: &str,
    x: std::ops::Range<f64>,
    y: Y,
    log: bool,
) -> DrawResult
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    // The legend sits to the right of the plot area, where it hides no data.
    let (w, _) = root.dim_in_pixel();
    let (plot, side) = root.split_horizontally(w as i32 - px(LEGEND_WIDTH));
    let mut legend: Vec<(Mark, String)> = Vec::new();
    let mut chart = ChartBuilder::on(&plot)
        .caption(title, font(20))
        .margin(px(15))
        .margin_right(px(5))
        .x_label_area_size(px(45))
        .y_label_area_size(px(75))
        .build_cartesian_2d(x, y)?;
    let (y_lo, y_hi) = {
        let r = chart.y_range();
        (r.start, r.end)
    };
    let ydesc = if log {
        "objective y (smaller is better; log scale)"
    } else {
        "objective y (smaller is better)"
    };
    chart
        .configure_mesh()
        .light_line_style(MINOR.stroke_width(sw(1)))
        .bold_line_style(GRID.stroke_width(sw(1)))
        .axis_style(BLACK.stroke_width(sw(1)))
        .set_all_tick_mark_size(px(5))
        .x_max_light_lines(4)
        .y_max_light_lines(4)
        .x_desc("evaluation (every replicate counted)")
        .y_desc(ydesc)
        .y_label_formatter(&|v| fmt_g(*v))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style(font(13))
        .axis_desc_style(font(15))
        .draw()?;
    let initial = initial.min(steps.len());
    if initial > 0 {
        let edge = initial as f64 + 0.5;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, y_lo), (edge, y_hi)],
            RGBColor(120, 120, 120).mix(0.12).filled(),
        )))?;
        legend.push((
            Mark::Box(RGBColor(120, 120, 120).mix(0.25)),
            format!("initial design ({initial} evaluations)"),
        ));
        let init_best = steps
            .iter()
            .take(initial)
            .filter_map(|s| s.y)
            .fold(f64::INFINITY, f64::min);
        if init_best.is_finite() {
            let n = steps.len() as f64 + 1.0;
            chart.draw_series(DashedLineSeries::new(
                vec![(0.0, init_best), (n, init_best)],
                px(6) as u32,
                px(4) as u32,
                RGBColor(90, 90, 90).stroke_width(sw(1)),
            ))?;
            legend.push((
                Mark::Dashed(RGBColor(90, 90, 90).into(), 1),
                "best of the initial design".into(),
            ));
        }
    }
    chart.draw_series(steps.iter().filter_map(|s| {
        s.y.map(|y| Circle::new((s.k as f64, y), px(3), POINT.mix(0.7).filled()))
    }))?;
    legend.push((Mark::Dot(POINT.into()), "evaluation".into()));
    let mut path: Vec<(f64, f64)> = Vec::new();
    for (i, y) in improvements(steps.iter().map(|s| s.y)) {
        let k = steps[i].k as f64;
        if let Some(&(_, last)) = path.last() {
            path.push((k, last));
        }
        path.push((k, y));
    }
    if let Some(&(_, last)) = path.last() {
        path.push((steps.len() as f64, last));
    }
    chart.draw_series(LineSeries::new(path, BEST.stroke_width(sw(2))))?;
    legend.push((Mark::Line(BEST.into(), 2), "best so far".into()));
    let failed: Vec<usize> = steps
        .iter()
        .filter(|s| s.y.is_none())
        .map(|s| s.k)
        .collect();
    if !failed.is_empty() {
        // Along the top edge: a failure has no value to plot.
        let top = if log {
            (y_lo.ln() + 0.97 * (y_hi.ln() - y_lo.ln())).exp()
        } else {
            y_lo + 0.97 * (y_hi - y_lo)
        };
        chart.draw_series(
            failed
                .iter()
                .map(|&k| Cross::new((k as f64, top), px(5), FAIL.stroke_width(sw(2)))),
        )?;
        legend.push((
            Mark::Cross(FAIL.into()),
            format!("failed evaluation ({}; no value)", failed.len()),
        ));
    }
    side_legend(&side, 60, &legend)?;
    Ok(())
}
