//! One drawing backend for every figure format, chosen by the file's
//! extension. [`AnyBackend`] records what a figure draws (lines, rectangles,
//! paths, circles, polygons, text, bitmaps) and writes it when the figure is
//! presented: a PNG by replaying it onto plotters' bitmap backend
//! ([`super::raster`]), an SVG or a PDF by writing it as vector paths with
//! every text as the outlines of the bundled font ([`super::vector`]), so
//! a figure reads the same in any viewer, with no font installed. Every
//! figure module draws on [`AnyBackend`] and so writes all three. A PNG at a
//! resolution other than [`BASE_DPI`] is the same figure drawn with dpi/100
//! times the pixels: the figure modules draw in the logical size, the replay
//! scales every coordinate, line width, radius and font size, and the file
//! records the resolution.

use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};
use std::path::Path;

use super::drawn::{pixels, FigureError, Font, Op, Pen, MAX_PIXELS};
pub use super::drawn::{BASE_DPI, DPI_RANGE};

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

/// The backend a figure draws on (see the module's header).
pub struct AnyBackend<'a> {
    path: &'a Path,
    format: Format,
    size: (u32, u32),
    dpi: u32,
    ops: Vec<Op>,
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
        let format = Format::of(path).ok_or_else(|| {
            FigureError(format!(
                "{} is no figure format: give a name ending in .png, .svg or .pdf",
                path.display()
            ))
        })?;
        if format == Format::Png {
            let (w, h) = pixels(size, dpi)?;
            if w as u64 * h as u64 > MAX_PIXELS {
                return Err(FigureError(format!(
                    "{w} × {h} pixels ({}x{} at {dpi} dpi) is too large a PNG; lower its resolution or size",
                    size.0, size.1
                )));
            }
        }
        Ok(AnyBackend {
            path,
            format,
            size,
            dpi,
            ops: Vec::new(),
        })
    }
}

impl DrawingBackend for AnyBackend<'_> {
    type ErrorType = FigureError;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<FigureError>> {
        let ops = std::mem::take(&mut self.ops);
        let written = match self.format {
            Format::Png => super::raster::write_png(self.path, self.size, self.dpi, &ops),
            Format::Svg => super::vector::write_svg(self.path, self.size, &ops),
            Format::Pdf => super::vector::write_pdf(self.path, self.size, &ops),
        };
        written.map_err(DrawingErrorKind::DrawingError)
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        self.ops.push(Op::Pixel(point, color.into()));
        Ok(())
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        self.ops.push(Op::Line(from, to, Pen::of(style)));
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        let op = Op::Rect(upper_left, bottom_right, Pen::of(style), fill);
        self.ops.push(op);
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        let op = Op::Path(path.into_iter().collect(), Pen::of(style));
        self.ops.push(op);
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        self.ops
            .push(Op::Circle(center, radius, Pen::of(style), fill));
        Ok(())
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        let op = Op::Polygon(vert.into_iter().collect(), style.color().into());
        self.ops.push(op);
        Ok(())
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        let font = Font {
            family: style.family().as_str().to_string(),
            size: style.size(),
            style: style.style(),
            transform: style.transform(),
            anchor: style.anchor(),
            ink: style.color().into(),
        };
        self.ops.push(Op::Text(text.to_string(), font, pos));
        Ok(())
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<FigureError>> {
        let want = 3 * size.0 as usize * size.1 as usize;
        if src.len() < want {
            return Err(DrawingErrorKind::DrawingError(FigureError(format!(
                "a bitmap of {}x{} needs {want} bytes, got {}",
                size.0,
                size.1,
                src.len()
            ))));
        }
        self.ops.push(Op::Bitmap(pos, size, src[..want].to_vec()));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a PNG: its size and RGB pixels.
    pub(crate) fn read_png(path: &Path) -> ((u32, u32), Vec<u8>) {
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![
            0;
            reader
                .output_buffer_size()
                .expect("a frame that fits in memory")
        ];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        ((info.width, info.height), buf)
    }

    /// A Poincaré figure in each format: the PNG has the figure's pixels,
    /// the SVG is the figure's size with its text drawn as paths, the PDF
    /// is one page of the figure's size in points.
    #[test]
    fn every_format_is_written_and_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let points: Vec<crate::model::State> = (0..40)
            .map(|i| std::array::from_fn(|j| ((i * (j + 1)) as f64 * 0.37).sin()))
            .collect();
        for ext in EXTENSIONS {
            let path = dir.path().join(format!("p.{ext}"));
            super::super::plot_poincare(
                &path,
                &super::super::Style::default(),
                &points,
                "a test: z_s [m]",
            )
            .unwrap();
            let bytes = std::fs::read(&path).unwrap();
            match Format::of(&path).unwrap() {
                Format::Png => {
                    let (size, _) = read_png(&path);
                    assert_eq!(size, (1600, 900));
                }
                Format::Svg => {
                    let text = String::from_utf8(bytes).unwrap();
                    assert!(text.starts_with("<svg"), "{}", &text[..40]);
                    assert!(text.contains(r#"width="1600" height="900""#));
                    assert!(!text.contains("<text"), "text is drawn as outlines");
                    assert!(text.contains(r#"aria-label="a test: z_s [m]""#));
                    assert!(text.trim_end().ends_with("</svg>"));
                }
                Format::Pdf => {
                    assert!(bytes.starts_with(b"%PDF-"), "no PDF header");
                    let text = String::from_utf8_lossy(&bytes);
                    let pages =
                        text.matches("/Type /Page").count() - text.matches("/Type /Pages").count();
                    assert_eq!(pages, 1);
                    assert!(text.contains("/MediaBox [0 0 1600 900]"), "page size");
                    assert!(text.contains("/FlateDecode"), "compressed content");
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
        let ((w, h), rgb) = read_png(&path);
        assert_eq!((w, h), (60, 30));
        let at = |x: u32, y: u32| {
            let i = 3 * (y * w + x) as usize;
            [rgb[i], rgb[i + 1], rgb[i + 2]]
        };
        for x in 0..30 {
            for y in 0..15 {
                assert_eq!(at(x, y), [255, 0, 0], "({x}, {y})");
            }
        }
        assert_eq!(at(31, 1), [255, 0, 0], "a pixel is 1.5 wide");
        assert_ne!(at(32, 0), [255, 0, 0]);
        assert_ne!(at(0, 15), [255, 0, 0]);
        let bytes = std::fs::read(&path).unwrap();
        let at = bytes.windows(4).position(|w| w == b"pHYs").unwrap();
        assert_eq!(at, 8 + 25 + 4, "right after the header");
        let per_metre = u32::from_be_bytes(bytes[at + 4..at + 8].try_into().unwrap());
        assert_eq!(per_metre, 5906);
        assert!(AnyBackend::new(Path::new("x.jpg"), (10, 10)).is_err());
    }
}
