//! The four SVG plots of a run, drawn with `plotters`: progress, validation boxplot, parallel
//! coordinates and the severity plot.
//!
//! Each function returns the SVG text, so `write_all` can save it and inline the same text in
//! `report.html`. Failed evaluations are drawn as failures (red crosses, grey dashed lines),
//! never at a made-up value.

use super::ReportError;
use crate::analysis::best::Configuration;
use crate::analysis::stats::{Comparison, Decision, Dist, fmt_g};
use crate::analysis::validation::Samples;
use crate::plan::{Dimension, Plan, VarType};
use crate::transform::Transform;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{
    AsRangedCoord, DefaultFormatting, KeyPointHint, Ranged, ValueFormatter,
};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use statrs::distribution::{Continuous, Normal, StudentsT};

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

const FONT: &str = "sans-serif";
const GRID: RGBColor = RGBColor(225, 225, 225);
/// Minor grid lines: a shade lighter than the major ones, so they guide without competing.
const MINOR: RGBColor = RGBColor(242, 242, 242);
/// Values beyond this are drawn at it: an axis over [-1e308, 1e308] has no usable ticks (and
/// plotters' log axis never finishes choosing them).
const PLOT_LIMIT: f64 = 1e300;
const POINT: RGBColor = RGBColor(31, 119, 180);
const BEST: RGBColor = RGBColor(214, 39, 40);
const FAIL: RGBColor = RGBColor(200, 0, 0);
const TUNED: RGBColor = RGBColor(31, 119, 180);
const DEFAULT: RGBColor = RGBColor(255, 127, 14);
const SEV: RGBColor = RGBColor(44, 160, 44);
const OBSERVED: RGBColor = RGBColor(148, 103, 189);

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

fn render(w: u32, h: u32, draw: impl FnOnce(&Area) -> DrawResult) -> Result<String, ReportError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| ReportError::Invalid(format!("plot: {e}")))?;
        draw(&root).map_err(|e| ReportError::Invalid(format!("plot: {e}")))?;
        root.present()
            .map_err(|e| ReportError::Invalid(format!("plot: {e}")))?;
    }
    Ok(buf)
}

/// A font of `size` pixels (plotters shrinks the nominal size by 1.24² for SVG; undo that
/// partly so the labels read at the size asked for).
fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size as f64 * 1.24).into_font()).color(&BLACK)
}

fn anchored(size: u32, h: HPos, v: VPos) -> TextStyle<'static> {
    font(size).pos(Pos::new(h, v))
}

fn message(root: &Area, title: &str, text: &str) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    root.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, 30),
        anchored(20, HPos::Center, VPos::Center),
    ))?;
    root.draw(&Text::new(
        text.to_string(),
        (w as i32 / 2, h as i32 / 2),
        anchored(16, HPos::Center, VPos::Center),
    ))?;
    Ok(())
}

/// Whether values are better read on a log axis: all positive and spanning > 1.5 decades.
fn wants_log(values: &[f64]) -> bool {
    let (lo, hi) = min_max(values);
    lo > 0.0 && hi / lo > 30.0
}

fn min_max(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

/// A padded linear range that is never empty.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let (lo, hi) = (lo.max(-PLOT_LIMIT), hi.min(PLOT_LIMIT));
    let span = hi - lo;
    let pad = if span > 0.0 {
        span * frac
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - pad, hi + pad)
}

// ─── progress ────────────────────────────────────────────────────────────────────────────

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

