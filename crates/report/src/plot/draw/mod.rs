//! Draws a [`Figure`] onto any plotters backend: page layout and the panels' frames; axes,
//! bands, lines and legends have their own modules.

mod axes;
mod bands;
mod legend;
mod lines;

use plotters::chart::{ChartBuilder, ChartContext};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::Rectangle;
use plotters::prelude::{Cartesian2d, DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontDesc, FontFamily, FontStyle, TextStyle};

use super::PlotError;
use super::geometry::Rect;
use super::model::{Figure, Panel, SeriesStyle};
use super::palette::{self, Rgb};
use super::scale;

/// Font sizes at scale 1, px.
const TITLE_PX: f64 = 20.0;
const PANEL_TITLE_PX: f64 = 15.0;
const DESC_PX: f64 = 14.0;
const TICK_PX: f64 = 12.5;
const LEGEND_PX: f64 = 13.0;
const WINDOW_PX: f64 = 12.0;
/// Length of the line sample in a legend entry, px at scale 1.
const LEGEND_SAMPLE: f64 = 28.0;
/// Smallest plot area that still shows something, px.
const MIN_PLOT_PX: i32 = 16;

/// Ranges fixed before drawing; computing them also validates the figure.
pub struct Prepared {
    x: (f64, f64),
    y: Vec<(f64, f64)>,
}

/// Checks lengths and fixed ranges and computes every axis range.
pub fn prepare(fig: &Figure<'_>) -> Result<Prepared, PlotError> {
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        if s.x.len() != s.y.len() {
            return Err(PlotError::LengthMismatch {
                label: s.label.clone(),
                x_len: s.x.len(),
                y_len: s.y.len(),
            });
        }
    }
    let x = scale::x_range(fig)?;
    let y = fig
        .panels
        .iter()
        .map(|p| scale::y_range(p, x.0, x.1))
        .collect::<Result<_, _>>()?;
    Ok(Prepared { x, y })
}

fn draw_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Pixel sizes scaled with the image so that text stays proportionate.
struct Metrics {
    s: f64,
}

impl Metrics {
    fn new(width: u32, height: u32, panels: usize) -> Self {
        let per_panel = f64::from(height) / panels.max(1) as f64;
        let s = (f64::from(width) / 1000.0).min(per_panel / 250.0);
        Self {
            s: s.clamp(0.65, 4.0),
        }
    }

    /// `v` px at scale 1, at least 1 px.
    fn px(&self, v: f64) -> i32 {
        (v * self.s).round().max(1.0) as i32
    }

    fn font(&self, size: f64) -> FontDesc<'static> {
        FontDesc::new(FontFamily::SansSerif, size * self.s, FontStyle::Normal)
    }

    fn text(&self, size: f64, color: &Rgb, h: HPos, v: VPos) -> TextStyle<'static> {
        TextStyle {
            font: self.font(size),
            color: color.to_plotters().to_backend_color(),
            pos: Pos::new(h, v),
        }
    }

    fn line_width(&self, style: SeriesStyle) -> u32 {
        let w = match style {
            SeriesStyle::Threshold { .. } => 1.2,
            _ => 1.8,
        };
        (w * self.s).round().max(1.0) as u32
    }

    /// Dash and gap length, px.
    fn dash(&self, style: SeriesStyle) -> (i32, i32) {
        match style {
            SeriesStyle::Threshold { .. } => (self.px(5.0), self.px(4.0)),
            _ => (self.px(9.0), self.px(5.0)),
        }
    }
}

/// Layout shared by all panels, so that their plot areas line up.
struct Columns {
    y_label_area: i32,
    legend: i32,
    /// Most y tick labels per panel.
    y_ticks: usize,
}

/// Where a panel's plot area landed, in backend pixels (end exclusive).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotArea {
    pub x: std::ops::Range<i32>,
    pub y: std::ops::Range<i32>,
}

