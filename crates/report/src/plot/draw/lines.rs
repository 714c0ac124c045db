//! Series as lines: decimation, clipping and the style of each kind of series.

use std::iter::once;

use plotters::element::Circle;
use plotters::prelude::DrawingBackend;
use plotters::series::{DashedLineSeries, LineSeries};
use plotters::style::Color;

use super::{Chart, Metrics, draw_err};
use crate::plot::PlotError;
use crate::plot::decimate::{Point, polylines};
use crate::plot::geometry::{Rect, clip, step};
use crate::plot::model::{Series, SeriesStyle};
use crate::plot::palette::Rgb;

pub(super) fn draw_series<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series<'_>,
    color: Rgb,
    rect: Rect,
    plot_w: u32,
    m: &Metrics,
) -> Result<(), PlotError> {
    let columns = usize::try_from(plot_w).unwrap_or(1);
    let lines = polylines(s.x, s.y, rect.x0, rect.x1, columns);
    let mirrored = matches!(s.style, SeriesStyle::Threshold { mirrored: true });
    let style = color.to_plotters().stroke_width(m.line_width(s.style));
    let (dash, gap) = m.dash(s.style);
    for line in &lines {
        let mut variants = vec![shaped(line, s.style)];
        if mirrored {
            let neg: Vec<Point> = line.iter().map(|&(x, y)| (x, -y)).collect();
            variants.push(neg);
        }
        for part in variants.iter().flat_map(|v| clip(v, rect)) {
            if let [p] = part.as_slice() {
                let r = m.line_width(s.style) + 1;
                chart
                    .draw_series(once(Circle::new(*p, r, style.filled())))
                    .map_err(draw_err)?;
                continue;
            }
            match s.style {
                SeriesStyle::Solid | SeriesStyle::Step => {
                    chart.draw_series(LineSeries::new(part, style))
                }
                SeriesStyle::Dashed | SeriesStyle::Threshold { .. } => {
                    chart.draw_series(DashedLineSeries::new(part, dash, gap, style))
                }
            }
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

fn shaped(line: &[Point], style: SeriesStyle) -> Vec<Point> {
    match style {
        SeriesStyle::Step => step(line),
        _ => line.to_vec(),
    }
}
