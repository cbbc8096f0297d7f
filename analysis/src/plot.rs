//! Line plots (SVG or PNG) with plotters: time responses, road profiles, sweep overlays.
//!
//! A [`Chart`] is a set of labelled series with axis labels (units included by the
//! caller, e.g. `"t (s)"`, `"xs (m)"`); [`save`] writes one chart or a vertical stack
//! of panels, by the file's extension (`.svg` or `.png`), drawn in memory and written by
//! the one write path, [`sprung_write::write`]: a new temporary file at a random name in
//! the same folder, synced and renamed, so a failed plot leaves nothing half-written, and
//! a link or a special file at the target is refused (an existing file is replaced only
//! with `replace`, the commands' `--force`). Long series are thinned to at most [`MAX_POINTS`] points per line
//! (a min/max pair per bucket, so peaks survive) to keep SVG files small.
//!
//! Text is measured (for the layout of both SVG and PNG) and, in PNG, drawn with the font
//! compiled into this crate, DejaVu Sans (`analysis/fonts/DejaVuSans.ttf`, unmodified,
//! its licence in `analysis/fonts/LICENSE-DejaVu`), through plotters' `ab_glyph` backend:
//! no system font library (fontconfig, freetype) and no installed font is needed. It is
//! registered once, as the family [`FONT_FAMILY`], by [`fonts`], which every drawing
//! function of this crate calls before it draws.

use std::fmt;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// The font family every plot's text is set in (an SVG names it in `font-family`).
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans, the font of every plot's text (see the module docs for its licence).
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the compiled-in font as [`FONT_FAMILY`] with plotters, once per process
/// (later calls return the first call's outcome). Every drawing function here and in
/// [`crate::figures`] calls it first; a caller drawing its own plotters charts in this
/// crate's font may too.
///
/// # Errors
/// The font's bytes do not parse (they are compiled in, so this would be a broken build).
pub fn fonts() -> Result<(), PlotError> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Draw(
            "the compiled-in font DejaVu Sans could not be loaded".into(),
        ))
    }
}

/// Most points drawn per series.
pub const MAX_POINTS: usize = 2000;

/// One line.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

/// One panel.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Chart {
    /// Title above the panel.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

impl Chart {
    /// A chart with labels and no series.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn line(mut self, label: &str, x: &[f64], y: &[f64]) -> Chart {
        self.series.push(Series {
            label: label.into(),
            x: x.to_vec(),
            y: y.to_vec(),
        });
        self
    }
}

/// A plot that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (its message: plotters' errors are generic over the
    /// backend, so they are kept as text).
    #[error("plot: {0}")]
    Draw(String),
    /// A series with a non-finite value.
    #[error("plot: series `{0}` has a non-finite value")]
    NonFinite(String),
    /// The file could not be written, or its target is refused (a link, a special file,
    /// a file without `replace`).
    #[error(transparent)]
    File(#[from] sprung_write::WriteError),
    /// The plot's folder does not exist.
    #[error("{}: cannot write the plot: expected an existing folder `{}`", .path.display(), .dir.display())]
    NoFolder {
        /// The plot file.
        path: std::path::PathBuf,
        /// Its folder.
        dir: std::path::PathBuf,
    },
    /// A file name that is neither `.svg` nor `.png`.
    #[error("{}: expected a plot file ending in .svg or .png", .0.display())]
    Extension(std::path::PathBuf),
    /// Drawing a plot file failed.
    #[error("{}: {source}", .path.display())]
    InFile {
        /// The plot file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: Box<PlotError>,
    },
}

