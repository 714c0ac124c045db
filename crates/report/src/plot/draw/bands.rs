//! Shaded time windows (fault intervals) and their labels.

use std::iter::once;

use plotters::coord::Shift;
use plotters::element::Rectangle;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::Color;
use plotters::style::text_anchor::{HPos, VPos};

use super::{Chart, PanelCtx, WINDOW_PX, draw_err};
use crate::plot::PlotError;
use crate::plot::palette::{self, Rgb};

/// Fault windows as translucent bands, at least one pixel wide.
pub(super) fn draw_shades<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    c: &PanelCtx<'_, '_>,
    plot_w: u32,
) -> Result<(), PlotError> {
    let fill = palette::SHADE
        .to_plotters()
        .mix(palette::SHADE_ALPHA)
        .filled();
    let one_px = (c.x.1 - c.x.0) / f64::from(plot_w.max(1));
    for (a, b) in c.fig.shaded.iter().filter_map(|s| visible(s.t0, s.t1, c.x)) {
        let b = b.max((a + one_px).min(c.x.1));
        chart
            .draw_series(once(Rectangle::new([(a, c.y.0), (b, c.y.1)], fill)))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The part of `[t0, t1]` (either order) inside `x`, if any.
fn visible(t0: f64, t1: f64, x: (f64, f64)) -> Option<(f64, f64)> {
    let (a, b) = (t0.min(t1).max(x.0), t0.max(t1).min(x.1));
    (a.is_finite() && b.is_finite() && a <= b).then_some((a, b))
}

/// Window labels in the first panel's title row, above the start of each band (but right of
/// the panel title).
pub(super) fn draw_shade_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<'_, DB>,
    c: &PanelCtx<'_, '_>,
    min_x: i32,
    baseline: i32,
) -> Result<(), PlotError> {
    let m = c.m;
    let style = m.text(WINDOW_PX, &Rgb(0x7A, 0x4B, 0x00), HPos::Left, VPos::Bottom);
    for s in c.fig.shaded.iter().filter(|s| !s.label.is_empty()) {
        if let Some((a, _)) = visible(s.t0, s.t1, c.x) {
            let (px, _) = chart.backend_coord(&(a, c.y.1));
            let x = px.max(min_x);
            root.draw_text(&s.label, &style, (x, baseline))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}
