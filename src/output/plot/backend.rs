//! One drawing backend for every figure format, chosen by the file's
//! extension: PNG through plotters' bitmap backend, SVG through its SVG
//! backend, PDF as that SVG converted by svg2pdf (text embedded with the
//! bundled font) when the figure is presented. Every figure module draws on
//! [`AnyBackend`] and so writes all three.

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

/// The backend a figure draws on (see the module's header).
pub enum AnyBackend<'a> {
    /// PNG.
    Bitmap(BitMapBackend<'a>),
    /// SVG.
    Svg(SVGBackend<'a>),
    /// SVG written to `path`, replaced there by its PDF when presented.
    Pdf(SVGBackend<'a>, &'a Path),
}

impl<'a> AnyBackend<'a> {
    /// The backend for `path` (its format by extension) of `size` pixels
    /// (points for SVG and PDF).
    pub fn new(path: &'a Path, size: (u32, u32)) -> Result<AnyBackend<'a>, FigureError> {
        Ok(match Format::of(path) {
            Some(Format::Png) => AnyBackend::Bitmap(BitMapBackend::new(path, size)),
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

/// Calls `$method` on whichever backend `$self` holds.
macro_rules! each {
    ($self:expr, $b:ident => $call:expr) => {
        match $self {
            AnyBackend::Bitmap($b) => $call.map_err(lift),
            AnyBackend::Svg($b) | AnyBackend::Pdf($b, _) => $call.map_err(lift),
        }
    };
}

impl DrawingBackend for AnyBackend<'_> {
    type ErrorType = FigureError;

    fn get_size(&self) -> (u32, u32) {
        match self {
            AnyBackend::Bitmap(b) => b.get_size(),
            AnyBackend::Svg(b) | AnyBackend::Pdf(b, _) => b.get_size(),
        }
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.ensure_prepared())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.present())?;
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
        each!(self, b => b.draw_pixel(point, color))
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.draw_line(from, to, style))
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.draw_rect(upper_left, bottom_right, style, fill))
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.draw_path(path, style))
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.draw_circle(center, radius, style, fill))
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.fill_polygon(vert, style))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        each!(self, b => b.draw_text(text, style, pos))
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<FigureError>> {
        match self {
            AnyBackend::Bitmap(b) => b.estimate_text_size(text, style).map_err(lift),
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
        each!(self, b => b.blit_bitmap(pos, size, src))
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
        assert!(AnyBackend::new(Path::new("x.jpg"), (10, 10)).is_err());
    }
}