fn perr<E: fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Thins a series to about `max` points, keeping each bucket's min and max.
pub fn thin(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= max || max < 4 {
        return (0..n).map(|i| (x[i], y[i])).collect();
    }
    let buckets = max / 2;
    let mut out = Vec::with_capacity(max + 2);
    for b in 0..buckets {
        let (s, e) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if s >= e {
            continue;
        }
        let (mut imin, mut imax) = (s, s);
        for i in s..e {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    if let Some(&last) = out.last() {
        if last.0 != x[n - 1] {
            out.push((x[n - 1], y[n - 1]));
        }
    }
    out
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
        let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    for s in &chart.series {
        if s.x.iter().chain(&s.y).any(|v| !v.is_finite()) {
            return Err(PlotError::NonFinite(s.label.clone()));
        }
    }
    let (x0, x1) = range(chart.series.iter().flat_map(|s| s.x.iter().copied()));
    let (y0, y1) = range(chart.series.iter().flat_map(|s| s.y.iter().copied()));
    let mut c = ChartBuilder::on(area)
        .caption(&chart.title, (FONT_FAMILY, 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(perr)?;
    c.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(perr)?;
    for (i, s) in chart.series.iter().enumerate() {
        let col = COLORS[i % COLORS.len()];
        let pts = thin(&s.x, &s.y, MAX_POINTS);
        c.draw_series(LineSeries::new(pts, col.stroke_width(2)))
            .map_err(perr)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
    }
    if chart.series.len() > 1 || chart.series.iter().any(|s| !s.label.is_empty()) {
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(perr)?;
    }
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    charts: &[Chart],
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    fonts()?;
    root.fill(&WHITE).map_err(perr)?;
    let areas = root.split_evenly((charts.len().max(1), 1));
    for (a, ch) in areas.iter().zip(charts) {
        draw(a, ch)?;
    }
    root.present().map_err(perr)
}

/// Pixel size of a stack of `panels`.
fn size(panels: usize) -> (u32, u32) {
    (900, 360 * panels.max(1) as u32)
}

/// The SVG text of a stack of panels.
///
/// # Errors
/// A non-finite value, or a drawing failure.
pub fn svg(charts: &[Chart]) -> Result<String, PlotError> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size(charts.len())).into_drawing_area();
        draw_all(root, charts)?;
    }
    Ok(s)
}

/// A PNG file of an RGB buffer (8 bits a channel, `size` pixels), in memory.
///
/// # Errors
/// A buffer of the wrong size, or the encoder's failure.
pub fn png_bytes(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(perr)?;
        w.write_image_data(rgb).map_err(perr)?;
    }
    Ok(out)
}

/// An RGB buffer of `size` pixels for `BitMapBackend::with_buffer`.
pub fn rgb_buffer(size: (u32, u32)) -> Vec<u8> {
    vec![0; size.0 as usize * size.1 as usize * 3]
}

/// A stack of panels drawn as an RGB buffer (8 bits a channel) and its size in pixels.
fn bitmap(charts: &[Chart]) -> Result<(Vec<u8>, (u32, u32)), PlotError> {
    let px = size(charts.len());
    let mut buf = rgb_buffer(px);
    draw_all(
        BitMapBackend::with_buffer(&mut buf, px).into_drawing_area(),
        charts,
    )?;
    Ok((buf, px))
}

/// The image format of a plot file, chosen by its extension (case-insensitive): the one
/// rule that [`save`], [`crate::figures::save_plot`] and the commands' early checks read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// `.svg`: vector, text in the file.
    Svg,
    /// `.png`: a bitmap.
    Png,
}

impl ImageFormat {
    /// The format of `path` by its extension.
    ///
    /// # Errors
    /// [`PlotError::Extension`] for a name ending neither in `.svg` nor `.png`.
    pub fn of(path: &Path) -> Result<ImageFormat, PlotError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("svg") => Ok(ImageFormat::Svg),
            Some("png") => Ok(ImageFormat::Png),
            _ => Err(PlotError::Extension(path.to_path_buf())),
        }
    }
}

