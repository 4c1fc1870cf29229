//! SVG figures in the spirit of the paper's Figs. 5–13: for one scenario, the configuration
//! coordinates, ζ, u1 and the voltage over time, every case overlaid, a legend, axis labels
//! with the model file's units.
//!
//! Only plotters' SVG backend: text is written as SVG `<text>` elements, so no font files
//! are needed (the viewer picks a sans-serif font). Long runs are decimated to a min/max
//! envelope per pixel column, which keeps every peak and keeps the files small.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use idapbc_experiment::{System, Trajectory};

/// Why a figure was not written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Nothing to draw: no lines or panels, no finite value of a signal, no finite positive
    /// cost; the message names the figure and the signal.
    #[error("{0}")]
    NoData(String),
    /// plotters refused to draw (its message follows).
    #[error("drawing the figure: {0}")]
    Draw(String),
    /// The SVG file cannot be written.
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
}

type Result<T> = std::result::Result<T, FigureError>;

fn no_data(s: String) -> FigureError {
    FigureError::NoData(s)
}

fn written(path: &Path) -> impl Fn(DrawingAreaErrorKind<std::io::Error>) -> FigureError + '_ {
    move |e| FigureError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

use crate::text::{symbol, unit};

/// The panels of a system's figures: trajectory column and axis label with its unit.
pub fn panels(system: &System) -> Vec<(String, String)> {
    let mut p: Vec<(String, String)> = system.state[..2]
        .iter()
        .map(|q| {
            (
                q.to_string(),
                format!("{} [{}]", symbol(q), unit(system.unit(q))),
            )
        })
        .collect();
    p.push(("zeta".into(), format!("ζ [{}]", unit(system.unit("zeta")))));
    p.push(("u1".into(), format!("u1 [{}]", unit(system.unit("u1")))));
    p.push((
        "v".into(),
        format!("v (commanded) [{}]", unit(system.unit("v"))),
    ));
    p
}

/// Tableau 10: distinguishable, and readable by most colour-blind viewers.
const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// One line of a figure.
pub struct Line<'a> {
    pub label: String,
    pub traj: &'a Trajectory,
    /// Colour index; lines may share one (a CS3 pair).
    pub color: usize,
    pub dashed: bool,
}

const WIDTH: u32 = 1100;
const PANEL_H: u32 = 250;
const FONT: &str = "sans-serif";

fn color(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// The height of a title's line (font 20).
const TITLE_LINE: u32 = 26;

/// A title's lines: at most as many characters as fit the figure's width at font 20 (about
/// 10 px each, generously for the viewer's sans-serif).
fn title_lines(title: &str) -> Vec<String> {
    crate::text::wrap(title, (WIDTH as usize - 32) / 10)
}

fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    lines: &[String],
) -> Result<()> {
    for (i, line) in lines.iter().enumerate() {
        area.draw_text(
            line,
            &TextStyle::from((FONT, 20).into_font()).color(&BLACK),
            (16, 10 + (TITLE_LINE * i as u32) as i32),
        )
        .map_err(err)?;
    }
    Ok(())
}

/// Min/max per bucket, in time order: at most `2 buckets` points that keep every extremum.
pub fn decimate(t: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= 2 * buckets.max(1) {
        return t.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if lo >= hi {
            continue;
        }
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((t[a], y[a]));
        if c != a {
            out.push((t[c], y[c]));
        }
    }
    // Keep the exact end points.
    if out.last().map(|p| p.0) != Some(t[n - 1]) {
        out.push((t[n - 1], y[n - 1]));
    }
    out
}

