//! The learning curve of a training run, drawn with the plotting crate into a PNG.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use sacnav_sim::home::HomePngError;
use sacnav_sim::render::write_rgb_png;

use crate::held_out::HeldOutPoint;
use crate::plot_font::{PLOT_FONT_FAMILY, PlotFontError, register_plot_font};
use crate::train_progress::{ProgressSample, run_start_unix_s};

/// Width and height of the picture, pixels.
pub const CURVE_SIZE: (u32, u32) = (1200, 800);

/// The colour of the held-out success rate, RGB.
pub const HELD_OUT_SR_COLOR: [u8; 3] = [31, 119, 180];
/// The colour of the held-out SPL.
pub const HELD_OUT_SPL_COLOR: [u8; 3] = [44, 160, 44];
/// The colour of the collectors' recent success rate and return.
pub const COLLECTORS_COLOR: [u8; 3] = [255, 127, 14];

fn color([r, g, b]: [u8; 3]) -> RGBColor {
    RGBColor(r, g, b)
}

/// Why the curve could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum CurvePngError {
    /// No font to label it with.
    #[error(transparent)]
    Font(#[from] PlotFontError),
    /// The plotting crate failed.
    #[error("drawing the curve: {0}")]
    Draw(String),
    /// The picture could not be encoded or written.
    #[error(transparent)]
    Png(#[from] HomePngError),
}

fn draw_error(e: impl std::fmt::Display) -> CurvePngError {
    CurvePngError::Draw(e.to_string())
}

/// One panel's x axis.
#[derive(Clone, Copy)]
enum XAxis {
    /// Environment steps, millions.
    Steps,
    /// Wall time since the run's first sample, minutes.
    Minutes,
}

/// Draws `curve.png` at `path`: on the left against environment steps, on the right against
/// wall time, the held-out success rate and SPL (`held_out`) with the collectors' recent
/// success rate above, and the collectors' recent mean return below (`progress`, from the
/// first sample with an episode ended).
pub fn write_curve_png(
    progress: &[ProgressSample],
    held_out: &[HeldOutPoint],
    path: &Path,
) -> Result<(), CurvePngError> {
    register_plot_font()?;
    let (w, h) = CURVE_SIZE;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let t0 = run_start_unix_s(
            progress
                .iter()
                .map(|p| p.unix_s)
                .chain(held_out.iter().map(|p| p.unix_s)),
        );
        let panels = root.split_evenly((2, 2));
        for (panel, (axis, rates)) in panels.iter().zip([
            (XAxis::Steps, true),
            (XAxis::Minutes, true),
            (XAxis::Steps, false),
            (XAxis::Minutes, false),
        ]) {
            let x_of = |frames: u64, unix_s: f64| match axis {
                XAxis::Steps => frames as f64 / 1e6,
                XAxis::Minutes => (unix_s - t0) / 60.0,
            };
            // Before the first episode ends, the recent success and return are not defined.
            let collectors: Vec<(f64, f64)> = progress
                .iter()
                .filter(|p| p.episodes > 0)
                .map(|p| {
                    let y = if rates {
                        p.recent_success_rate
                    } else {
                        p.recent_mean_return
                    };
                    (x_of(p.frames, p.unix_s), y)
                })
                .collect();
            if rates {
                let sr: Vec<(f64, f64)> = held_out
                    .iter()
                    .map(|p| (x_of(p.frames, p.unix_s), p.sr))
                    .collect();
                let spl: Vec<(f64, f64)> = held_out
                    .iter()
                    .map(|p| (x_of(p.frames, p.unix_s), p.spl))
                    .collect();
                draw_rates(panel, axis, &collectors, &sr, &spl)?;
            } else {
                draw_returns(panel, axis, &collectors)?;
            }
        }
        root.present().map_err(draw_error)?;
    }
    Ok(write_rgb_png(path, w as usize, h as usize, &rgb)?)
}

fn x_label(axis: XAxis) -> &'static str {
    match axis {
        XAxis::Steps => "environment steps (millions)",
        XAxis::Minutes => "wall time (minutes)",
    }
}

fn x_max<'a>(series: impl IntoIterator<Item = &'a [(f64, f64)]>) -> f64 {
    let m = series
        .into_iter()
        .flat_map(|s| s.iter().map(|p| p.0))
        .fold(0.0, f64::max);
    if m > 0.0 { m * 1.02 } else { 1.0 }
}

/// A panel's chart: its caption, x axis from 0 to `x_max`, y axis over `y`, and the grid.
fn chart_on<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    caption: &str,
    axis: XAxis,
    x_max: f64,
    (y_lo, y_hi): (f64, f64),
    y_desc: &str,
) -> Result<
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    CurvePngError,
> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (PLOT_FONT_FAMILY, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..x_max, y_lo..y_hi)
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc(x_label(axis))
        .y_desc(y_desc)
        .label_style((PLOT_FONT_FAMILY, 13))
        .draw()
        .map_err(draw_error)?;
    Ok(chart)
}

fn draw_rates(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    axis: XAxis,
    collectors: &[(f64, f64)],
    sr: &[(f64, f64)],
    spl: &[(f64, f64)],
) -> Result<(), CurvePngError> {
    let xm = x_max([collectors, sr, spl]);
    let mut chart = chart_on(area, "success", axis, xm, (0.0, 1.0), "rate")?;
    for (points, color_of, name, marked) in [
        (
            collectors,
            COLLECTORS_COLOR,
            "collectors: success of the last 100 episodes",
            false,
        ),
        (sr, HELD_OUT_SR_COLOR, "held-out success rate", true),
        (spl, HELD_OUT_SPL_COLOR, "held-out SPL", true),
    ] {
        let color = color(color_of);
        let style = color.stroke_width(2);
        chart
            .draw_series(LineSeries::new(points.iter().copied(), style))
            .map_err(draw_error)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        if marked {
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(draw_error)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((PLOT_FONT_FAMILY, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(draw_error)?;
    Ok(())
}

fn draw_returns(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    axis: XAxis,
    collectors: &[(f64, f64)],
) -> Result<(), CurvePngError> {
    let xm = x_max([collectors]);
    let (lo, hi) = collectors
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (-1.0, 1.0)
    };
    let mut chart = chart_on(
        area,
        "collection episodes' return",
        axis,
        xm,
        (lo, hi),
        "mean return, last 100 episodes",
    )?;
    chart
        .draw_series(LineSeries::new(
            collectors.iter().copied(),
            color(COLLECTORS_COLOR).stroke_width(2),
        ))
        .map_err(draw_error)?;
    Ok(())
}