/// An axis with the ticks chosen here: plotters labels too few on a log axis, and would draw
/// ticks above a panel's head room that have no label.
struct Ticked<R: Ranged<ValueType = f64>> {
    inner: R,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Ticked<R> {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }

    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

fn ticked<R>(range: R, bold: Vec<f64>, light: Vec<f64>) -> Ticked<R::CoordDescType>
where
    R: AsRangedCoord<Value = f64>,
    R::CoordDescType: Ranged<ValueType = f64>,
{
    Ticked {
        inner: range.into(),
        bold,
        light,
    }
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
    let x = 8;
    for (i, (mark, text)) in entries.iter().enumerate() {
        let y = top + 24 * i as i32;
        match mark {
            Mark::Box(c) => {
                area.draw(&Rectangle::new([(x, y - 6), (x + 20, y + 6)], c.filled()))?
            }
            Mark::Dashed(c, w) => area.draw(&DashedPathElement::new(
                vec![(x, y), (x + 20, y)],
                4,
                3,
                c.stroke_width(*w),
            ))?,
            Mark::Line(c, w) => area.draw(&PathElement::new(
                vec![(x, y), (x + 20, y)],
                c.stroke_width(*w),
            ))?,
            Mark::Dot(c) => area.draw(&Circle::new((x + 10, y), 3, c.filled()))?,
            Mark::Cross(c) => area.draw(&Cross::new((x + 10, y), 5, c.stroke_width(2)))?,
        }
        area.draw(&Text::new(
            text.clone(),
            (x + 28, y),
            anchored(13, HPos::Left, VPos::Center),
        ))?;
    }
    Ok(())
}

/// Ticks of a log axis over [lo, hi], 0 < lo < hi: labelled ones at 1, 2 and 5 × 10^k (at
/// every multiple when that gives fewer than three; at powers of ten, thinned, over many
/// decades), minor grid lines at the other multiples.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    // Decades of f64 only (a subnormal `lo` rounded to 0 must not make the loop endless).
    let (a, b) = (
        (lo.log10().floor() as i32).max(-330),
        (hi.log10().ceil() as i32).min(310),
    );
    let mut all: Vec<(u32, f64)> = Vec::new();
    for e in a..=b {
        for m in 1..=9u32 {
            let v = f64::from(m) * 10f64.powi(e);
            if v >= lo && v <= hi {
                all.push((m, v));
            }
        }
    }
    let pick = |keep: &[u32]| -> Vec<f64> {
        all.iter()
            .filter(|(m, _)| keep.contains(m))
            .map(|&(_, v)| v)
            .collect()
    };
    let mut bold = pick(&[1, 2, 5]);
    if bold.len() < 3 {
        bold = pick(&[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    }
    if bold.len() > 12 {
        let powers = pick(&[1]);
        let step = powers.len().div_ceil(8).max(1);
        bold = powers.into_iter().step_by(step).collect();
    }
    let light = if all.len() > 200 {
        Vec::new()
    } else {
        all.iter()
            .map(|&(_, v)| v)
            .filter(|v| !bold.contains(v))
            .collect()
    };
    (bold, light)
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
    let (plot, side) = root.split_horizontally(w as i32 - LEGEND_WIDTH);
    let mut legend: Vec<(Mark, String)> = Vec::new();
    let mut chart = ChartBuilder::on(&plot)
        .caption(title, font(20))
        .margin(15)
        .margin_right(5)
        .x_label_area_size(45)
        .y_label_area_size(75)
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
        .light_line_style(MINOR)
        .bold_line_style(GRID)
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
                6,
                4,
                RGBColor(90, 90, 90).stroke_width(1),
            ))?;
            legend.push((
                Mark::Dashed(RGBColor(90, 90, 90).into(), 1),
                "best of the initial design".into(),
            ));
        }
    }
    chart.draw_series(steps.iter().filter_map(|s| {
        s.y.map(|y| Circle::new((s.k as f64, y), 3, POINT.mix(0.7).filled()))
    }))?;
    legend.push((Mark::Dot(POINT.into()), "evaluation".into()));
    let mut best = f64::INFINITY;
    let mut path: Vec<(f64, f64)> = Vec::new();
    for s in steps {
        if let Some(y) = s.y
            && y < best
        {
            if best.is_finite() {
                path.push((s.k as f64, best));
            }
            best = y;
            path.push((s.k as f64, y));
        }
    }
    if let Some(&(_, last)) = path.last() {
        path.push((steps.len() as f64, last));
    }
    chart.draw_series(LineSeries::new(path, BEST.stroke_width(2)))?;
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
                .map(|&k| Cross::new((k as f64, top), 5, FAIL.stroke_width(2))),
        )?;
        legend.push((
            Mark::Cross(FAIL.into()),
            format!("failed evaluation ({}; no value)", failed.len()),
        ));
    }
    side_legend(&side, 60, &legend)?;
    Ok(())
}

// ─── validation boxplot ──────────────────────────────────────────────────────────────────

/// R's default quantile (type 7): linear interpolation between order statistics.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let i = h.floor() as usize;
    let f = h - i as f64;
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

