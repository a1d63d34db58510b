//! A chart of lines, each with a band around it (an interval, a spread over seeds), drawn
//! with the plotting crate into a PNG: a study's learning curves and its SPL by distance.

use std::path::Path;

use plotters::prelude::*;
use sacnav_sim::render::write_rgb_png;

use crate::curve_png::CurvePngError;
use crate::plot_font::{PLOT_FONT_FAMILY, register_plot_font};

/// Width and height of the picture, pixels.
pub const BAND_CHART_SIZE: (u32, u32) = (1200, 800);

/// One point of a line: x, the line's value and its band's ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// Where on the x axis.
    pub x: f64,
    /// The line's value.
    pub y: f64,
    /// The band's lower end.
    pub lo: f64,
    /// The band's upper end.
    pub hi: f64,
}

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct BandSeries {
    /// Its name in the legend.
    pub name: String,
    /// Its points, in x order.
    pub points: Vec<BandPoint>,
}

/// A chart: its title, axes and lines.
#[derive(Debug, Clone, PartialEq)]
pub struct BandChart {
    /// The caption.
    pub title: String,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// Labels of the x positions 0, 1, ... where the x axis is categories (none: numbers).
    pub x_categories: Vec<String>,
    /// The lines.
    pub series: Vec<BandSeries>,
}

/// Line colours, in order: the tab10 palette, then navy and dark olive, so that a study's seven
/// arms and four baselines each have their own.
const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(85, 107, 47),
];

/// The colour of line `i` of a chart, RGB (the palette repeats after its 12 colours).
pub fn band_color(i: usize) -> [u8; 3] {
    let RGBColor(r, g, b) = PALETTE[i % PALETTE.len()];
    [r, g, b]
}

/// How far apart neighbouring lines stand on a category axis, in categories.
const DODGE: f64 = 0.03;

fn draw_error(e: impl std::fmt::Display) -> CurvePngError {
    CurvePngError::Draw(e.to_string())
}

impl BandChart {
    /// Draws the chart into a PNG at `path`: y from 0 to 1 (or the largest band's end), each
    /// line over its band in a lighter shade of its colour (as error bars on a category
    /// axis), the legend at the upper right.
    ///
    /// # Errors
    /// [`CurvePngError`] when no font is found, drawing fails or the file cannot be written.
    pub fn write_png(&self, path: &Path) -> Result<(), CurvePngError> {
        register_plot_font()?;
        let (w, h) = BAND_CHART_SIZE;
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_error)?;
            let points = || self.series.iter().flat_map(|s| s.points.iter());
            let x_hi = points().map(|p| p.x).fold(0.0, f64::max);
            let x_hi = if self.x_categories.is_empty() {
                if x_hi > 0.0 { x_hi * 1.02 } else { 1.0 }
            } else {
                self.x_categories.len() as f64 - 0.5
            };
            let x_lo = if self.x_categories.is_empty() {
                0.0
            } else {
                -0.5
            };
            let y_hi = points().map(|p| p.hi).fold(1.0, f64::max);
            let mut chart = ChartBuilder::on(&root)
                .caption(&self.title, (PLOT_FONT_FAMILY, 22))
                .margin(16)
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(x_lo..x_hi, 0.0..y_hi)
                .map_err(draw_error)?;
            let categories = self.x_categories.clone();
            let mut mesh = chart.configure_mesh();
            mesh.x_desc(self.x_label.as_str())
                .y_desc(self.y_label.as_str())
                .label_style((PLOT_FONT_FAMILY, 14));
            let label = move |x: &f64| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    categories.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            };
            if !self.x_categories.is_empty() {
                mesh.x_labels(self.x_categories.len() * 2 + 1)
                    .x_label_formatter(&label);
            }
            mesh.draw().map_err(draw_error)?;
            let n = self.series.len();
            for (i, s) in self.series.iter().enumerate() {
                let [r, g, b] = band_color(i);
                let color = RGBColor(r, g, b);
                let categories = !self.x_categories.is_empty();
                // On a category axis each line is shifted a little from its neighbours, so
                // that their interval bars stand side by side instead of on one another.
                let dx = if categories {
                    DODGE * (i as f64 - (n as f64 - 1.0) / 2.0)
                } else {
                    0.0
                };
                if !categories && s.points.len() > 1 {
                    let band: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .map(|p| (p.x, p.hi))
                        .chain(s.points.iter().rev().map(|p| (p.x, p.lo)))
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(band, color.mix(0.15))))
                        .map_err(draw_error)?;
                }
                for p in s.points.iter().filter(|_| categories) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(p.x + dx, p.lo), (p.x + dx, p.hi)],
                            color.mix(0.5).stroke_width(2),
                        )))
                        .map_err(draw_error)?;
                }
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().map(|p| (p.x + dx, p.y)),
                        color.stroke_width(3),
                    ))
                    .map_err(draw_error)?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((PLOT_FONT_FAMILY, 14))
                .draw()
                .map_err(draw_error)?;
            root.present().map_err(draw_error)?;
        }
        Ok(write_rgb_png(path, w as usize, h as usize, &rgb)?)
    }
}
