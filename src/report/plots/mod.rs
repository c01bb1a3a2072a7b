//! The four SVG plots of a run, drawn with `plotters`: progress (`progress.rs`), validation
//! boxplot (`boxplot.rs`), parallel coordinates (`parallel.rs`) and the severity plot
//! (`severity.rs`); axis ticks in `axes.rs`. The statistics they show are computed in
//! `crate::analysis`.
//!
//! Each function returns the SVG text, so `write_all` can save it and inline the same text in
//! `report.html`. Failed evaluations are drawn as failures (red crosses, grey dashed lines),
//! never at a made-up value.
//!
//! plotters places everything on whole pixels, which stair-steps curves and stripes fills.
//! So every plot is drawn [`SCALE`] times larger than it is shown, and the SVG's `width` and
//! `height` give the display size while its `viewBox` keeps the drawing's: coordinates land on
//! quarter pixels of the display. Sizes in this module's code are display pixels; `px` and
//! `sw` scale them.

mod axes;
mod boxplot;
mod parallel;
mod progress;
mod severity;

pub use boxplot::validation_boxplot;
pub use parallel::{ParallelInput, parallel_coordinates};
pub use progress::{Step, progress};
pub use severity::severity;

use super::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// How many drawing units make one display pixel.
pub const SCALE: i32 = 4;

/// `v` display pixels in drawing units.
const fn px(v: i32) -> i32 {
    v * SCALE
}

/// A stroke of `w` display pixels.
const fn sw(w: u32) -> u32 {
    w * SCALE as u32
}

const FONT: &str = "sans-serif";
const GRID: RGBColor = RGBColor(225, 225, 225);
/// Minor grid lines: a shade lighter than the major ones, so they guide without competing.
const MINOR: RGBColor = RGBColor(244, 244, 244);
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

/// Draws a `w` × `h` (display pixels) plot at [`SCALE`] times the size and returns its SVG,
/// shown at `w` × `h`.
fn render(w: u32, h: u32, draw: impl FnOnce(&Area) -> DrawResult) -> Result<String, ReportError> {
    let (dw, dh) = (w * SCALE as u32, h * SCALE as u32);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (dw, dh)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| ReportError::Invalid(format!("plot: {e}")))?;
        draw(&root).map_err(|e| ReportError::Invalid(format!("plot: {e}")))?;
        root.present()
            .map_err(|e| ReportError::Invalid(format!("plot: {e}")))?;
    }
    let drawn = format!(r#"<svg width="{dw}" height="{dh}" "#);
    if !buf.starts_with(&drawn) {
        return Err(ReportError::Invalid(
            "plot: unexpected SVG header from plotters".into(),
        ));
    }
    // plotters writes no stroke width on rectangles: give outlined ones one display pixel.
    let mut out = String::with_capacity(buf.len() + 64);
    out.push_str(&format!(r#"<svg width="{w}" height="{h}" "#));
    for line in buf[drawn.len()..].split_inclusive('\n') {
        match line.strip_prefix("<rect ") {
            Some(rest) if !line.contains(r#"stroke="none""#) => {
                out.push_str(&format!(r#"<rect stroke-width="{SCALE}" {rest}"#))
            }
            _ => out.push_str(line),
        }
    }
    Ok(out)
}

/// A font of `size` display pixels (plotters shrinks the nominal size by 1.24² for SVG; undo
/// that partly so the labels read at the size asked for).
fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, f64::from(size * SCALE as u32) * 1.24).into_font()).color(&BLACK)
}

fn anchored(size: u32, h: HPos, v: VPos) -> TextStyle<'static> {
    font(size).pos(Pos::new(h, v))
}

fn message(root: &Area, title: &str, text: &str) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    root.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, px(30)),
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
