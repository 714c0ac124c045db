//! End-to-end rendering tests: decode what was written and look at the pixels.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use super::output::render_rgb;
use super::palette::{self, Rgb};
use super::*;

/// A fresh folder under the system temp dir; set `WHEELDIAG_PLOT_KEEP=1` to keep the images
/// for a look.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("wheeldiag-plot-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::env::var_os("WHEELDIAG_PLOT_KEEP").is_none() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Decodes an 8-bit RGB PNG file.
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pixel(rgb: &[u8], width: u32, x: i32, y: i32) -> Rgb {
    let i = (y as usize * width as usize + x as usize) * 3;
    Rgb(rgb[i], rgb[i + 1], rgb[i + 2])
}

fn near(a: Rgb, b: Rgb, tol: i32) -> bool {
    (i32::from(a.0) - i32::from(b.0)).abs() <= tol
        && (i32::from(a.1) - i32::from(b.1)).abs() <= tol
        && (i32::from(a.2) - i32::from(b.2)).abs() <= tol
}

/// Background blended with the shade colour at the shade opacity.
fn band_colour() -> Rgb {
    let mix = |bg: u8, fg: u8| {
        let a = palette::SHADE_ALPHA;
        (f64::from(bg) * (1.0 - a) + f64::from(fg) * a).round() as u8
    };
    let (bg, fg) = (palette::BACKGROUND, palette::SHADE);
    Rgb(mix(bg.0, fg.0), mix(bg.1, fg.1), mix(bg.2, fg.2))
}

/// Pixel column of `t` in a plot area spanning `x_range`.
fn column(area: &draw::PlotArea, x_range: (f64, f64), t: f64) -> i32 {
    let f = (t - x_range.0) / (x_range.1 - x_range.0);
    area.x.start + (f * f64::from(area.x.end - 1 - area.x.start)).round() as i32
}

struct Signals {
    t: Vec<f64>,
    speed: Vec<f64>,
    speed_cmd: Vec<f64>,
    residual: Vec<f64>,
    flag: Vec<f64>,
}

/// 10 s at 1 kHz: a speed ramp with ripple, its command, a residual that grows in the fault
/// window 4..6 s, and the flag raised when the residual exceeds 0.5.
fn signals() -> Signals {
    let t: Vec<f64> = (0..10_001).map(|i| f64::from(i) * 1e-3).collect();
    let speed_cmd: Vec<f64> = t.iter().map(|&t| 80.0 * (t / 3.0).min(1.0)).collect();
    let speed: Vec<f64> = t
        .iter()
        .zip(&speed_cmd)
        .map(|(&t, &c)| c * (1.0 - (-t / 0.3).exp()) + 0.8 * (TAU * 7.0 * t).sin())
        .collect();
    let residual: Vec<f64> = t
        .iter()
        .map(|&t| {
            let fault = if (4.0..6.0).contains(&t) { 0.9 } else { 0.0 };
            0.1 * (TAU * 23.0 * t).sin() + fault
        })
        .collect();
    let flag = residual
        .iter()
        .map(|&r| f64::from(u8::from(r.abs() > 0.5)))
        .collect();
    Signals {
        t,
        speed,
        speed_cmd,
        residual,
        flag,
    }
}

fn three_panels<'a>(s: &'a Signals, th_t: &'a [f64], th: &'a [f64]) -> Figure<'a> {
    Figure::new("Front-left in-wheel motor: speed sensor fault", "time [s]")
        .with_panel(
            Panel::new("Rotor speed", "ω [rad/s]")
                .with(Series::solid("delivered", &s.t, &s.speed))
                .with(Series::dashed("command", &s.t, &s.speed_cmd)),
        )
        .with_panel(
            Panel::new("Speed residual", "r [rad/s]")
                .with(Series::solid("residual r", &s.t, &s.residual))
                .with(Series::threshold("±threshold", th_t, th, true)),
        )
        .with_panel(
            Panel::new("Fault flag", "flag [-]")
                .with(Series::step("|r| > th", &s.t, &s.flag))
                .with_y_range(-0.1, 1.1),
        )
        .with_shade(4.0, 6.0, "injected fault")
}

