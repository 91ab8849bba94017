//! One drawing backend for every figure format, chosen by the file's
//! extension: PNG through plotters' bitmap backend, SVG through its SVG
//! backend, PDF as that SVG converted by svg2pdf (text embedded with the
//! bundled font) when the figure is presented. Every figure module draws on
//! [`AnyBackend`] and so writes all three. A PNG at a resolution other than
//! [`BASE_DPI`] is the same figure drawn with dpi/100 times the pixels: the
//! figure modules draw in the logical size, and [`Raster`] scales every
//! coordinate, line width, radius and font size, then records the
//! resolution in the file's `pHYs` chunk.

use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};
use std::path::Path;

/// The figure formats, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A bitmap.
    Png,
    /// Vector graphics for the web and editors.
    Svg,
    /// Vector graphics for papers.
    Pdf,
}

/// The extensions a figure may have.
pub const EXTENSIONS: [&str; 3] = ["png", "svg", "pdf"];

impl Format {
    /// The format of `path` by its extension (any case), if it is one.
    pub fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Format::Png),
            "svg" => Some(Format::Svg),
            "pdf" => Some(Format::Pdf),
            _ => None,
        }
    }
}

/// A figure failed to be drawn or converted.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct FigureError(String);

/// The resolution figure sizes are given at: a PNG of `--size 1600x900`
/// at this dpi has 1600 × 900 pixels.
pub const BASE_DPI: u32 = 100;

/// The resolutions a PNG may be drawn at.
pub const DPI_RANGE: (u32, u32) = (25, 1200);

/// A PNG: plotters' bitmap backend at `scale` times the logical size.
pub struct Raster<'a> {
    inner: BitMapBackend<'a>,
    path: &'a Path,
    logical: (u32, u32),
    scale: f64,
    dpi: u32,
}