/// A y range with 5 % margins; a flat signal gets ±1 (or ±10 % of its value).
fn y_range(lines: &[Line], col: &str) -> Result<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in lines {
        let y = l
            .traj
            .column(col)
            .ok_or_else(|| no_data(format!("no column {col} in the trajectory")))?;
        for &v in y {
            if !v.is_finite() {
                return Err(no_data(format!(
                    "{}: non-finite {col} in the trajectory, cannot plot",
                    l.label
                )));
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(no_data(format!("no data to plot for {col}")));
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let pad = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return Ok((lo - pad, hi + pad));
    }
    Ok((lo - 0.05 * span, hi + 0.05 * span))
}

/// Tick labels: short, no float noise (a tick within `1e-9 span` of 0 is 0).
fn tick(v: f64, span: f64) -> String {
    let a = v.abs();
    if a <= 1e-9 * span.abs() {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

/// A log axis's tick label: three significant digits below 1000 (`3.16`, `31.6`), the integer
/// above (`3162`), no float noise.
fn significant(x: f64) -> String {
    if !(1e-3..1e5).contains(&x.abs()) {
        return format!("{x:.1e}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn err<E: std::fmt::Display>(e: E) -> FigureError {
    FigureError::Draw(e.to_string())
}

/// Legend entries per row, from the longest label (the SVG text width is estimated).
fn legend_columns(lines: &[Line]) -> usize {
    let longest = lines
        .iter()
        .map(|l| l.label.chars().count())
        .max()
        .unwrap_or(1);
    let entry = 40 + 8 * longest as u32;
    ((WIDTH - 20) / entry.max(1)).clamp(1, 4) as usize
}

/// Writes the figure of one scenario to `path`.
pub fn scenario_figure(
    path: &Path,
    title: &str,
    panels: &[(String, String)],
    lines: &[Line],
) -> Result<()> {
    if lines.is_empty() {
        return Err(no_data(format!("{title}: nothing to plot")));
    }
    let t_end = lines
        .iter()
        .map(|l| l.traj.t.last().copied().unwrap_or(0.0))
        .fold(0.0, f64::max);
    if !(t_end > 0.0 && t_end.is_finite()) {
        return Err(no_data(format!("{title}: empty trajectories")));
    }
    let cols = legend_columns(lines);
    let rows = lines.len().div_ceil(cols) as u32;
    let title_lines = title_lines(title);
    let extra = TITLE_LINE * (title_lines.len() as u32 - 1);
    let header = 44 + extra + 24 * rows;
    let height = header + PANEL_H * panels.len() as u32;
    let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, body) = root.split_vertically(header);
    draw_title(&top, &title_lines)?;
    // Legend: a line sample and the label, `cols` entries per row.
    let col_w = (WIDTH as i32 - 32) / cols as i32;
    for (i, l) in lines.iter().enumerate() {
        let (r, c) = ((i / cols) as i32, (i % cols) as i32);
        let (x, y) = (16 + c * col_w, 48 + extra as i32 + r * 24);
        let style = color(l.color).stroke_width(3);
        if l.dashed {
            for k in 0..3 {
                top.draw(&PathElement::new(
                    vec![(x + 12 * k, y), (x + 12 * k + 7, y)],
                    style,
                ))
                .map_err(err)?;
            }
        } else {
            top.draw(&PathElement::new(vec![(x, y), (x + 31, y)], style))
                .map_err(err)?;
        }
        let text = TextStyle::from((FONT, 15).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        top.draw_text(&l.label, &text, (x + 40, y)).map_err(err)?;
    }
    let areas = body.split_evenly((panels.len(), 1));
    let buckets = (WIDTH as usize).saturating_sub(100);
    for (area, (col, ylabel)) in areas.iter().zip(panels) {
        let (col, ylabel) = (col.as_str(), ylabel.as_str());
        let (lo, hi) = y_range(lines, col)?;
        let mut chart = ChartBuilder::on(area)
            .margin_left(10)
            .margin_right(20)
            .margin_top(8)
            .margin_bottom(4)
            .x_label_area_size(42)
            .y_label_area_size(86)
            .build_cartesian_2d(0f64..t_end, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(ylabel)
            .x_label_formatter(&|v| tick(*v, t_end))
            .y_label_formatter(&|v| tick(*v, hi - lo))
            .x_labels(12)
            .y_labels(6)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 16))
            .bold_line_style(RGBColor(200, 200, 200).stroke_width(1))
            .light_line_style(RGBColor(242, 242, 242).stroke_width(1))
            .draw()
            .map_err(err)?;
        for l in lines {
            let y = l
                .traj
                .column(col)
                .ok_or_else(|| no_data(format!("no column {col} in the trajectory")))?;
            let pts = decimate(&l.traj.t, y, buckets);
            let style = color(l.color).stroke_width(2);
            if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(err)?;
            }
        }
    }
    root.present().map_err(written(path))?;
    Ok(())
}

/// The best cost against the number of evaluations (a tuning history), on a log scale.
pub fn history_figure(path: &Path, title: &str, points: &[(f64, f64)]) -> Result<()> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite() && p.1 > 0.0)
        .copied()
        .collect();
    if pts.is_empty() {
        return Err(no_data(format!(
            "{title}: no finite positive costs to plot"
        )));
    }
    let x_hi = pts.iter().map(|p| p.0).fold(1.0, f64::max);
    let (lo, hi) = pts.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let (lo, hi) = if hi / lo < 1.5 {
        (lo / 1.5, hi * 1.5)
    } else {
        (lo / 1.2, hi * 1.2)
    };
    let root = SVGBackend::new(path, (WIDTH, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 20))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(86)
        .build_cartesian_2d(0f64..x_hi, (lo..hi).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("evaluations (simulations)")
        .y_desc("best objective so far")
        .x_label_formatter(&|v| tick(*v, x_hi))
        .y_label_formatter(&|v| format!("{v:.3e}"))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 16))
        .bold_line_style(RGBColor(200, 200, 200).stroke_width(1))
        .light_line_style(RGBColor(242, 242, 242).stroke_width(1))
        .draw()
        .map_err(err)?;
    // A staircase: the best stays until the next improvement.
    let mut stairs = Vec::with_capacity(2 * pts.len());
    for w in pts.windows(2) {
        stairs.push(w[0]);
        stairs.push((w[1].0, w[0].1));
    }
    stairs.push(pts[pts.len() - 1]);
    chart
        .draw_series(LineSeries::new(stairs, color(0).stroke_width(2)))
        .map_err(err)?;
    root.present().map_err(written(path))?;
    Ok(())
}

