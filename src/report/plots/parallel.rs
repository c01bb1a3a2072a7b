//! The parallel-coordinates plot of every evaluated configuration.

use super::axes::{decade_ticks, integer_ticks, nice_ticks};
use super::{BEST, anchored, message, min_max, px, render, sw, wants_log};
use crate::analysis::best::Configuration;
use crate::analysis::stats::fmt_g;
use crate::plan::{Dimension, Plan, VarType};
use crate::report::ReportError;
use crate::transform::Transform;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// The 10-class viridis palette (matplotlib), for "poor → good" colouring.
const VIRIDIS: [(u8, u8, u8); 10] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x28, 0x78),
    (0x3e, 0x49, 0x89),
    (0x31, 0x68, 0x8e),
    (0x26, 0x82, 0x8e),
    (0x1f, 0x9e, 0x89),
    (0x35, 0xb7, 0x79),
    (0x6e, 0xce, 0x58),
    (0xb5, 0xde, 0x2b),
    (0xfd, 0xe7, 0x25),
];

/// Viridis at `t` ∈ [0, 1], linearly interpolated.
fn viridis(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (t.floor() as usize).min(VIRIDIS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |x: u8, y: u8| (x as f64 + f * (y as f64 - x as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Colour of quality `good` ∈ [0, 1] (1 = best): light yellow-green for poor, dark purple for
/// good, so the best lines, drawn last, stand out on white. The bright end of viridis is cut
/// off because pure yellow is unreadable on white.
fn quality_colour(good: f64) -> RGBColor {
    viridis(0.85 * (1.0 - good.clamp(0.0, 1.0)))
}

#[derive(Debug, Clone)]
/// One vertical axis: where a tuning-scale value sits on it (0 bottom, 1 top), and its ticks.
struct Axis {
    name: String,
    /// (position in [0, 1], label)
    ticks: Vec<(f64, String)>,
    lower: f64,
    upper: f64,
    flip: bool,
    log_note: &'static str,
}

impl Axis {
    fn pos(&self, v: f64) -> f64 {
        let t = if self.upper > self.lower {
            (v - self.lower) / (self.upper - self.lower)
        } else {
            0.5
        };
        let t = t.clamp(0.0, 1.0);
        if self.flip { 1.0 - t } else { t }
    }
}

fn dimension_axis(d: &Dimension) -> Axis {
    let mut axis = Axis {
        name: d.name.clone(),
        ticks: Vec::new(),
        lower: d.lower,
        upper: d.upper,
        flip: !d.transform.is_increasing(),
        log_note: "",
    };
    match (d.var_type, d.transform) {
        (VarType::Factor, _) => {
            axis.ticks = d
                .levels
                .iter()
                .enumerate()
                .map(|(i, l)| (axis.pos(i as f64 + 1.0), l.to_string()))
                .collect();
        }
        (_, Transform::Pow10 | Transform::Pow10Round | Transform::OneMinusPow10) => {
            axis.log_note = if d.transform == Transform::OneMinusPow10 {
                "log(1 − v)"
            } else {
                "log"
            };
            let exps = decade_ticks(d.lower, d.upper);
            axis.ticks = exps
                .iter()
                .map(|&e| (axis.pos(e), fmt_g(d.transform.apply(e))))
                .collect();
        }
        (_, Transform::Pow2 | Transform::Pow2Round) => {
            axis.log_note = "log₂";
            axis.ticks = integer_ticks(d.lower, d.upper)
                .iter()
                .map(|&e| (axis.pos(e), fmt_g(d.transform.apply(e))))
                .collect();
        }
        (_, t) => {
            let (nl, nu) = t.natural_bounds(d.lower, d.upper);
            let mut ticks = nice_ticks(nl, nu, 5);
            if d.var_type == VarType::Integer || t.yields_integer() {
                ticks.retain(|v| v.fract() == 0.0);
            }
            axis.ticks = ticks
                .iter()
                .filter_map(|&v| t.invert(v).map(|x| (axis.pos(x), fmt_g(v))))
                .collect();
        }
    }
    // Always label the ends, so the range is readable even with few ticks.
    let ends = [(d.lower, axis.pos(d.lower)), (d.upper, axis.pos(d.upper))];
    if d.var_type != VarType::Factor {
        for (x, p) in ends {
            if axis.ticks.iter().all(|(q, _)| (q - p).abs() > 0.08) {
                axis.ticks.push((p, fmt_g(d.transform.apply(x))));
            }
        }
    }
    axis
}

/// Everything the parallel-coordinates plot needs.
pub struct ParallelInput<'a> {
    pub plan: &'a Plan,
    pub configurations: &'a [Configuration],
    pub best: Option<&'a [f64]>,
    pub default: Option<Vec<f64>>,
    pub title: &'a str,
}

/// All evaluated configurations: one axis per tuned variable in its natural scale (log axes
/// for 10^x, level names for factors), a last axis for the mean y, one polyline per
/// configuration coloured by its rank from poor to good, a colour bar, the best configuration
/// and the defaults highlighted, configurations without a successful run dashed grey.
pub fn parallel_coordinates(input: &ParallelInput) -> Result<String, ReportError> {
    let k = input.plan.dim();
    let width = (170 * (k as u32 + 1) + 260).max(800);
    render(width, 560, |root| {
        if input.configurations.is_empty() || k == 0 {
            return message(root, input.title, "no evaluated configuration to plot");
        }
        let (left, right, top, bottom) = (px(70), px(230), px(95), px(60));
        let (w, h) = root.dim_in_pixel();
        let (w, h) = (w as i32, h as i32);
        let span_x = (w - left - right) as f64;
        let span_y = (h - top - bottom) as f64;
        let ax_x = |i: usize| left + (span_x * i as f64 / k as f64).round() as i32;
        let ax_y = |p: f64| top + ((1.0 - p) * span_y).round() as i32;

        let mut axes: Vec<Axis> = input.plan.dimensions.iter().map(dimension_axis).collect();
        let means: Vec<Option<f64>> = input.configurations.iter().map(|c| c.mean()).collect();
        let ok: Vec<f64> = means.iter().flatten().copied().collect();
        let (ylo, yhi) = min_max(&ok);
        let log_y = wants_log(&ok);
        let y_axis = if ok.is_empty() {
            Axis {
                name: "mean y".into(),
                ticks: vec![],
                lower: 0.0,
                upper: 1.0,
                flip: false,
                log_note: "",
            }
        } else if log_y {
            let (a, b) = (ylo.log10(), yhi.log10());
            let mut ticks: Vec<f64> = decade_ticks(a, b);
            ticks.retain(|t| *t >= a && *t <= b);
            let mut ax = Axis {
                name: "mean y".into(),
                ticks: vec![],
                lower: a,
                upper: b,
                flip: false,
                log_note: "log",
            };
            ax.ticks = ticks
                .iter()
                .map(|&t| (ax.pos(t), fmt_g(10f64.powf(t))))
                .collect();
            for v in [a, b] {
                ax.ticks.push((ax.pos(v), fmt_g(10f64.powf(v))));
            }
            ax
        } else {
            let mut ax = Axis {
                name: "mean y".into(),
                ticks: vec![],
                lower: ylo,
                upper: yhi,
                flip: false,
                log_note: "",
            };
            ax.ticks = nice_ticks(ylo, yhi, 5)
                .iter()
                .map(|&v| (ax.pos(v), fmt_g(v)))
                .collect();
            ax
        };
        let ya = y_axis.clone();
        let y_pos = move |m: f64| {
            if log_y { ya.pos(m.log10()) } else { ya.pos(m) }
        };
        axes.push(y_axis);

        root.draw(&Text::new(
            input.title.to_string(),
            (w / 2 - right / 2 + px(40), px(22)),
            anchored(20, HPos::Center, VPos::Center),
        ))?;
        // Rank colouring: the best mean is 1, the worst 0 (quantile classes as SPOTMisc's
        // plotParallel, but continuous).
        let mut order: Vec<usize> = (0..means.len()).filter(|&i| means[i].is_some()).collect();
        order.sort_by(|&a, &b| {
            means[b]
                .unwrap_or(f64::INFINITY)
                .total_cmp(&means[a].unwrap_or(f64::INFINITY))
        });
        let n_ok = order.len();
        let quality = |rank: usize| {
            if n_ok > 1 {
                rank as f64 / (n_ok - 1) as f64
            } else {
                1.0
            }
        };
        let line_of = |x: &[f64], mean: Option<f64>| -> Vec<(i32, i32)> {
            let mut pts: Vec<(i32, i32)> = x
                .iter()
                .zip(&axes)
                .enumerate()
                .map(|(i, (v, a))| (ax_x(i), ax_y(a.pos(*v))))
                .collect();
            if let Some(m) = mean {
                pts.push((ax_x(k), ax_y(y_pos(m))));
            }
            pts
        };
        // Failed configurations first (underneath), then worst to best.
        for (c, m) in input.configurations.iter().zip(&means) {
            if m.is_none() {
                root.draw(&DashedPathElement::new(
                    line_of(&c.x, None),
                    px(6) as u32,
                    px(4) as u32,
                    RGBColor(150, 150, 150).stroke_width(sw(1)),
                ))?;
            }
        }
        for (rank, &i) in order.iter().enumerate() {
            let q = quality(rank);
            let c = &input.configurations[i];
            root.draw(&PathElement::new(
                line_of(&c.x, means[i]),
                quality_colour(q)
                    .mix(0.35 + 0.55 * q)
                    .stroke_width(sw(if q > 0.9 { 2 } else { 1 })),
            ))?;
        }
        if let Some(d) = &input.default {
            let m = input
                .configurations
                .iter()
                .find(|c| c.x == *d)
                .and_then(|c| c.mean());
            root.draw(&DashedPathElement::new(
                line_of(d, m),
                px(8) as u32,
                px(5) as u32,
                BLACK.stroke_width(sw(2)),
            ))?;
        }
        if let Some(b) = input.best {
            let m = input
                .configurations
                .iter()
                .find(|c| c.x == b)
                .and_then(|c| c.mean());
            root.draw(&PathElement::new(line_of(b, m), BEST.stroke_width(sw(3))))?;
        }
        // Axes on top of the lines.
        for (i, a) in axes.iter().enumerate() {
            let x = ax_x(i);
            root.draw(&PathElement::new(
                vec![(x, ax_y(0.0)), (x, ax_y(1.0))],
                BLACK.stroke_width(sw(1)),
            ))?;
            root.draw(&Text::new(
                a.name.clone(),
                (x, top - px(38)),
                anchored(15, HPos::Center, VPos::Center),
            ))?;
            if !a.log_note.is_empty() {
                root.draw(&Text::new(
                    format!("({} axis)", a.log_note),
                    (x, top - px(20)),
                    anchored(11, HPos::Center, VPos::Center).color(&RGBColor(90, 90, 90)),
                ))?;
            }
            for (p, label) in &a.ticks {
                let y = ax_y(*p);
                root.draw(&PathElement::new(
                    vec![(x - px(4), y), (x, y)],
                    BLACK.stroke_width(sw(1)),
                ))?;
                let style = anchored(12, HPos::Right, VPos::Center);
                // White halo so labels stay readable over the lines.
                let tw = px((label.chars().count() as i32) * 7 + 4);
                root.draw(&Rectangle::new(
                    [(x - px(7) - tw, y - px(8)), (x - px(5), y + px(8))],
                    WHITE.mix(0.8).filled(),
                ))?;
                root.draw(&Text::new(label.clone(), (x - px(7), y), style))?;
            }
        }
        // Colour bar and legend on the right.
        let bx = w - right + px(45);
        let (bt, bb) = (top, top + (span_y * 0.55) as i32);
        let steps = 60;
        for s in 0..steps {
            let g0 = s as f64 / steps as f64;
            let y0 = bb - ((bb - bt) as f64 * g0) as i32;
            let y1 = bb - ((bb - bt) as f64 * (g0 + 1.0 / steps as f64)) as i32;
            // One drawing unit of overlap, so no seam shows between the bands.
            root.draw(&Rectangle::new(
                [(bx, y1), (bx + px(18), y0 + 1)],
                quality_colour(g0).filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(bx, bt), (bx + px(18), bb)],
            BLACK.stroke_width(sw(1)),
        ))?;
        let best_mean = ok.iter().copied().fold(f64::INFINITY, f64::min);
        let worst_mean = ok.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        root.draw(&Text::new(
            "rank by mean y",
            (bx - px(5), bt - px(18)),
            anchored(13, HPos::Left, VPos::Center),
        ))?;
        root.draw(&Text::new(
            if ok.is_empty() {
                "good".to_string()
            } else {
                format!("good ({})", fmt_g(best_mean))
            },
            (bx + px(24), bt + px(4)),
            anchored(12, HPos::Left, VPos::Center),
        ))?;
        root.draw(&Text::new(
            if ok.is_empty() {
                "poor".to_string()
            } else {
                format!("poor ({})", fmt_g(worst_mean))
            },
            (bx + px(24), bb - px(4)),
            anchored(12, HPos::Left, VPos::Center),
        ))?;
        let mut ly = bb + px(30);
        let legend = |text: String, ly: i32| {
            Text::new(
                text,
                (bx + px(30), ly),
                anchored(12, HPos::Left, VPos::Center),
            )
        };
        if input.best.is_some() {
            root.draw(&PathElement::new(
                vec![(bx - px(5), ly), (bx + px(22), ly)],
                BEST.stroke_width(sw(3)),
            ))?;
            root.draw(&legend("best by mean".into(), ly))?;
            ly += px(20);
        }
        if input.default.is_some() {
            root.draw(&DashedPathElement::new(
                vec![(bx - px(5), ly), (bx + px(22), ly)],
                px(6) as u32,
                px(3) as u32,
                BLACK.stroke_width(sw(2)),
            ))?;
            root.draw(&legend("default".into(), ly))?;
            ly += px(20);
        }
        let n_failed = means.iter().filter(|m| m.is_none()).count();
        if n_failed > 0 {
            root.draw(&DashedPathElement::new(
                vec![(bx - px(5), ly), (bx + px(22), ly)],
                px(5) as u32,
                px(3) as u32,
                RGBColor(150, 150, 150).stroke_width(sw(1)),
            ))?;
            root.draw(&legend(format!("all runs failed ({n_failed})"), ly))?;
            ly += px(20);
        }
        root.draw(&Text::new(
            format!("{} configurations", input.configurations.len()),
            (bx - px(5), ly + px(5)),
            anchored(12, HPos::Left, VPos::Center),
        ))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_run_from_poor_to_good() {
        assert_eq!(viridis(0.0), RGBColor(0x44, 0x01, 0x54));
        assert_eq!(viridis(1.0), RGBColor(0xfd, 0xe7, 0x25));
        // Good is dark, poor is light.
        let lum = |c: RGBColor| c.0 as u32 + c.1 as u32 + c.2 as u32;
        assert!(lum(quality_colour(1.0)) < lum(quality_colour(0.0)));
    }
}