/// Tukey's box: quartiles, whiskers to the most extreme values within 1.5 IQR, outliers.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub low: f64,
    pub high: f64,
    pub outliers: Vec<f64>,
    pub mean: f64,
}

pub fn box_stats(values: &[f64]) -> Option<BoxStats> {
    if values.is_empty() {
        return None;
    }
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let (q1, median, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
    let iqr = q3 - q1;
    let (fence_lo, fence_hi) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside: Vec<f64> = s
        .iter()
        .copied()
        .filter(|v| *v >= fence_lo && *v <= fence_hi)
        .collect();
    Some(BoxStats {
        q1,
        median,
        q3,
        low: inside.first().copied().unwrap_or(q1),
        high: inside.last().copied().unwrap_or(q3),
        outliers: s
            .iter()
            .copied()
            .filter(|v| *v < fence_lo || *v > fence_hi)
            .collect(),
        mean: s.iter().sum::<f64>() / s.len() as f64,
    })
}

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
            .margin(15)
            .x_label_area_size(75)
            .y_label_area_size(75)
            .build_cartesian_2d(-0.6f64..1.6f64, lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(MINOR)
            .bold_line_style(GRID)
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
                    RGBColor(150, 150, 150).mix(0.5),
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
            chart.draw_series(std::iter::once(Rectangle::new(
                [(c - w, b.q1), (c + w, b.q3)],
                colour.stroke_width(2),
            )))?;
            let line = |pts: Vec<(f64, f64)>, width: u32| {
                PathElement::new(pts, colour.stroke_width(width))
            };
            chart.draw_series([
                line(vec![(c - w, b.median), (c + w, b.median)], 3),
                line(vec![(c, b.q3), (c, b.high)], 1),
                line(vec![(c, b.q1), (c, b.low)], 1),
                line(vec![(c - w / 2.0, b.high), (c + w / 2.0, b.high)], 1),
                line(vec![(c - w / 2.0, b.low), (c + w / 2.0, b.low)], 1),
            ])?;
            chart.draw_series(arm.iter().enumerate().filter_map(|(i, v)| {
                v.map(|y| Circle::new((c + jitter(i), y), 4, colour.mix(0.8).filled()))
            }))?;
            chart.draw_series(
                b.outliers
                    .iter()
                    .map(|&y| Circle::new((c, y), 6, BLACK.stroke_width(1))),
            )?;
            let (mx, my) = chart.backend_coord(&(c, b.mean));
            root.draw(&Polygon::new(
                vec![(mx, my - 7), (mx + 7, my), (mx, my + 7), (mx - 7, my)],
                WHITE.filled(),
            ))?;
            root.draw(&PathElement::new(
                vec![
                    (mx, my - 7),
                    (mx + 7, my),
                    (mx, my + 7),
                    (mx - 7, my),
                    (mx, my - 7),
                ],
                BLACK.stroke_width(2),
            ))?;
        }
        // Category labels under the boxes (the x axis has no numeric meaning).
        for (pos, label) in labels.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(pos as f64, lo));
            root.draw(&Text::new(
                label.clone(),
                (px, py + 18),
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
                (w as i32 / 2, h as i32 - 30 + 16 * i as i32),
                anchored(11, HPos::Center, VPos::Center).color(&RGBColor(80, 80, 80)),
            ))?;
        }
        Ok(())
    })
}

// ─── parallel coordinates ────────────────────────────────────────────────────────────────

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

/// "Nice" ticks (1, 2, 5 × 10^k steps) covering [lo, hi].
fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| (hi - lo) / s <= target as f64)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|i| i as f64 * step).collect()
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

/// Exponents in [lo, hi] of a log10 axis: the integers, or log10 of 1, 2, 5 × 10^k (of every
/// multiple, if need be) where fewer than three integers fall inside.
fn decade_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let whole = integer_ticks(lo, hi);
    if whole.len() >= 3 || !(lo.is_finite() && hi.is_finite()) || hi - lo > 600.0 {
        return whole;
    }
    log_ticks(10f64.powf(lo), 10f64.powf(hi))
        .0
        .into_iter()
        .map(f64::log10)
        .filter(|e| *e >= lo - 1e-12 && *e <= hi + 1e-12)
        .collect()
}