/// Writes a stack of panels to `path` (`.svg` or `.png`), drawn in memory, then written
/// by [`sprung_write::write`]. `replace`: an existing regular file at `path` may be
/// replaced (`--force`); a link or a special file there is refused anyway.
///
/// # Errors
/// A missing folder, an unknown extension, a refused target, a drawing failure, or an
/// I/O error.
pub fn save(charts: &[Chart], path: &Path, replace: bool) -> Result<(), PlotError> {
    let dir = sprung_write::folder_of(path);
    if !dir.is_dir() {
        return Err(PlotError::NoFolder {
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
        });
    }
    let format = ImageFormat::of(path)?;
    sprung_write::check(path, replace)?;
    let bytes = if format == ImageFormat::Svg {
        svg(charts).map(String::into_bytes)
    } else {
        bitmap(charts).and_then(|(buf, px)| png_bytes(&buf, px))
    };
    let bytes = bytes.map_err(|e| PlotError::InFile {
        path: path.to_path_buf(),
        source: Box::new(e),
    })?;
    sprung_write::write(path, &bytes, replace)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; 100_000];
        y[54_321] = 5.0;
        y[7] = -3.0;
        let t = thin(&x, &y, 1000);
        assert!(t.len() <= 1002);
        assert!(t.iter().any(|p| p.1 == 5.0) && t.iter().any(|p| p.1 == -3.0));
        assert_eq!(t.last().unwrap().0, 99_999.0);
    }

    #[test]
    fn svg_has_labels_and_lines() {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|t| t.sin()).collect();
        let c = Chart::new("Body", "t (s)", "xs (m)").line("ms = 500 kg", &x, &y);
        let s = svg(&[c.clone(), c]).unwrap();
        assert!(s.starts_with("<svg"));
        assert!(s.contains("t (s)") && s.contains("xs (m)") && s.contains("ms = 500 kg"));
        assert!(s.contains("<polyline"));
    }

    /// The PNG's text is drawn with the compiled-in font: a title and the same number
    /// of spaces lay the chart out identically (the caption's height is the font's,
    /// and it is centred), so every pixel that differs between the two renderings is
    /// the title's ink. It must be there, dark, and only in the title band at the top.
    #[test]
    fn the_font_is_registered_and_draws_text() {
        let title = "Heave of the body";
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 1.0, 0.5];
        let with = Chart::new(title, "t (s)", "xs (m)").line("", &x, &y);
        let blank = Chart::new(&" ".repeat(title.len()), "t (s)", "xs (m)").line("", &x, &y);
        let (a, px) = bitmap(&[with]).unwrap();
        let (b, _) = bitmap(&[blank]).unwrap();
        let w = px.0 as usize;
        let mut ink = 0;
        let (mut rows, mut cols) = ((usize::MAX, 0), (usize::MAX, 0));
        for (i, (pa, pb)) in a.chunks(3).zip(b.chunks(3)).enumerate() {
            if pa != pb {
                let (r, c) = (i / w, i % w);
                rows = (rows.0.min(r), rows.1.max(r));
                cols = (cols.0.min(c), cols.1.max(c));
                // Antialiased black text on white: grey levels, no colour.
                assert!(pa[0] == pa[1] && pa[1] == pa[2], "{pa:?} at {r},{c}");
                if pa[0] < 128 {
                    ink += 1;
                }
            }
        }
        assert!(ink > 200, "only {ink} dark pixels of title text");
        assert!(rows.1 < 40, "the title's ink reaches row {}", rows.1);
        // Centred, about 8 px a character at size 18: a few hundred pixels wide.
        assert!(
            cols.0 > 300 && cols.1 < 600 && cols.1 - cols.0 > 100,
            "{cols:?}"
        );
        // Every white pixel of the blank title band stays white.
        assert!(b[..3 * w * rows.0].iter().all(|&v| v == 255));
    }

    #[test]
    fn files_are_written_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("sprung-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = Chart::new("t", "x (m)", "z (m)").line("", &[0.0, 1.0], &[0.0, 1.0]);
        let p = dir.join("a.svg");
        save(std::slice::from_ref(&c), &p, false).unwrap();
        assert!(std::fs::read_to_string(&p).unwrap().contains("</svg>"));
        let png = dir.join("a.png");
        save(std::slice::from_ref(&c), &png, false).unwrap();
        assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
        let bad = Chart::new("t", "x", "z").line("", &[0.0, 1.0], &[0.0, f64::NAN]);
        let q = dir.join("b.svg");
        // A typed cause: the file, then the series.
        let e = save(&[bad], &q, false).unwrap_err();
        assert!(
            matches!(&e, PlotError::InFile { source, .. } if matches!(**source, PlotError::NonFinite(_))),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .ends_with("plot: series `` has a non-finite value"),
            "{e}"
        );
        assert!(!q.exists());
        assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("tmp-")));
        assert!(save(std::slice::from_ref(&c), &dir.join("c.pdf"), false)
            .unwrap_err()
            .to_string()
            .contains(".svg or .png"));
        // An existing plot is replaced only when asked; a link there never.
        let before = std::fs::read(&png).unwrap();
        let e = save(std::slice::from_ref(&c), &png, false).unwrap_err();
        assert!(e.to_string().contains("--force"), "{e}");
        assert_eq!(std::fs::read(&png).unwrap(), before);
        std::fs::write(&p, "old").unwrap();
        save(std::slice::from_ref(&c), &p, true).unwrap();
        assert!(std::fs::read_to_string(&p).unwrap().contains("</svg>"));
        let link = dir.join("link.svg");
        std::os::unix::fs::symlink(&png, &link).unwrap();
        let e = save(std::slice::from_ref(&c), &link, true).unwrap_err();
        assert!(
            matches!(e, PlotError::File(sprung_write::WriteError::Link(_))),
            "{e:?}"
        );
        assert_eq!(std::fs::read(&png).unwrap(), before);
        std::fs::remove_dir_all(&dir).ok();
    }
}