/// One histogram panel: the values, a reference value drawn as a vertical line (e.g. the
/// nominal prediction), and the axis label.
pub struct Histogram<'a> {
    pub label: String,
    pub values: &'a [f64],
    pub reference: Option<f64>,
    /// Per value: drawn in red, stacked on the others (a Monte Carlo's runs that completed
    /// but did not settle). `None`: no value is.
    pub flagged: Option<&'a [bool]>,
}

/// Histograms stacked vertically, `bins` bins each, the counts on a log scale so that a bin
/// of one run shows beside a bin of a thousand; flagged values stacked in red.
pub fn histogram_figure(path: &Path, title: &str, panels: &[Histogram], bins: usize) -> Result<()> {
    if panels.is_empty() || bins == 0 {
        return Err(no_data(format!("{title}: nothing to plot")));
    }
    let title_lines = title_lines(title);
    let header = 44 + TITLE_LINE * (title_lines.len() as u32 - 1);
    let height = header + 260 * panels.len() as u32;
    let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, body) = root.split_vertically(header);
    draw_title(&top, &title_lines)?;
    for (area, h) in body.split_evenly((panels.len(), 1)).iter().zip(panels) {
        let vals: Vec<f64> = h.values.iter().copied().filter(|v| v.is_finite()).collect();
        if vals.is_empty() {
            return Err(no_data(format!("{title}: no finite values of {}", h.label)));
        }
        // Positive values over two decades or more (a Monte Carlo's max |v|) are binned by
        // their logarithm, so that the settled runs' spread is not one bin beside the
        // failures' tail.
        let log = log_bins(&vals, h.reference);
        let tx = |v: f64| if log { v.log10() } else { v };
        let vals: Vec<f64> = vals.into_iter().map(tx).collect();
        let reference = h.reference.filter(|r| r.is_finite()).map(tx);
        let (mut lo, mut hi) = vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if let Some(r) = reference {
            lo = lo.min(r);
            hi = hi.max(r);
        }
        if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
            let pad = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
            lo -= pad;
            hi += pad;
        }
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0u32; bins];
        let mut red = vec![0u32; bins];
        for (k, &v) in h.values.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let i = (((tx(v) - lo) / width) as usize).min(bins - 1);
            counts[i] += 1;
            if h.flagged.and_then(|f| f.get(k)).copied().unwrap_or(false) {
                red[i] += 1;
            }
        }
        let top_count = counts.iter().copied().max().unwrap_or(1).max(1);
        let (floor, ceil) = (0.7f64, f64::from(top_count) * 1.8);
        let mut chart = ChartBuilder::on(area)
            .margin_left(10)
            .margin_right(20)
            .margin_top(8)
            .margin_bottom(4)
            .x_label_area_size(42)
            .y_label_area_size(70)
            .build_cartesian_2d(lo..hi, (floor..ceil).log_scale())
            .map_err(err)?;
        let x_desc = if log {
            format!("{} (log bins)", h.label)
        } else {
            h.label.clone()
        };
        chart
            .configure_mesh()
            .x_desc(x_desc.as_str())
            .y_desc("runs (log)")
            .y_label_formatter(&|v| {
                if (v.log10() - v.log10().round()).abs() < 1e-9 {
                    format!("{}", v.round())
                } else {
                    String::new()
                }
            })
            .x_label_formatter(&|v| {
                if log {
                    significant(10f64.powf(*v))
                } else {
                    tick(*v, hi - lo)
                }
            })
            .x_labels(10)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 16))
            .bold_line_style(RGBColor(200, 200, 200).stroke_width(1))
            .light_line_style(RGBColor(242, 242, 242).stroke_width(1))
            .draw()
            .map_err(err)?;
        // The whole bin in red, then its unflagged part over it: red shows the flagged share.
        chart
            .draw_series(
                counts
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| c > 0)
                    .map(|(i, &c)| {
                        let x0 = lo + i as f64 * width;
                        Rectangle::new(
                            [(x0, floor), (x0 + width, f64::from(c))],
                            RGBColor(214, 39, 40).mix(0.8).filled(),
                        )
                    }),
            )
            .map_err(err)?;
        chart
            .draw_series(
                counts
                    .iter()
                    .zip(&red)
                    .enumerate()
                    .filter(|(_, (&c, &r))| c > r)
                    .map(|(i, (&c, &r))| {
                        let x0 = lo + i as f64 * width;
                        Rectangle::new(
                            [(x0, floor), (x0 + width, f64::from(c - r))],
                            color(0).mix(0.7).filled(),
                        )
                    }),
            )
            .map_err(err)?;
        if let Some(r) = reference {
            chart
                .draw_series(LineSeries::new(
                    vec![(r, floor), (r, ceil)],
                    color(3).stroke_width(2),
                ))
                .map_err(err)?;
        }
    }
    root.present().map_err(written(path))?;
    Ok(())
}