/// Integer exponents in [lo, hi], thinned to at most 7.
fn integer_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.ceil() as i64, hi.floor() as i64);
    if b < a {
        return vec![];
    }
    let step = ((b - a) / 6 + 1).max(1);
    (a..=b).step_by(step as usize).map(|v| v as f64).collect()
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
        let (left, right, top, bottom) = (70i32, 230i32, 95i32, 60i32);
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
            (w / 2 - right / 2 + 40, 22),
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
                    6,
                    4,
                    RGBColor(150, 150, 150).stroke_width(1),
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
                    .stroke_width(if q > 0.9 { 2 } else { 1 }),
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
                8,
                5,
                BLACK.stroke_width(2),
            ))?;
        }
        if let Some(b) = input.best {
            let m = input
                .configurations
                .iter()
                .find(|c| c.x == b)
                .and_then(|c| c.mean());
            root.draw(&PathElement::new(line_of(b, m), BEST.stroke_width(3)))?;
        }
        // Axes on top of the lines.
        for (i, a) in axes.iter().enumerate() {
            let x = ax_x(i);
            root.draw(&PathElement::new(
                vec![(x, ax_y(0.0)), (x, ax_y(1.0))],
                BLACK.stroke_width(1),
            ))?;
            root.draw(&Text::new(
                a.name.clone(),
                (x, top - 38),
                anchored(15, HPos::Center, VPos::Center),
            ))?;
            if !a.log_note.is_empty() {
                root.draw(&Text::new(
                    format!("({} axis)", a.log_note),
                    (x, top - 20),
                    anchored(11, HPos::Center, VPos::Center).color(&RGBColor(90, 90, 90)),
                ))?;
            }
            for (p, label) in &a.ticks {
                let y = ax_y(*p);
                root.draw(&PathElement::new(vec![(x - 4, y), (x, y)], BLACK))?;
                let style = anchored(12, HPos::Right, VPos::Center);
                // White halo so labels stay readable over the lines.
                let tw = (label.chars().count() as i32) * 7 + 4;
                root.draw(&Rectangle::new(
                    [(x - 7 - tw, y - 8), (x - 5, y + 8)],
                    WHITE.mix(0.8).filled(),
                ))?;
                root.draw(&Text::new(label.clone(), (x - 7, y), style))?;
            }
        }
        // Colour bar and legend on the right.
        let bx = w - right + 45;
        let (bt, bb) = (top, top + (span_y * 0.55) as i32);
        let steps = 60;
        for s in 0..steps {
            let g0 = s as f64 / steps as f64;
            let y0 = bb - ((bb - bt) as f64 * g0) as i32;
            let y1 = bb - ((bb - bt) as f64 * (g0 + 1.0 / steps as f64)) as i32;
            root.draw(&Rectangle::new(
                [(bx, y1), (bx + 18, y0)],
                quality_colour(g0).filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(bx, bt), (bx + 18, bb)],
            BLACK.stroke_width(1),
        ))?;
        let best_mean = ok.iter().copied().fold(f64::INFINITY, f64::min);
        let worst_mean = ok.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        root.draw(&Text::new(
            "rank by mean y",
            (bx - 5, bt - 18),
            anchored(13, HPos::Left, VPos::Center),
        ))?;
        root.draw(&Text::new(
            if ok.is_empty() {
                "good".to_string()
            } else {
                format!("good ({})", fmt_g(best_mean))
            },
            (bx + 24, bt + 4),
            anchored(12, HPos::Left, VPos::Center),
        ))?;
        root.draw(&Text::new(
            if ok.is_empty() {
                "poor".to_string()
            } else {
                format!("poor ({})", fmt_g(worst_mean))
            },
            (bx + 24, bb - 4),
            anchored(12, HPos::Left, VPos::Center),
        ))?;
        let mut ly = bb + 30;
        let legend = |text: String, ly: i32| {
            Text::new(text, (bx + 30, ly), anchored(12, HPos::Left, VPos::Center))
        };
        if input.best.is_some() {
            root.draw(&PathElement::new(
                vec![(bx - 5, ly), (bx + 22, ly)],
                BEST.stroke_width(3),
            ))?;
            root.draw(&legend("best by mean".into(), ly))?;
            ly += 20;
        }
        if input.default.is_some() {
            root.draw(&DashedPathElement::new(
                vec![(bx - 5, ly), (bx + 22, ly)],
                6,
                3,
                BLACK.stroke_width(2),
            ))?;
            root.draw(&legend("default".into(), ly))?;
            ly += 20;
        }
        let n_failed = means.iter().filter(|m| m.is_none()).count();
        if n_failed > 0 {
            root.draw(&DashedPathElement::new(
                vec![(bx - 5, ly), (bx + 22, ly)],
                5,
                3,
                RGBColor(150, 150, 150),
            ))?;
            root.draw(&legend(format!("all runs failed ({n_failed})"), ly))?;
            ly += 20;
        }
        root.draw(&Text::new(
            format!("{} configurations", input.configurations.len()),
            (bx - 5, ly + 5),
            anchored(12, HPos::Left, VPos::Center),
        ))?;
        Ok(())
    })
}

