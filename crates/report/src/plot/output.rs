//! Rendering to PNG (file or memory) and SVG, with atomic file replacement.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use plotters::backend::{BitMapBackend, RGBPixel, SVGBackend};
use plotters::drawing::IntoDrawingArea;

use super::draw::{PlotArea, draw_figure, prepare};
use super::font;
use super::model::Figure;
use super::{MAX_SIZE, MIN_SIZE, PlotError};

fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    let ok = |v: u32| (MIN_SIZE..=MAX_SIZE).contains(&v);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(PlotError::InvalidSize { width, height })
    }
}

/// Renders `fig` as a `width` x `height` px PNG (8-bit RGB) in memory, e.g. for embedding in
/// an HTML report as base64.
///
/// # Errors
/// [`PlotError`] for an image size outside [`MIN_SIZE`]`..=`[`MAX_SIZE`], an image too small
/// for its panels, mismatched `x`/`y` lengths, invalid fixed ranges, or a backend failure.
pub fn render_png_bytes(fig: &Figure<'_>, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    let (rgb, _) = render_rgb(fig, width, height)?;
    encode_png(&rgb, width, height)
}

/// Renders into an RGB buffer (row-major, 3 bytes a pixel); also returns the panels' plot areas.
pub(crate) fn render_rgb(
    fig: &Figure<'_>,
    width: u32,
    height: u32,
) -> Result<(Vec<u8>, Vec<PlotArea>), PlotError> {
    check_size(width, height)?;
    font::ensure_registered()?;
    let prep = prepare(fig)?;
    // Both sides <= MAX_SIZE, so the product fits in usize on 32- and 64-bit targets.
    let len = (width as usize) * (height as usize) * 3;
    let mut rgb = vec![0_u8; len];
    let areas = {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut rgb, (width, height))
            .map_err(|e| PlotError::Draw(e.to_string()))?;
        let root = backend.into_drawing_area();
        let areas = draw_figure(&root, fig, &prep)?;
        root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
        areas
    };
    Ok((rgb, areas))
}

/// Renders `fig` as a PNG file at `path`, replacing it atomically.
///
/// # Errors
/// As [`render_png_bytes`], plus [`PlotError::Io`] when the file cannot be written (the
/// folder must exist).
pub fn render_png(
    fig: &Figure<'_>,
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    let bytes = render_png_bytes(fig, width, height)?;
    write_atomic(path.as_ref(), &bytes)
}

/// Renders `fig` as an SVG document in memory (text elements name the generic `sans-serif`
/// family, so the viewer's font is used).
///
/// # Errors
/// As [`render_png_bytes`].
pub fn render_svg_string(fig: &Figure<'_>, width: u32, height: u32) -> Result<String, PlotError> {
    check_size(width, height)?;
    font::ensure_registered()?;
    let prep = prepare(fig)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        draw_figure(&root, fig, &prep)?;
        root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// Renders `fig` as an SVG file at `path`, replacing it atomically.
///
/// # Errors
/// As [`render_png`].
pub fn render_svg(
    fig: &Figure<'_>,
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    let svg = render_svg_string(fig, width, height)?;
    write_atomic(path.as_ref(), svg.as_bytes())
}

fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    let enc = |e: png::EncodingError| PlotError::Encode(e.to_string());
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Plots are flat colours with long vertical runs: zlib level 6 with the Up filter makes a
    // 1400x900 figure 63 kB (the fast levels: 130-550 kB) in 20 ms (release) / 0.2 s (debug);
    // adaptive filtering saves 1 % more at twice the debug-build time.
    encoder.set_compression(png::Compression::Balanced);
    encoder.set_filter(png::Filter::Up);
    let mut writer = encoder.write_header().map_err(enc)?;
    writer.write_image_data(rgb).map_err(enc)?;
    writer.finish().map_err(enc)?;
    Ok(out)
}

/// Writes `bytes` to a new temporary file next to `path`, flushes it to disk and renames it
/// over `path`, so readers see either the old or the complete new file.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let io_err = |source| PlotError::Io {
        path: path.to_owned(),
        source,
    };
    let Some(name) = path.file_name() else {
        return Err(io_err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "path has no file name",
        )));
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = dir.join(format!(
        ".{}.{}-{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        // Best effort: the temporary file may not exist if creating it failed.
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io_err)
}
