//! What a figure shows: series, panels, shaded windows. Plain data, no drawing.

use super::palette::Rgb;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// Solid line: measured, "true" or "delivered" signals.
    Solid,
    /// Dashed line: "command", "reference" or "estimated" signals.
    Dashed,
    /// Thin dashed line in a neutral colour for a detection threshold `th(t)`.
    /// With `mirrored`, `-th(t)` is drawn too, so the band `|r| <= th` is visible.
    Threshold {
        /// Draw `-y` as well as `y`.
        mirrored: bool,
    },
    /// Zero-order-hold step line for 0/1 flags and other piecewise-constant signals:
    /// sample `i` holds its value until `x[i + 1]`.
    Step,
}

/// One signal of a panel: `y[i]` at `x[i]`.
///
/// Samples where `x` or `y` is NaN break the line (a gap); samples with an infinite
/// coordinate are skipped without breaking it. `x` and `y` must have the same length.
/// `x` need not be sorted, though time series normally are.
#[derive(Debug, Clone, PartialEq)]
pub struct Series<'a> {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    /// Abscissa, in the figure's x unit (normally time, s).
    pub x: &'a [f64],
    /// Ordinate, in the panel's y unit.
    pub y: &'a [f64],
    /// Line style.
    pub style: SeriesStyle,
    /// Line colour; `None` takes the next colour of the panel's palette
    /// (thresholds default to dark grey instead).
    pub color: Option<Rgb>,
}

impl<'a> Series<'a> {
    /// A series with an automatic colour.
    pub fn new(label: impl Into<String>, x: &'a [f64], y: &'a [f64], style: SeriesStyle) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style,
            color: None,
        }
    }

    /// Solid line ("true", "delivered", "measured").
    pub fn solid(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Self::new(label, x, y, SeriesStyle::Solid)
    }

    /// Dashed line ("command", "estimated").
    pub fn dashed(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Self::new(label, x, y, SeriesStyle::Dashed)
    }

    /// Threshold line; `mirrored` also draws `-y`.
    pub fn threshold(label: impl Into<String>, x: &'a [f64], y: &'a [f64], mirrored: bool) -> Self {
        Self::new(label, x, y, SeriesStyle::Threshold { mirrored })
    }

    /// Step line for 0/1 flags.
    pub fn step(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Self::new(label, x, y, SeriesStyle::Step)
    }

    /// The same series in a fixed colour (e.g. to pair "true" and "estimated" of one wheel).
    #[must_use]
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }
}

/// One chart of a figure. All panels of a figure share the x axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel<'a> {
    /// Title drawn above the plot area (may be empty).
    pub title: String,
    /// Y axis label with its unit, e.g. `"speed [rad/s]"`.
    pub y_label: String,
    /// Signals drawn in this panel, in drawing order.
    pub series: Vec<Series<'a>>,
    /// Fixed y range `(lo, hi)`; `None` fits the visible data with a 5 % margin.
    pub y_range: Option<(f64, f64)>,
}

impl<'a> Panel<'a> {
    /// An empty panel with a title and y label.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            y_range: None,
        }
    }

    /// Adds a series.
    #[must_use]
    pub fn with(mut self, series: Series<'a>) -> Self {
        self.series.push(series);
        self
    }

    /// Fixes the y range.
    #[must_use]
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// A time window `[t0, t1]` drawn as a translucent band across every panel,
/// e.g. the interval in which a fault is injected.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadedWindow {
    /// Start, in the x unit.
    pub t0: f64,
    /// End, in the x unit.
    pub t1: f64,
    /// Text written at the top of the band in the first panel (may be empty).
    pub label: String,
}

impl ShadedWindow {
    /// A window from `t0` to `t1`.
    pub fn new(t0: f64, t1: f64, label: impl Into<String>) -> Self {
        Self {
            t0,
            t1,
            label: label.into(),
        }
    }
}

/// Panels stacked vertically over one shared x axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure<'a> {
    /// Title at the top of the figure (may be empty).
    pub title: String,
    /// X axis label with its unit, e.g. `"time [s]"`, written under the bottom panel.
    pub x_label: String,
    /// Panels from top to bottom.
    pub panels: Vec<Panel<'a>>,
    /// Bands drawn in every panel.
    pub shaded: Vec<ShadedWindow>,
    /// Fixed x range `(lo, hi)`; `None` spans all finite samples.
    pub x_range: Option<(f64, f64)>,
}

impl<'a> Figure<'a> {
    /// An empty figure.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            ..Self::default()
        }
    }

    /// Adds a panel below the existing ones.
    #[must_use]
    pub fn with_panel(mut self, panel: Panel<'a>) -> Self {
        self.panels.push(panel);
        self
    }

    /// Adds a shaded window.
    #[must_use]
    pub fn with_shade(mut self, t0: f64, t1: f64, label: impl Into<String>) -> Self {
        self.shaded.push(ShadedWindow::new(t0, t1, label));
        self
    }

    /// Fixes the x range.
    #[must_use]
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
}