// ─── severity ────────────────────────────────────────────────────────────────────────────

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
            (550, 20),
            anchored(19, HPos::Center, VPos::Center),
        ))?;
        let body = root.margin(35, 0, 0, 0);
        let (left, right) = body.split_horizontally(550);
        let delta = c.delta;
        let density = |x: f64, mu: f64| -> f64 {
            let z = (x - mu) / se;
            match t.dist {
                Dist::Z => Normal::new(0.0, 1.0).map(|n| n.pdf(z)).unwrap_or(0.0) / se,
                Dist::T => {
                    StudentsT::new(0.0, 1.0, t.df)
                        .map(|d| d.pdf(z))
                        .unwrap_or(0.0)
                        / se
                }
            }
        };
        // ── left panel
        let focus = [0.0, c.mean_diff, c.cutoff, delta.unwrap_or(0.0)];
        let (flo, fhi) = min_max(&focus);
        let (xlo, xhi) = (flo - 3.5 * se, fhi + 3.5 * se);
        let peak = density(0.0, 0.0);
        // Head room above the curves for the legend; ticks above the peak are not labelled.
        let ymax = peak * 1.75;
        let mut chart = ChartBuilder::on(&left)
            .caption("error, power and severity at the observed mean", font(14))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(
                xlo..xhi,
                ticked(0.0..ymax, nice_ticks(0.0, peak * 1.05, 5), Vec::new()),
            )?;
        chart
            .configure_mesh()
            .light_line_style(MINOR)
            .bold_line_style(GRID)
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
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], SEV.mix(0.4).filled())
                });
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                area(c.cutoff.max(xlo), xhi, 0.0),
                RED.mix(0.55).filled(),
            )))?
            .label(format!("type I error α = {}", fmt_g(c.alpha)))
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 18, y + 6)], RED.mix(0.55).filled()));
        if let (Some(d), Some(p)) = (delta, c.power) {
            let start = c.cutoff.max(xlo);
            let hatch: Vec<PathElement<(f64, f64)>> = grid(start, xhi)
                .into_iter()
                .step_by(6)
                .map(|x| PathElement::new(vec![(x, 0.0), (x, density(x, d))], TUNED.mix(0.6)))
                .collect();
            chart
                .draw_series(hatch)?
                .label(format!("power at Δ = {}: {}", fmt_g(d), fmt_g(p)))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x + 3, y - 6), (x + 3, y + 6)], TUNED.stroke_width(2))
                });
        }
        let xs = grid(xlo, xhi);
        chart
            .draw_series(LineSeries::new(
                xs.iter().map(|&x| (x, density(x, 0.0))),
                BLACK.stroke_width(2),
            ))?
            .label("x̄ under H0: μ = 0")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        if let Some(d) = delta {
            chart
                .draw_series(LineSeries::new(
                    xs.iter().map(|&x| (x, density(x, d))),
                    TUNED.stroke_width(2),
                ))?
                .label(format!("x̄ under μ = Δ = {}", fmt_g(d)))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], TUNED.stroke_width(2))
                });
        }
        chart
            .draw_series(DashedLineSeries::new(
                vec![(c.cutoff, 0.0), (c.cutoff, peak * 1.1)],
                6,
                4,
                RED.stroke_width(2),
            ))?
            .label(format!("cut-off c = {}", fmt_g(c.cutoff)))
            .legend(|(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 18, y)], 4, 2, RED.stroke_width(2))
            });
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(c.mean_diff, 0.0), (c.mean_diff, peak * 1.1)],
                OBSERVED.stroke_width(3),
            )))?
            .label(format!("observed x̄ = {}", fmt_g(c.mean_diff)))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], OBSERVED.stroke_width(3)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(11))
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
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(
                mlo..mhi,
                ticked(0.0..1.45, vec![0.0, 0.25, 0.5, 0.75, 1.0], Vec::new()),
            )?;
        chart
            .configure_mesh()
            .light_line_style(MINOR)
            .bold_line_style(GRID)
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
                SEV.stroke_width(3),
            ))?
            .label(format!("severity of \"{claim}\""))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], SEV.stroke_width(3)));
        chart
            .draw_series(DashedLineSeries::new(
                ms.iter().map(|&m| (m, t.power_at(m))),
                6,
                4,
                TUNED.stroke_width(2),
            ))?
            .label("power of the test at μ'")
            .legend(|(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 18, y)], 4, 2, TUNED.stroke_width(2))
            });
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(c.mean_diff, 0.0), (c.mean_diff, 1.05)],
                OBSERVED.stroke_width(2),
            )))?
            .label(format!("observed x̄ = {}", fmt_g(c.mean_diff)))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], OBSERVED.stroke_width(2)));
        chart.draw_series(DashedLineSeries::new(
            vec![(mlo, 0.5), (mhi, 0.5)],
            3,
            3,
            RGBColor(150, 150, 150).into(),
        ))?;
        if let (Some(d), Some(s)) = (delta, c.severity) {
            chart
                .draw_series(std::iter::once(Circle::new((d, s), 6, SEV.filled())))?
                .label(format!("Δ = {}: severity {}", fmt_g(d), fmt_g(s)))
                .legend(|(x, y)| Circle::new((x + 9, y), 5, SEV.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(11))
            .draw()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_r_type_7() {
        // R: quantile(c(1, 2, 4, 8, 100), c(.25, .5, .75)) → 2, 4, 8
        let b = box_stats(&[8.0, 1.0, 100.0, 2.0, 4.0]).unwrap();
        assert_eq!((b.q1, b.median, b.q3), (2.0, 4.0, 8.0));
        assert_eq!(b.outliers, vec![100.0]);
        assert_eq!((b.low, b.high), (1.0, 8.0));
        // R: quantile(1:4, .25) → 1.75
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.25), 1.75);
    }

    #[test]
    fn log_axes_get_enough_labelled_ticks() {
        // 0.25 … 1: 0.3, 0.4, … (every multiple), not just 1.
        let (bold, _) = log_ticks(0.25, 1.0);
        assert!(bold.len() >= 3, "{bold:?}");
        assert!(bold.iter().all(|v| (0.25..=1.0).contains(v)));
        // 0.16 … 160: 1, 2, 5 × 10^k.
        let (bold, light) = log_ticks(0.16, 160.0);
        assert_eq!(bold.len(), 9, "{bold:?}");
        assert!(light.contains(&3.0) && !light.contains(&2.0));
        // Hundreds of decades, or a subnormal end: few ticks, quickly.
        let (bold, _) = log_ticks(1e-300, 1e300);
        assert!(bold.len() <= 10, "{bold:?}");
        let (bold, _) = log_ticks(0.0, 10.0);
        assert!(bold.len() <= 12, "{bold:?}");
        let e = decade_ticks(-0.6, 0.0);
        assert!(e.len() >= 3, "{e:?}");
    }

    #[test]
    fn nice_ticks_cover_the_range() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        assert_eq!(
            nice_ticks(8.0, 256.0, 5),
            vec![50.0, 100.0, 150.0, 200.0, 250.0]
        );
        assert_eq!(
            integer_ticks(-5.0, -1.0),
            vec![-5.0, -4.0, -3.0, -2.0, -1.0]
        );
    }

    #[test]
    fn colours_run_from_poor_to_good() {
        assert_eq!(viridis(0.0), RGBColor(0x44, 0x01, 0x54));
        assert_eq!(viridis(1.0), RGBColor(0xfd, 0xe7, 0x25));
        // Good is dark, poor is light.
        let lum = |c: RGBColor| c.0 as u32 + c.1 as u32 + c.2 as u32;
        assert!(lum(quality_colour(1.0)) < lum(quality_colour(0.0)));
    }
}