#[test]
fn three_panel_png_has_bands_and_lines() {
    let dir = TempDir::new("three");
    let s = signals();
    let (th_t, th) = ([0.0, 10.0], [0.5, 0.5]);
    let fig = three_panels(&s, &th_t, &th);
    let path = dir.path("three.png");
    render_png(&fig, &path, 1200, 900).unwrap();

    let (w, h, rgb) = decode(&path);
    assert_eq!((w, h), (1200, 900));
    let (_, areas) = render_rgb(&fig, 1200, 900).unwrap();
    assert_eq!(areas.len(), 3);
    // Panels are stacked top to bottom with aligned plot areas.
    assert!(
        areas
            .windows(2)
            .all(|a| a[0].y.end < a[1].y.start && a[0].x == a[1].x)
    );

    let x_range = (0.0, 10.0);
    let band = band_colour();
    for area in &areas {
        let inside = column(area, x_range, 5.3);
        let outside = column(area, x_range, 2.3);
        let rows = area.y.start + 2..area.y.end - 2;
        let n_rows = rows.len();
        let in_band = rows
            .clone()
            .filter(|&y| near(pixel(&rgb, w, inside, y), band, 3))
            .count();
        let out_band = rows
            .clone()
            .filter(|&y| near(pixel(&rgb, w, outside, y), band, 3))
            .count();
        // Lines and grid cross the column in a few rows only.
        assert!(in_band * 10 > n_rows * 8, "{in_band} of {n_rows}");
        assert_eq!(out_band, 0);
        // Outside the band the plot background is the figure background in most rows.
        let white = rows
            .filter(|&y| pixel(&rgb, w, outside, y) == palette::BACKGROUND)
            .count();
        assert!(white * 10 > n_rows * 8, "{white} of {n_rows}");
        // The band ends where the window does (within a pixel of rounding).
        for (t, sign) in [(4.0, 1), (6.0, -1)] {
            let edge = column(area, x_range, t);
            let banded = |x: i32| {
                (area.y.start + 2..area.y.end - 2)
                    .filter(|&y| near(pixel(&rgb, w, x, y), band, 3))
                    .count()
            };
            assert!(banded(edge + 3 * sign) * 10 > n_rows * 7, "t = {t}");
            assert_eq!(banded(edge - 3 * sign), 0, "t = {t}");
        }
    }

    // The first palette colour draws the solid line of each panel, inside its plot area.
    let blue = palette::line_color(0);
    for area in &areas {
        let count = area
            .y
            .clone()
            .flat_map(|y| area.x.clone().map(move |x| (x, y)))
            .filter(|&(x, y)| pixel(&rgb, w, x, y) == blue)
            .count();
        assert!(count > 500, "{count} blue pixels");
    }
    // The command line (second colour) appears in the first panel only.
    let second = palette::line_color(1);
    let count_in = |area: &draw::PlotArea| {
        area.y
            .clone()
            .flat_map(|y| area.x.clone().map(move |x| (x, y)))
            .filter(|&(x, y)| pixel(&rgb, w, x, y) == second)
            .count()
    };
    assert!(count_in(&areas[0]) > 300);
    assert_eq!(count_in(&areas[2]), 0);
    // In-memory PNG equals the file.
    assert_eq!(
        render_png_bytes(&fig, 1200, 900).unwrap(),
        std::fs::read(&path).unwrap()
    );
    // No temporary file left behind.
    let names: Vec<_> = std::fs::read_dir(&dir.0).unwrap().collect();
    assert_eq!(names.len(), 1);
}

#[test]
fn nan_leaves_a_gap() {
    let t: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 0.01).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if (4.0..6.0).contains(&t) {
                f64::NAN
            } else {
                t.sin()
            }
        })
        .collect();
    let fig = Figure::new("", "time [s]")
        .with_panel(Panel::new("", "y [-]").with(Series::solid("y", &t, &y)));
    let (rgb, areas) = render_rgb(&fig, 800, 400).unwrap();
    let area = &areas[0];
    let blue = palette::line_color(0);
    let blue_in_columns = |t0: f64, t1: f64| {
        let (c0, c1) = (column(area, (0.0, 10.0), t0), column(area, (0.0, 10.0), t1));
        (c0..=c1)
            .flat_map(|x| area.y.clone().map(move |y| (x, y)))
            .filter(|&(x, y)| pixel(&rgb, 800, x, y) == blue)
            .count()
    };
    assert_eq!(blue_in_columns(4.1, 5.9), 0);
    assert!(blue_in_columns(2.0, 3.9) > 50);
    assert!(blue_in_columns(6.1, 8.0) > 50);
}

