//! Grid, ticks and axis labels of a panel.

use plotters::chart::LabelAreaPosition;
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::{Color, TextStyle};

use super::{Chart, DESC_PX, Metrics, PanelCtx, Prepared, TICK_PX, draw_err, to_i32};
use crate::plot::PlotError;
use crate::plot::model::Figure;
use crate::plot::palette;
use crate::plot::scale::TickFormat;

/// Most y tick labels for a plot area `plot_h` px high.
pub(super) fn y_ticks(plot_h: i32, m: &Metrics) -> usize {
    usize::try_from(plot_h / m.px(30.0))
        .unwrap_or(3)
        .clamp(3, 10)
}

pub(super) fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    c: &PanelCtx<'_, '_>,
    plot_w: u32,
) -> Result<(), PlotError> {
    let m = c.m;
    let tick_style = m.text(TICK_PX, &palette::INK, HPos::Center, VPos::Center);
    let nx = x_ticks(chart, c, plot_w, &tick_style)?;
    let ny = c.cols.y_ticks;
    let xf = TickFormat::new(c.x.0, c.x.1, nx);
    let yf = TickFormat::new(c.y.0, c.y.1, ny);
    let last = c.last;
    let x_fmt = move |v: &f64| {
        if last { xf.format(*v) } else { String::new() }
    };
    let y_fmt = move |v: &f64| yf.format(*v);
    let ink = palette::INK.to_plotters();
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(tick_style)
        .axis_desc_style(m.text(DESC_PX, &palette::INK, HPos::Center, VPos::Center))
        .bold_line_style(palette::GRID_MAJOR.to_plotters())
        .light_line_style(palette::GRID_MINOR.to_plotters())
        .max_light_lines(4)
        .axis_style(ink.mix(0.6))
        .set_tick_mark_size(LabelAreaPosition::Left, m.px(4.0))
        .set_tick_mark_size(LabelAreaPosition::Bottom, if last { m.px(4.0) } else { 0 });
    if !c.panel.y_label.is_empty() {
        mesh.y_desc(c.panel.y_label.as_str());
    }
    if last && !c.fig.x_label.is_empty() {
        mesh.x_desc(c.fig.x_label.as_str());
    }
    mesh.draw().map_err(draw_err)
}

/// Most x tick labels: one per 95 px at scale 1, fewer if the labels are wider than that
/// (e.g. absolute timestamps).
fn x_ticks<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    c: &PanelCtx<'_, '_>,
    plot_w: u32,
    style: &TextStyle<'_>,
) -> Result<usize, PlotError> {
    let per_px = |w: i32| usize::try_from(plot_w / w.max(1).unsigned_abs()).unwrap_or(2);
    let nx = per_px(c.m.px(95.0)).clamp(2, 20);
    let f = TickFormat::new(c.x.0, c.x.1, nx);
    let mut widest = 0;
    for v in [c.x.0, c.x.1, 0.5 * c.x.0 + 0.5 * c.x.1] {
        let (tw, _) = chart
            .plotting_area()
            .estimate_text_size(&f.format(v), style)
            .map_err(draw_err)?;
        widest = widest.max(to_i32(tw));
    }
    Ok(nx.min(per_px(widest + c.m.px(24.0))).max(2))
}

/// Width for tick labels and the rotated y label, from the widest label any panel can show.
pub(super) fn y_label_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure<'_>,
    prep: &Prepared,
    m: &Metrics,
    ticks: usize,
) -> Result<i32, PlotError> {
    let style = m.text(TICK_PX, &palette::INK, HPos::Right, VPos::Center);
    let mut widest = 0;
    for &(lo, hi) in &prep.y {
        let f = TickFormat::new(lo, hi, ticks);
        for v in [lo, hi, 0.5 * lo + 0.5 * hi] {
            let (tw, _) = root
                .estimate_text_size(&f.format(v), &style)
                .map_err(draw_err)?;
            widest = widest.max(to_i32(tw));
        }
    }
    let desc = if fig.panels.iter().any(|p| !p.y_label.is_empty()) {
        m.px(DESC_PX) + m.px(10.0)
    } else {
        0
    };
    Ok(widest + m.px(12.0) + desc)
}