/// The backend a figure draws on (see the module's header).
pub enum AnyBackend<'a> {
    /// PNG.
    Bitmap(Raster<'a>),
    /// SVG.
    Svg(SVGBackend<'a>),
    /// SVG written to `path`, replaced there by its PDF when presented.
    Pdf(SVGBackend<'a>, &'a Path),
}

impl<'a> AnyBackend<'a> {
    /// The backend for `path` (its format by extension) of `size` pixels
    /// (points for SVG and PDF).
    pub fn new(path: &'a Path, size: (u32, u32)) -> Result<AnyBackend<'a>, FigureError> {
        AnyBackend::with_dpi(path, size, BASE_DPI)
    }

    /// As [`AnyBackend::new`], a PNG drawn at `dpi` (see the module's header).
    pub fn with_dpi(
        path: &'a Path,
        size: (u32, u32),
        dpi: u32,
    ) -> Result<AnyBackend<'a>, FigureError> {
        Ok(match Format::of(path) {
            Some(Format::Png) => AnyBackend::Bitmap(Raster::new(path, size, dpi)?),
            Some(Format::Svg) => AnyBackend::Svg(SVGBackend::new(path, size)),
            Some(Format::Pdf) => AnyBackend::Pdf(SVGBackend::new(path, size), path),
            None => {
                return Err(FigureError(format!(
                    "{} is no figure format: give a name ending in .png, .svg or .pdf",
                    path.display()
                )))
            }
        })
    }
}

fn lift<E: std::error::Error + Send + Sync>(
    e: DrawingErrorKind<E>,
) -> DrawingErrorKind<FigureError> {
    match e {
        DrawingErrorKind::DrawingError(e) => {
            DrawingErrorKind::DrawingError(FigureError(e.to_string()))
        }
        DrawingErrorKind::FontError(e) => DrawingErrorKind::FontError(e),
    }
}

impl<'a> Raster<'a> {
    fn new(path: &'a Path, logical: (u32, u32), dpi: u32) -> Result<Raster<'a>, FigureError> {
        let (lo, hi) = DPI_RANGE;
        if !(lo..=hi).contains(&dpi) {
            return Err(FigureError(format!(
                "a resolution of {dpi} dpi is outside {lo} to {hi}"
            )));
        }
        let scale = dpi as f64 / BASE_DPI as f64;
        let pixels = |n: u32| ((n as f64 * scale).round() as u32).max(1);
        let (w, h) = (pixels(logical.0), pixels(logical.1));
        if w as u64 * h as u64 > 400_000_000 {
            return Err(FigureError(format!(
                "{} × {} pixels ({}x{} at {dpi} dpi) is too large a PNG; lower --dpi or --size",
                w, h, logical.0, logical.1
            )));
        }
        Ok(Raster {
            inner: BitMapBackend::new(path, (w, h)),
            path,
            logical,
            scale,
            dpi,
        })
    }

    fn unscaled(&self) -> bool {
        self.scale == 1.0
    }

    fn at(&self, (x, y): BackendCoord) -> BackendCoord {
        if self.unscaled() {
            return (x, y);
        }
        let s = self.scale;
        ((x as f64 * s).round() as i32, (y as f64 * s).round() as i32)
    }

    fn stroke<S: BackendStyle>(&self, style: &S) -> Stroke {
        let width = style.stroke_width() as f64 * self.scale;
        Stroke {
            color: style.color(),
            width: (width.round() as u32).max(u32::from(style.stroke_width() > 0)),
        }
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        if self.unscaled() {
            return self.inner.draw_text(text, style, pos).map_err(lift);
        }
        let font = FontDesc::new(style.family(), style.size() * self.scale, style.style())
            .transform(style.transform());
        let scaled = TextStyle {
            font,
            color: style.color(),
            pos: style.anchor(),
        };
        let at = self.at(pos);
        self.inner.draw_text(text, &scaled, at).map_err(lift)
    }

    /// `src` (RGB, `size` pixels) enlarged by the scale, nearest neighbour.
    fn blit(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        if self.unscaled() {
            return self.inner.blit_bitmap(pos, size, src).map_err(lift);
        }
        let (x0, y0) = self.at(pos);
        let (x1, y1) = self.at((pos.0 + size.0 as i32, pos.1 + size.1 as i32));
        let (w, h) = ((x1 - x0).max(0) as u32, (y1 - y0).max(0) as u32);
        let mut big = Vec::with_capacity(3 * w as usize * h as usize);
        for y in 0..h {
            let sy = ((y as f64 / self.scale) as u32).min(size.1.saturating_sub(1));
            for x in 0..w {
                let sx = ((x as f64 / self.scale) as u32).min(size.0.saturating_sub(1));
                let i = 3 * (sy as usize * size.0 as usize + sx as usize);
                big.extend_from_slice(src.get(i..i + 3).unwrap_or(&[0, 0, 0]));
            }
        }
        self.inner.blit_bitmap((x0, y0), (w, h), &big).map_err(lift)
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        self.inner.present().map_err(lift)?;
        record_dpi(self.path, self.dpi).map_err(DrawingErrorKind::DrawingError)
    }
}

/// A line style at the device's scale.
struct Stroke {
    color: BackendColor,
    width: u32,
}

impl BackendStyle for Stroke {
    fn color(&self) -> BackendColor {
        self.color
    }

    fn stroke_width(&self) -> u32 {
        self.width
    }
}

/// The PNG at `path` given a `pHYs` chunk saying `dpi` (pixels per metre,
/// as PNG counts them), right after its header chunk.
fn record_dpi(path: &Path, dpi: u32) -> Result<(), FigureError> {
    let fail = |e: &dyn std::fmt::Display| {
        FigureError(format!(
            "cannot record the resolution of {}: {e}",
            path.display()
        ))
    };
    let mut png = std::fs::read(path).map_err(|e| fail(&e))?;
    const AFTER_HEADER: usize = 8 + 4 + 4 + 13 + 4;
    if png.len() < AFTER_HEADER || &png[12..16] != b"IHDR" {
        return Err(fail(&"not a PNG with its header first"));
    }
    let per_metre = (dpi as f64 / 0.0254).round() as u32;
    let mut chunk = Vec::with_capacity(21);
    chunk.extend_from_slice(&9u32.to_be_bytes());
    let mut body = b"pHYs".to_vec();
    body.extend_from_slice(&per_metre.to_be_bytes());
    body.extend_from_slice(&per_metre.to_be_bytes());
    body.push(1); // the unit is the metre
    chunk.extend_from_slice(&body);
    chunk.extend_from_slice(&crc32fast::hash(&body).to_be_bytes());
    png.splice(AFTER_HEADER..AFTER_HEADER, chunk);
    std::fs::write(path, png).map_err(|e| fail(&e))
}

/// Calls `$method` on whichever backend `$self` holds.
/// `$raster` for a PNG (on the [`Raster`] itself), `$call` on the SVG
/// backend otherwise.
macro_rules! each {
    ($self:expr, $r:ident => $raster:expr, $b:ident => $call:expr) => {
        match $self {
            AnyBackend::Bitmap($r) => $raster,
            AnyBackend::Svg($b) | AnyBackend::Pdf($b, _) => $call.map_err(lift),
        }
    };
}

impl DrawingBackend for AnyBackend<'_> {
    type ErrorType = FigureError;

    fn get_size(&self) -> (u32, u32) {
        match self {
            AnyBackend::Bitmap(r) => r.logical,
            AnyBackend::Svg(b) | AnyBackend::Pdf(b, _) => b.get_size(),
        }
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => r.inner.ensure_prepared().map_err(lift), b => b.ensure_prepared())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => r.present(), b => b.present())?;
        if let AnyBackend::Pdf(_, path) = self {
            to_pdf(path).map_err(DrawingErrorKind::DrawingError)?;
        }
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => {
            if r.unscaled() {
                r.inner.draw_pixel(point, color).map_err(lift)
            } else {
                // Filled areas cover [from, to) in plotters' bitmap.
                let (from, to) = (r.at(point), r.at((point.0 + 1, point.1 + 1)));
                r.inner.draw_rect(from, to, &color, true).map_err(lift)
            }
        }, b => b.draw_pixel(point, color))
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => {
            let (a, z, stroke) = (r.at(from), r.at(to), r.stroke(style));
            r.inner.draw_line(a, z, &stroke).map_err(lift)
        }, b => b.draw_line(from, to, style))
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => {
            let a = r.at(upper_left);
            let z = r.at(bottom_right);
            let stroke = r.stroke(style);
            r.inner.draw_rect(a, z, &stroke, fill).map_err(lift)
        }, b => b.draw_rect(upper_left, bottom_right, style, fill))
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => {
            let points: Vec<BackendCoord> = path.into_iter().map(|p| r.at(p)).collect();
            let stroke = r.stroke(style);
            r.inner.draw_path(points, &stroke).map_err(lift)
        }, b => b.draw_path(path, style))
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => {
            let c = r.at(center);
            let radius = (radius as f64 * r.scale).round() as u32;
            let stroke = r.stroke(style);
            r.inner.draw_circle(c, radius, &stroke, fill).map_err(lift)
        }, b => b.draw_circle(center, radius, style, fill))
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => {
            let points: Vec<BackendCoord> = vert.into_iter().map(|p| r.at(p)).collect();
            let stroke = r.stroke(style);
            r.inner.fill_polygon(points, &stroke).map_err(lift)
        }, b => b.fill_polygon(vert, style))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => r.draw_text(text, style, pos), b => b.draw_text(text, style, pos))
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<FigureError>> {
        match self {
            // At the logical size, in which the figure is laid out.
            AnyBackend::Bitmap(r) => r.inner.estimate_text_size(text, style).map_err(lift),
            AnyBackend::Svg(b) | AnyBackend::Pdf(b, _) => {
                b.estimate_text_size(text, style).map_err(lift)
            }
        }
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, r => r.blit(pos, size, src), b => b.blit_bitmap(pos, size, src))
    }
}