#[test]
fn awkward_inputs_render_without_panicking() {
    let dir = TempDir::new("awkward");
    let t: Vec<f64> = (0..100).map(f64::from).collect();
    let nan = vec![f64::NAN; 100];
    let constant = vec![3.0; 100];
    let inf: Vec<f64> = t
        .iter()
        .map(|&v| if v > 50.0 { f64::INFINITY } else { -v })
        .collect();
    let huge: Vec<f64> = t.iter().map(|&v| v * 1e300).collect();
    let tiny: Vec<f64> = t.iter().map(|&v| v * 1e-300).collect();
    let one = [1.0];
    let far_x = [1e15, 1e15 + 0.5, 1e15 + 1.0];
    let denormal = [1e-320, 2e-320, 3e-320];
    let long_label = "a very long legend label that cannot possibly fit into the legend column";
    let figures =
        [
            Figure::new("empty", ""),
            Figure::new("no series", "t [s]").with_panel(Panel::new("p", "y")),
            Figure::new("empty series", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::solid("e", &[], &[]))),
            Figure::new("all NaN", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::solid("nan", &t, &nan))),
            Figure::new("constant", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::threshold("c", &t, &constant, true))),
            Figure::new("inf", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::dashed("inf", &t, &inf))),
            Figure::new("huge", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::solid("h", &huge, &huge))),
            Figure::new("tiny", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::step("t", &tiny, &tiny))),
            Figure::new("far from zero", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::solid("f", &far_x, &denormal))),
            Figure::new("single point", "t [s]")
                .with_panel(Panel::new("p", "y").with(Series::solid("one", &one, &one))),
            Figure::new("clipped", "t [s]")
                .with_x_range(20.0, 30.0)
                .with_shade(-5.0, 25.0, "clipped band")
                .with_shade(f64::NAN, 1.0, "nan band")
                .with_shade(29.0, 28.0, "reversed")
                .with_shade(22.0, 22.0, "instant")
                .with_panel(
                    Panel::new("p", "y")
                        .with(Series::solid(long_label, &t, &t))
                        .with_y_range(24.0, 26.0),
                ),
        ];
    for (i, fig) in figures.iter().enumerate() {
        let png_path = dir.path(&format!("{i}.png"));
        render_png(fig, &png_path, 640, 360).unwrap_or_else(|e| panic!("{}: {e}", fig.title));
        assert_eq!(decode(&png_path).0, 640);
        let svg_path = dir.path(&format!("{i}.svg"));
        render_svg(fig, &svg_path, 640, 360).unwrap();
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains(&fig.title));
    }
    // Many legend entries in a short panel: summarised, not overflowing.
    let many: Vec<Series<'_>> = (0..30)
        .map(|i| Series::solid(format!("s{i}"), &t, &constant))
        .collect();
    let mut fig = Figure::new("many", "t [s]");
    fig.panels.push(Panel {
        series: many,
        ..Panel::new("p", "y")
    });
    render_png_bytes(&fig, 400, 200).unwrap();
}

#[test]
fn million_points_render_quickly() {
    let n: u32 = 1_000_000;
    let t: Vec<f64> = (0..n).map(|i| f64::from(i) * 1e-5).collect();
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, &t)| (TAU * 50.0 * t).sin() + if i == 654_321 { 4.0 } else { 0.0 })
        .collect();
    let fig = Figure::new("1e6 samples", "time [s]").with_panel(
        Panel::new("", "y [-]")
            .with(Series::solid("y", &t, &y))
            .with(Series::step("y (held)", &t, &y)),
    );
    let start = std::time::Instant::now();
    let (rgb, areas) = render_rgb(&fig, 1000, 400).unwrap();
    let elapsed = start.elapsed();
    assert!(elapsed.as_secs_f64() < 1.5, "{elapsed:?}");
    // The single spike (y = 4 at t = 6.54321 s) survives decimation: auto range is
    // [-1, 4] plus 5 % of 5 each side, so y = 4 lies 0.25 / 5.5 of the height below the top.
    let area = &areas[0];
    let col = column(area, (0.0, t[t.len() - 1]), 6.543_21);
    let row = area.y.start + (0.25 / 5.5 * f64::from(area.y.end - 1 - area.y.start)).round() as i32;
    let top_blue = (row - 2..=row + 2)
        .flat_map(|y| (col - 2..=col + 2).map(move |x| (x, y)))
        .any(|(x, y)| pixel(&rgb, 1000, x, y) == palette::line_color(0));
    assert!(top_blue, "spike lost by decimation");
}

#[test]
fn errors_are_reported_not_panicked() {
    let x = [0.0, 1.0];
    let y = [0.0];
    let bad = Figure::new("", "").with_panel(Panel::new("", "").with(Series::solid("s", &x, &y)));
    assert!(matches!(
        render_png_bytes(&bad, 300, 200),
        Err(PlotError::LengthMismatch {
            x_len: 2,
            y_len: 1,
            ..
        })
    ));
    let ok = Figure::new("", "").with_panel(Panel::new("", ""));
    assert!(matches!(
        render_png_bytes(&ok, 10, 200),
        Err(PlotError::InvalidSize { .. })
    ));
    assert!(matches!(
        render_png_bytes(&ok, 300, MAX_SIZE + 1),
        Err(PlotError::InvalidSize { .. })
    ));
    let mut crowded = Figure::new("", "");
    crowded.panels = vec![Panel::new("", ""); 12];
    assert!(matches!(
        render_png_bytes(&crowded, 300, 200),
        Err(PlotError::TooSmall { panels: 12, .. })
    ));
    let dir = TempDir::new("errors");
    let missing = dir.path("no/such/folder/out.png");
    let err = render_png(&ok, &missing, 300, 200).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err}");
    assert!(err.to_string().contains("out.png"));
    // A failed write leaves the previous file intact and no temporary file.
    let target = dir.path("keep.png");
    std::fs::write(&target, b"old").unwrap();
    assert!(render_png(&bad, &target, 300, 200).is_err());
    assert_eq!(std::fs::read(&target).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(&dir.0).unwrap().count(), 1);
}
