//! Figures of the ride analyses: Bode plots of frequency responses and the PSD plot of
//! a comfort evaluation, drawn with `plotters` (SVG, or PNG by the file's extension). They
//! live here, at the presentation edge, so that `sprung-ride` computes and this crate draws.

use std::fmt;
use std::path::Path;

use crate::comfort::Comfort;
use crate::frf::{FreqError, Frf};

/// One curve of a Bode plot: a legend label and its response.
pub struct Curve<'a> {
    /// Legend text.
    pub label: String,
    /// The response.
    pub frf: &'a Frf,
}

/// A Bode plot (magnitude on log-log axes above, unwrapped phase below) of one or more
/// responses, as SVG text.
///
/// # Errors
/// Drawing fails (no usable font, or a degenerate range).
pub fn bode_svg(title: &str, curves: &[Curve<'_>]) -> Result<String, FreqError> {
    let mut svg = String::new();
    {
        let root = plotters::prelude::SVGBackend::with_string(&mut svg, PLOT_SIZE);
        draw_bode(root, title, curves)?;
    }
    Ok(svg)
}

/// Writes a Bode plot to `path`, SVG or PNG by its extension, never half-written.
/// `replace`: an existing regular file at `path` may be replaced (`--force`).
///
/// # Errors
/// An extension other than `.svg` or `.png`, a refused target, drawing or writing fails.
pub fn bode_plot(
    path: &Path,
    title: &str,
    curves: &[Curve<'_>],
    replace: bool,
) -> Result<(), FreqError> {
    save_plot(
        path,
        replace,
        |svg| {
            draw_bode(
                plotters::prelude::SVGBackend::with_string(svg, PLOT_SIZE),
                title,
                curves,
            )
        },
        |rgb| {
            draw_bode(
                plotters::prelude::BitMapBackend::with_buffer(rgb, PLOT_SIZE),
                title,
                curves,
            )
        },
    )
}

/// A tick label for a log axis: plain for 1e-3..1e4, else in exponent form.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e4).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// Size of every plot, pixels.
pub const PLOT_SIZE: (u32, u32) = (900, 720);

/// Saves a plot drawn by `svg` (into a string) or `png` (into an RGB buffer of
/// [`PLOT_SIZE`]), chosen by the extension of `path`, by the one write path
/// ([`sprung_write::write`]: a new temporary file beside `path`, synced and renamed; a
/// link or a special file at `path` refused; an existing file replaced only with
/// `replace`).
///
/// # Errors
/// An extension other than `.svg` or `.png`, a refused target, drawing or writing fails.
pub fn save_plot(
    path: &Path,
    replace: bool,
    svg: impl FnOnce(&mut String) -> Result<(), FreqError>,
    png: impl FnOnce(&mut [u8]) -> Result<(), FreqError>,
) -> Result<(), FreqError> {
    let format = crate::plot::ImageFormat::of(path).map_err(|e| FreqError::new(e.to_string()))?;
    let werr = |e: sprung_write::WriteError| FreqError::new(e.to_string());
    let bytes = match format {
        crate::plot::ImageFormat::Svg => {
            sprung_write::check(path, replace).map_err(werr)?;
            let mut s = String::new();
            svg(&mut s)?;
            s.into_bytes()
        }
        crate::plot::ImageFormat::Png => {
            sprung_write::check(path, replace).map_err(werr)?;
            let mut rgb = crate::plot::rgb_buffer(PLOT_SIZE);
            png(&mut rgb)?;
            crate::plot::png_bytes(&rgb, PLOT_SIZE)
                .map_err(|e| FreqError::new(format!("cannot write `{}`: {e}", path.display())))?
        }
    };
    sprung_write::write(path, &bytes, replace).map_err(werr)
}

fn draw_bode<DB: plotters::prelude::DrawingBackend>(
    backend: DB,
    title: &str,
    curves: &[Curve<'_>],
) -> Result<(), FreqError> {
    use plotters::prelude::*;
    let err = |e: &dyn fmt::Display| FreqError::new(format!("plot: {e}"));
    let Some(first) = curves.first() else {
        return Err(FreqError::new("plot: nothing to draw"));
    };
    let f0 = first.frf.freq_hz.first().copied().unwrap_or(0.1);
    let f1 = first.frf.freq_hz.last().copied().unwrap_or(100.0);
    let mags = curves
        .iter()
        .flat_map(|c| c.frf.magnitude.iter().copied())
        .filter(|m| *m > 0.0 && m.is_finite());
    let (mut lo, mut hi) = mags.fold((f64::INFINITY, 0.0f64), |(l, h), m| (l.min(m), h.max(m)));
    if !(lo.is_finite() && hi > 0.0) {
        lo = 1e-3;
        hi = 1.0;
    }
    // Keep at most ten decades below the largest gain visible.
    lo = lo.max(hi * 1e-10) / 1.5;
    hi *= 1.5;
    let ph = curves.iter().flat_map(|c| c.frf.phase_deg.iter().copied());
    let (mut plo, mut phi) = ph.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
        (l.min(p), h.max(p))
    });
    if !(plo.is_finite() && phi.is_finite()) || phi - plo < 1.0 {
        plo -= 10.0;
        phi += 10.0;
    }
    crate::plot::fonts().map_err(|e| FreqError::new(e.to_string()))?;
    {
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(title, (crate::plot::FONT_FAMILY, 20))
            .map_err(|e| err(&e))?;
        let (top, bottom) = root.split_vertically(420);
        let mut mag = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d((f0..f1).log_scale(), (lo..hi).log_scale())
            .map_err(|e| err(&e))?;
        mag.configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc(format!("|H| ({})", first.frf.unit))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, c) in curves.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            mag.draw_series(LineSeries::new(
                c.frf
                    .freq_hz
                    .iter()
                    .zip(&c.frf.magnitude)
                    .filter(|(_, m)| **m > 0.0)
                    .map(|(f, m)| (*f, *m)),
                color.stroke_width(2),
            ))
            .map_err(|e| err(&e))?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        mag.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        let mut phase = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d((f0..f1).log_scale(), plo..phi)
            .map_err(|e| err(&e))?;
        phase
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("phase (deg)")
            .x_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, c) in curves.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            phase
                .draw_series(LineSeries::new(
                    c.frf
                        .freq_hz
                        .iter()
                        .zip(&c.frf.phase_deg)
                        .map(|(f, p)| (*f, *p)),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(())
}

/// The PSD of the weighted output with and without the weighting, and the weighting
/// itself, as SVG.
///
/// # Errors
/// Drawing fails.
pub fn psd_svg(c: &Comfort) -> Result<String, FreqError> {
    let mut svg = String::new();
    {
        let root = plotters::prelude::SVGBackend::with_string(&mut svg, PLOT_SIZE);
        draw_psd(c, root)?;
    }
    Ok(svg)
}

/// Writes the PSD plot to `path`, SVG or PNG by its extension, never half-written.
/// `replace`: an existing regular file at `path` may be replaced (`--force`).
///
/// # Errors
/// A bad extension, a refused target, drawing or writing fails.
pub fn psd_plot(c: &Comfort, path: &std::path::Path, replace: bool) -> Result<(), FreqError> {
    save_plot(
        path,
        replace,
        |svg| {
            draw_psd(
                c,
                plotters::prelude::SVGBackend::with_string(svg, PLOT_SIZE),
            )
        },
        |rgb| {
            draw_psd(
                c,
                plotters::prelude::BitMapBackend::with_buffer(rgb, PLOT_SIZE),
            )
        },
    )
}

fn draw_psd<DB: plotters::prelude::DrawingBackend>(
    c: &Comfort,
    backend: DB,
) -> Result<(), FreqError> {
    use plotters::prelude::*;
    let err = |e: &dyn fmt::Display| FreqError::new(format!("plot: {e}"));
    let f = &c.psd_freq_hz;
    let (f0, f1) = (
        f.first().copied().unwrap_or(0.1),
        f.last().copied().unwrap_or(100.0),
    );
    let w: Vec<f64> = f.iter().map(|&x| c.weighting.magnitude(x)).collect();
    let weighted: Vec<f64> = c.psd.iter().zip(&w).map(|(p, w)| p * w * w).collect();
    let hi = c.psd.iter().chain(&weighted).fold(0.0f64, |m, &v| m.max(v));
    let hi = if hi > 0.0 { hi * 2.0 } else { 1.0 };
    let lo = hi * 1e-8;
    crate::plot::fonts().map_err(|e| FreqError::new(e.to_string()))?;
    {
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let title = format!(
            "{}: {} PSD on {} at {} m/s, a_w = {:.3} m/s^2",
            c.model, c.output, c.road, c.speed, c.a_w
        );
        let root = root
            .titled(&title, (crate::plot::FONT_FAMILY, 18))
            .map_err(|e| err(&e))?;
        let (top, bottom) = root.split_vertically(460);
        let mut ch = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .build_cartesian_2d((f0..f1).log_scale(), (lo..hi).log_scale())
            .map_err(|e| err(&e))?;
        ch.configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("PSD ((m/s^2)^2/Hz)")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        let series = [("unweighted", &c.psd, BLUE), ("weighted", &weighted, RED)];
        for (name, data, color) in series {
            ch.draw_series(LineSeries::new(
                f.iter()
                    .zip(data.iter())
                    .filter(|(_, p)| **p >= lo)
                    .map(|(x, p)| (*x, *p)),
                color.stroke_width(2),
            ))
            .map_err(|e| err(&e))?
            .label(format!("{name} {}", c.output))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        let mut wc = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .build_cartesian_2d((f0..f1).log_scale(), (0.01f64..2.0).log_scale())
            .map_err(|e| err(&e))?;
        wc.configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc(format!("|{}|", c.weighting))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        wc.draw_series(LineSeries::new(
            f.iter().zip(&w).map(|(x, y)| (*x, y.max(0.01))),
            BLACK.stroke_width(2),
        ))
        .map_err(|e| err(&e))?
        .label(format!("ISO 2631-1 {}", c.weighting))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        wc.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(())
}