/// The SVG at `path` replaced by its PDF: one page of the figure's size in
/// points, text embedded with the bundled font (plotters names it
/// `sans-serif`).
fn to_pdf(path: &Path) -> Result<(), FigureError> {
    use svg2pdf::usvg;
    let fail = |what: &str, e: &dyn std::fmt::Display| {
        FigureError(format!("{what} {}: {e}", path.display()))
    };
    let svg = std::fs::read_to_string(path).map_err(|e| fail("cannot read back", &e))?;
    let mut options = usvg::Options {
        font_family: "DejaVu Sans".into(),
        ..usvg::Options::default()
    };
    let fonts = options.fontdb_mut();
    fonts.load_font_data(super::FONT.to_vec());
    fonts.set_sans_serif_family("DejaVu Sans");
    let tree =
        usvg::Tree::from_str(&svg, &options).map_err(|e| fail("cannot read the SVG of", &e))?;
    let pdf = svg2pdf::to_pdf(
        &tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions::default(),
    )
    .map_err(|e| fail("cannot convert to PDF", &e))?;
    std::fs::write(path, pdf).map_err(|e| fail("cannot write", &e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Poincaré figure in each format: the PNG has the figure's pixels,
    /// the SVG parses, the PDF is one page of the figure's size in points
    /// with the bundled font embedded.
    #[test]
    fn every_format_is_written_and_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let points: Vec<crate::model::State> = (0..40)
            .map(|i| std::array::from_fn(|j| ((i * (j + 1)) as f64 * 0.37).sin()))
            .collect();
        for ext in EXTENSIONS {
            let path = dir.path().join(format!("p.{ext}"));
            super::super::plot_poincare(&path, &points, "a test: z_s [m]").unwrap();
            let bytes = std::fs::read(&path).unwrap();
            match Format::of(&path).unwrap() {
                Format::Png => {
                    let img = image::load_from_memory(&bytes).unwrap();
                    assert_eq!((img.width(), img.height()), (1600, 900));
                }
                Format::Svg => {
                    let text = String::from_utf8(bytes).unwrap();
                    let tree =
                        svg2pdf::usvg::Tree::from_str(&text, &svg2pdf::usvg::Options::default())
                            .unwrap();
                    assert_eq!(tree.size().width(), 1600.0);
                }
                Format::Pdf => {
                    assert!(bytes.starts_with(b"%PDF-"), "no PDF header");
                    let text = String::from_utf8_lossy(&bytes);
                    let pages =
                        text.matches("/Type /Page").count() - text.matches("/Type /Pages").count();
                    assert_eq!(pages, 1);
                    assert!(text.contains("/MediaBox [0 0 1600 900]"), "page size");
                    assert!(text.contains("DejaVuSans"), "the bundled font embedded");
                }
            }
        }
        assert_eq!(Format::of(Path::new("x.PDF")), Some(Format::Pdf));
        assert!(AnyBackend::with_dpi(Path::new("x.png"), (10, 10), 5).is_err());
    }

    /// At 150 dpi a PNG has 1.5 times the pixels, filled cells side by side
    /// still tile (no gap between them), and the file records 150 dpi.
    #[test]
    fn a_png_at_another_dpi_is_the_same_figure_scaled() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.png");
        let mut b = AnyBackend::with_dpi(&path, (40, 20), 150).unwrap();
        assert_eq!(b.get_size(), (40, 20), "figures draw in the logical size");
        let red = BackendColor {
            alpha: 1.0,
            rgb: (255, 0, 0),
        };
        // A filled rectangle covers [upper left, lower right) in plotters.
        b.draw_rect((0, 0), (10, 10), &red, true).unwrap();
        b.draw_rect((10, 0), (20, 10), &red, true).unwrap();
        b.draw_pixel((20, 0), red).unwrap();
        b.present().unwrap();
        drop(b);
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (60, 30));
        for x in 0..30 {
            for y in 0..15 {
                assert_eq!(img.get_pixel(x, y).0, [255, 0, 0], "({x}, {y})");
            }
        }
        assert_eq!(img.get_pixel(31, 1).0, [255, 0, 0], "a pixel is 1.5 wide");
        assert_ne!(img.get_pixel(32, 0).0, [255, 0, 0]);
        assert_ne!(img.get_pixel(0, 15).0, [255, 0, 0]);
        let bytes = std::fs::read(&path).unwrap();
        let at = bytes.windows(4).position(|w| w == b"pHYs").unwrap();
        assert_eq!(at, 8 + 25 + 4, "right after the header");
        let per_metre = u32::from_be_bytes(bytes[at + 4..at + 8].try_into().unwrap());
        assert_eq!(per_metre, 5906);
        assert!(AnyBackend::new(Path::new("x.jpg"), (10, 10)).is_err());
    }
}
