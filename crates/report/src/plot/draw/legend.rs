//! Legend column at the right of each panel.

use std::iter::once;

use plotters::coord::Shift;
use plotters::element::{DashedPathElement, PathElement};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::{Color, TextStyle};

use super::{LEGEND_PX, LEGEND_SAMPLE, Metrics, draw_err, to_i32};
use crate::plot::PlotError;
use crate::plot::model::{Figure, Series, SeriesStyle};
use crate::plot::palette::{self, Rgb};

/// Legend entries stacked at the right of the plot area; entries that do not fit are summarised.
pub(super) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[(&Series<'_>, Rgb)],
    m: &Metrics,
    x0: i32,
    rows: std::ops::Range<i32>,
    width: i32,
) -> Result<(), PlotError> {
    let line_h = m.px(LEGEND_PX * 1.5);
    let sample = m.px(LEGEND_SAMPLE);
    let text_x = x0 + sample + m.px(6.0);
    let text_w = width - sample - m.px(6.0);
    let style = m.text(LEGEND_PX, &palette::INK, HPos::Left, VPos::Center);
    let fit = usize::try_from((rows.end - rows.start) / line_h.max(1)).unwrap_or(0);
    let shown = if entries.len() > fit {
        fit.saturating_sub(1)
    } else {
        entries.len()
    };
    let mut y = rows.start + line_h / 2;
    for &(s, color) in entries.iter().take(shown) {
        let shape = color.to_plotters().stroke_width(m.line_width(s.style));
        let ends = vec![(x0, y), (x0 + sample, y)];
        match s.style {
            SeriesStyle::Solid | SeriesStyle::Step => root.draw(&PathElement::new(ends, shape)),
            SeriesStyle::Dashed | SeriesStyle::Threshold { .. } => {
                let (dash, gap) = m.dash(s.style);
                root.draw(&DashedPathElement::new(ends, dash, gap, shape))
            }
        }
        .map_err(draw_err)?;
        let label = fit_text(root, &s.label, &style, text_w)?;
        root.draw_text(&label, &style, (text_x, y))
            .map_err(draw_err)?;
        y += line_h;
    }
    if shown < entries.len() {
        let more = format!("+{} more", entries.len() - shown);
        root.draw_text(&more, &style, (text_x, y))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// `text`, shortened with an ellipsis until it is at most `max_w` px wide.
fn fit_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    max_w: i32,
) -> Result<String, PlotError> {
    let width = |t: &str| -> Result<i32, PlotError> {
        let (w, _) = root.estimate_text_size(t, style).map_err(draw_err)?;
        Ok(to_i32(w))
    };
    if width(text)? <= max_w {
        return Ok(text.to_owned());
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let candidate: String = chars.iter().chain(once(&'…')).collect();
        if width(&candidate)? <= max_w {
            return Ok(candidate);
        }
    }
    Ok(String::new())
}

/// Width for the legend column: the widest label plus its line sample, at most 30 % of the
/// image; zero when no series has a label.
pub(super) fn legend_width<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure<'_>,
    m: &Metrics,
    w: i32,
) -> Result<i32, PlotError> {
    let style = m.text(LEGEND_PX, &palette::INK, HPos::Left, VPos::Center);
    let mut widest = 0;
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        if !s.label.is_empty() {
            let (tw, _) = root
                .estimate_text_size(&s.label, &style)
                .map_err(draw_err)?;
            widest = widest.max(to_i32(tw));
        }
    }
    if widest == 0 {
        return Ok(0);
    }
    let full = m.px(LEGEND_SAMPLE) + m.px(6.0) + widest + m.px(4.0);
    Ok(full.min(w * 3 / 10))
}
