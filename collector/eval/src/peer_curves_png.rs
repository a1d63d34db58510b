//! Learners side by side (`sacnav-report peers`): held-out SR and SPL against training time
//! and against environment steps (a log axis: the learners collect from thousands to
//! millions of steps in the same hour), one colour per learner.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use sacnav_sim::render::write_rgb_png;

use crate::band_chart::band_color;
use crate::curve_png::CurvePngError;
use crate::peer_curve::{CurvePoint, PeerCurve};
use crate::plot_font::{PLOT_FONT_FAMILY, register_plot_font};

/// Width and height of the picture, pixels.
pub const PEER_CURVES_SIZE: (u32, u32) = (1400, 960);

/// Height of the legend's strip under the panels, pixels.
const LEGEND_STRIP: u32 = 60;

/// The colour of curve `i`.
fn curve_color(i: usize) -> RGBColor {
    let [r, g, b] = band_color(i);
    RGBColor(r, g, b)
}

fn draw_error(e: impl std::fmt::Display) -> CurvePngError {
    CurvePngError::Draw(e.to_string())
}

/// Draws the four panels of `curves` into the PNG at `path`.
///
/// # Errors
/// [`CurvePngError`] when no font is found, drawing fails or the file cannot be written.
pub fn write_peer_curves_png(curves: &[PeerCurve], path: &Path) -> Result<(), CurvePngError> {
    register_plot_font()?;
    let (w, h) = PEER_CURVES_SIZE;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        // The legend has a strip of its own under the panels, so it covers no curve.
        let (charts, strip) = root.split_vertically(h - LEGEND_STRIP);
        let panels = charts.split_evenly((2, 2));
        let sr = |p: &CurvePoint| p.sr;
        let spl = |p: &CurvePoint| p.spl;
        let minutes = |p: &CurvePoint| p.minutes;
        let log_steps = |p: &CurvePoint| (p.env_steps.max(1) as f64).log10();
        let specs: [(
            &str,
            &dyn Fn(&CurvePoint) -> f64,
            bool,
            &dyn Fn(&CurvePoint) -> f64,
        ); 4] = [
            ("held-out success rate", &minutes, false, &sr),
            ("held-out success rate", &log_steps, true, &sr),
            ("held-out SPL", &minutes, false, &spl),
            ("held-out SPL", &log_steps, true, &spl),
        ];
        for (panel, (caption, x, log, y)) in panels.iter().zip(specs) {
            draw_panel(panel, curves, caption, x, log, y)?;
        }
        draw_legend(&strip, curves)?;
        root.present().map_err(draw_error)?;
    }
    Ok(write_rgb_png(path, w as usize, h as usize, &rgb)?)
}

/// `10^v` as a short count: 1k, 30k, 1M.
fn steps_label(v: f64) -> String {
    let n = 10f64.powf(v);
    if n >= 1e6 {
        let m = format!("{:.1}", n / 1e6);
        format!("{}M", m.trim_end_matches(".0"))
    } else if n >= 1e3 {
        format!("{:.0}k", n / 1e3)
    } else {
        format!("{n:.0}")
    }
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    curves: &[PeerCurve],
    caption: &str,
    x: &dyn Fn(&CurvePoint) -> f64,
    log_steps: bool,
    y: &dyn Fn(&CurvePoint) -> f64,
) -> Result<(), CurvePngError> {
    let xs = curves.iter().flat_map(|c| c.points.iter().map(x));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let (x_lo, x_hi) = if !lo.is_finite() {
        (0.0, 1.0)
    } else if log_steps {
        (lo.floor(), hi.ceil().max(lo.floor() + 1.0))
    } else {
        (0.0, (hi * 1.02).max(1.0))
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (PLOT_FONT_FAMILY, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x_lo..x_hi, 0.0..1.0)
        .map_err(draw_error)?;
    let formatter = |v: &f64| {
        if log_steps {
            steps_label(*v)
        } else {
            format!("{v:.0}")
        }
    };
    chart
        .configure_mesh()
        .x_desc(if log_steps {
            "environment steps (log scale)"
        } else {
            "training time (minutes)"
        })
        .y_desc(caption)
        .x_label_formatter(&formatter)
        .x_labels(if log_steps {
            // One label a decade.
            (x_hi - x_lo) as usize + 1
        } else {
            10
        })
        .label_style((PLOT_FONT_FAMILY, 13))
        .draw()
        .map_err(draw_error)?;
    for (i, curve) in curves.iter().enumerate() {
        let color = curve_color(i);
        let style = color.stroke_width(2);
        let points: Vec<(f64, f64)> = curve.points.iter().map(|p| (x(p), y(p))).collect();
        chart
            .draw_series(LineSeries::new(points.iter().copied(), style))
            .map_err(draw_error)?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// One row of labels, each after a short line in its curve's colour, spread evenly over the
/// strip, three to a row.
fn draw_legend(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    curves: &[PeerCurve],
) -> Result<(), CurvePngError> {
    let (w, h) = area.dim_in_pixel();
    let per_row = curves.len().clamp(1, 3);
    let rows = curves.len().div_ceil(per_row).max(1);
    let cell_w = i32::try_from(w as usize / per_row).unwrap_or(i32::MAX);
    let row_h = i32::try_from(h as usize / rows).unwrap_or(i32::MAX);
    let font = (PLOT_FONT_FAMILY, 14).into_font();
    for (i, curve) in curves.iter().enumerate() {
        let color = curve_color(i);
        let (col, row) = ((i % per_row) as i32, (i / per_row) as i32);
        let (x, y) = (col * cell_w + 20, row * row_h + row_h / 2);
        area.draw(&PathElement::new(
            vec![(x, y), (x + 28, y)],
            color.stroke_width(3),
        ))
        .map_err(draw_error)?;
        area.draw(&Circle::new((x + 14, y), 4, color.filled()))
            .map_err(draw_error)?;
        area.draw(&Text::new(
            curve.label.clone(),
            (x + 36, y - 8),
            font.clone().color(&BLACK),
        ))
        .map_err(draw_error)?;
    }
    Ok(())
}