/// Draws the whole figure on `root`; returns each panel's plot area.
pub fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure<'_>,
    prep: &Prepared,
) -> Result<Vec<PlotArea>, PlotError> {
    let (w, h) = root.dim_in_pixel();
    let n = fig.panels.len();
    let m = Metrics::new(w, h, n);
    let (w, h) = (to_i32(w), to_i32(h));
    root.fill(&palette::BACKGROUND.to_plotters())
        .map_err(draw_err)?;

    let mut top = m.px(8.0);
    if !fig.title.is_empty() {
        let style = m.text(TITLE_PX, &palette::INK, HPos::Center, VPos::Top);
        root.draw_text(&fig.title, &style, (w / 2, top))
            .map_err(draw_err)?;
        top += m.px(TITLE_PX) + m.px(10.0);
    }
    if n == 0 {
        return Ok(Vec::new());
    }

    let legend = legend::legend_width(root, fig, &m, w)?;
    let title_h = m.px(PANEL_TITLE_PX) + m.px(10.0);
    let gap = m.px(8.0);
    let x_area = m.px(TICK_PX) + m.px(DESC_PX) + m.px(18.0);
    let n_i = to_i32(u32::try_from(n).unwrap_or(u32::MAX));
    let fixed = n_i.saturating_mul(title_h + gap) + (x_area - gap) + m.px(6.0);
    let plot_h = (h - top - fixed) / n_i;
    let ticks = axes::y_ticks(plot_h, &m);
    let cols = Columns {
        y_label_area: axes::y_label_area(root, fig, prep, &m, ticks)?,
        legend,
        y_ticks: ticks,
    };
    let plot_w = w - cols.y_label_area - cols.legend - m.px(20.0);
    if plot_h < MIN_PLOT_PX || plot_w < MIN_PLOT_PX {
        return Err(PlotError::TooSmall {
            width: u32::try_from(w).unwrap_or(0),
            height: u32::try_from(h).unwrap_or(0),
            panels: n,
        });
    }

    let mut areas = Vec::with_capacity(n);
    for (i, (panel, &y)) in fig.panels.iter().zip(&prep.y).enumerate() {
        let last = i + 1 == n;
        let panel_h = title_h + plot_h + if last { x_area } else { gap };
        let y0 = top + to_i32(u32::try_from(i).unwrap_or(0)) * (title_h + plot_h + gap);
        let area = root
            .clone()
            .shrink((0, y0), (w.unsigned_abs(), panel_h.unsigned_abs()));
        let ctx = PanelCtx {
            fig,
            panel,
            first: i == 0,
            last,
            x: prep.x,
            y,
            m: &m,
            cols: &cols,
            title_h,
            x_area: if last { x_area } else { gap },
        };
        areas.push(draw_panel(root, &area, &ctx)?);
    }
    Ok(areas)
}

fn to_i32(v: u32) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

struct PanelCtx<'c, 'a> {
    fig: &'c Figure<'a>,
    panel: &'c Panel<'a>,
    first: bool,
    last: bool,
    x: (f64, f64),
    y: (f64, f64),
    m: &'c Metrics,
    cols: &'c Columns,
    title_h: i32,
    x_area: i32,
}

type Chart<'b, DB> = ChartContext<'b, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    c: &PanelCtx<'_, '_>,
) -> Result<PlotArea, PlotError> {
    let m = c.m;
    let ((x_lo, x_hi), (y_lo, y_hi)) = (c.x, c.y);
    let mut chart = ChartBuilder::on(area)
        .margin_top(c.title_h)
        .margin_left(m.px(8.0))
        .margin_right(c.cols.legend + m.px(12.0))
        .x_label_area_size(c.x_area)
        .y_label_area_size(c.cols.y_label_area)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(draw_err)?;
    let (plot_w, _) = chart.plotting_area().dim_in_pixel();
    let (px_x, px_y) = chart.plotting_area().get_pixel_range();

    axes::draw_mesh(&mut chart, c, plot_w)?;
    bands::draw_shades(&mut chart, c, plot_w)?;
    let rect = Rect {
        x0: x_lo,
        x1: x_hi,
        y0: y_lo,
        y1: y_hi,
    };
    let mut auto = 0;
    let mut entries = Vec::new();
    for s in &c.panel.series {
        let color = s.color.unwrap_or_else(|| match s.style {
            SeriesStyle::Threshold { .. } => palette::THRESHOLD,
            _ => {
                auto += 1;
                palette::line_color(auto - 1)
            }
        });
        lines::draw_series(&mut chart, s, color, rect, plot_w, m)?;
        if !s.label.is_empty() {
            entries.push((s, color));
        }
    }

    // Frame around the plot area; plotters draws only the left and bottom axes.
    let frame = palette::INK.to_plotters().mix(0.6).stroke_width(1);
    root.draw(&Rectangle::new(
        [(px_x.start, px_y.start), (px_x.end - 1, px_y.end - 1)],
        frame,
    ))
    .map_err(draw_err)?;

    let mut title_end = px_x.start;
    if !c.panel.title.is_empty() {
        let style = m.text(PANEL_TITLE_PX, &palette::INK, HPos::Left, VPos::Bottom);
        root.draw_text(&c.panel.title, &style, (px_x.start, px_y.start - m.px(5.0)))
            .map_err(draw_err)?;
        let (tw, _) = root
            .estimate_text_size(&c.panel.title, &style)
            .map_err(draw_err)?;
        title_end += to_i32(tw);
    }
    if c.first {
        bands::draw_shade_labels(
            root,
            &chart,
            c,
            title_end + m.px(16.0),
            px_y.start - m.px(5.0),
        )?;
    }
    legend::draw_legend(
        root,
        &entries,
        m,
        px_x.end + m.px(12.0),
        px_y.clone(),
        c.cols.legend,
    )?;
    Ok(PlotArea { x: px_x, y: px_y })
}