/// Whether a histogram's values are binned by their logarithm: all positive (the reference
/// too, if there is one) and spanning two decades or more.
fn log_bins(vals: &[f64], reference: Option<f64>) -> bool {
    let (lo, hi) = vals
        .iter()
        .chain(reference.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    lo > 0.0 && hi / lo >= 100.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_have_three_significant_digits() {
        assert_eq!(significant(10f64.powf(0.5)), "3.16");
        assert_eq!(significant(10f64.powf(1.5)), "31.6");
        assert_eq!(significant(10f64.powf(3.5)), "3162");
        assert_eq!(significant(10.0), "10");
        assert_eq!(significant(1e-16), "1.0e-16");
    }

    #[test]
    fn positive_values_over_two_decades_are_binned_by_their_logarithm() {
        assert!(log_bins(&[0.5, 3.0, 5000.0], None));
        assert!(!log_bins(&[0.5, 3.0, 40.0], None), "under two decades");
        assert!(
            !log_bins(&[0.0, 3.0, 5000.0], None),
            "a zero has no logarithm"
        );
        assert!(!log_bins(&[-31.0, 0.1, 31.0], None), "signed values");
        assert!(
            !log_bins(&[0.5, 5000.0], Some(-1.0)),
            "a negative reference"
        );
    }

    #[test]
    fn decimation_keeps_extrema_and_ends() {
        let t: Vec<f64> = (0..10_001).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| (7.0 * t).sin() + if (*t - 3.3).abs() < 1e-9 { 5.0 } else { 0.0 })
            .collect();
        let d = decimate(&t, &y, 500);
        assert!(d.len() <= 1002);
        assert_eq!(d[0], (0.0, y[0]));
        assert_eq!(d.last().copied(), Some((10.0, y[10_000])));
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(max, y.iter().copied().fold(f64::MIN, f64::max));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0, 1.0), "0");
        assert_eq!(tick(-1.4e-17, 0.2), "0");
        assert_eq!(tick(0.25, 1.0), "0.25");
        assert_eq!(tick(15.0, 30.0), "15");
        assert_eq!(tick(-0.00001, 1e-4), "-1.0e-5");
    }
}
