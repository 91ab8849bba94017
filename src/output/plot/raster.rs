//! A figure as a PNG: what [`AnyBackend`](super::AnyBackend) recorded,
//! replayed onto plotters' bitmap backend at dpi/100 times the logical size
//! (every coordinate, line width, radius and font size scaled; filled
//! areas half-open, so cells side by side still tile), then encoded by the
//! png crate with the resolution in its `pHYs` chunk.

use super::drawn::{pixels, FigureError, Font, Ink, Op, Pen, BASE_DPI};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};
use std::path::Path;

/// Writes `ops`, drawn at logical `size`, as a PNG of `dpi` at `path`.
pub(super) fn write_png(
    path: &Path,
    size: (u32, u32),
    dpi: u32,
    ops: &[Op],
) -> Result<(), FigureError> {
    let (w, h) = pixels(size, dpi)?;
    let mut rgb = vec![255u8; 3 * w as usize * h as usize];
    {
        let mut r = Raster {
            inner: BitMapBackend::with_buffer(&mut rgb, (w, h)),
            scale: dpi as f64 / BASE_DPI as f64,
        };
        for op in ops {
            r.draw(op).map_err(|e| FigureError(e.to_string()))?;
        }
        r.inner.present().map_err(|e| FigureError(e.to_string()))?;
    }
    encode(path, (w, h), dpi, &rgb)
}

/// Encodes `rgb` (8-bit RGB rows) as a PNG saying `dpi` (pixels per metre,
/// as PNG counts them).
fn encode(path: &Path, (w, h): (u32, u32), dpi: u32, rgb: &[u8]) -> Result<(), FigureError> {
    let fail = |e: &dyn std::fmt::Display| {
        FigureError(format!("cannot write the PNG {}: {e}", path.display()))
    };
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let per_metre = (dpi as f64 / 0.0254).round() as u32;
        encoder.set_pixel_dims(Some(png::PixelDimensions {
            xppu: per_metre,
            yppu: per_metre,
            unit: png::Unit::Meter,
        }));
        let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
        writer.write_image_data(rgb).map_err(|e| fail(&e))?;
        writer.finish().map_err(|e| fail(&e))?;
    }
    std::fs::write(path, bytes).map_err(|e| fail(&e))
}

/// Plotters' bitmap backend over a buffer, drawn at `scale` times the
/// logical coordinates.
struct Raster<'a> {
    inner: BitMapBackend<'a>,
    scale: f64,
}

type Drawn = Result<(), DrawingErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

impl Raster<'_> {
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

    fn pen(&self, pen: &Pen) -> Pen {
        let width = pen.width as f64 * self.scale;
        Pen {
            ink: pen.ink,
            width: (width.round() as u32).max(u32::from(pen.width > 0)),
        }
    }

    fn draw(&mut self, op: &Op) -> Drawn {
        match op {
            Op::Pixel(p, ink) => self.pixel(*p, *ink),
            Op::Line(a, z, pen) => {
                let (a, z, pen) = (self.at(*a), self.at(*z), self.pen(pen));
                self.inner.draw_line(a, z, &pen)
            }
            Op::Rect(a, z, pen, fill) => {
                let (a, z, pen) = (self.at(*a), self.at(*z), self.pen(pen));
                self.inner.draw_rect(a, z, &pen, *fill)
            }
            Op::Path(points, pen) => {
                let points: Vec<BackendCoord> = points.iter().map(|p| self.at(*p)).collect();
                let pen = self.pen(pen);
                self.inner.draw_path(points, &pen)
            }
            Op::Circle(c, radius, pen, fill) => {
                let c = self.at(*c);
                let radius = (*radius as f64 * self.scale).round() as u32;
                let pen = self.pen(pen);
                self.inner.draw_circle(c, radius, &pen, *fill)
            }
            Op::Polygon(points, ink) => {
                let points: Vec<BackendCoord> = points.iter().map(|p| self.at(*p)).collect();
                self.inner.fill_polygon(points, &ink.color())
            }
            Op::Text(text, font, pos) => self.text(text, font, *pos),
            Op::Bitmap(pos, size, rgb) => self.blit(*pos, *size, rgb),
        }
    }

    fn pixel(&mut self, point: BackendCoord, ink: Ink) -> Drawn {
        if self.unscaled() {
            return self.inner.draw_pixel(point, ink.color());
        }
        // Filled areas cover [from, to) in plotters' bitmap.
        let (from, to) = (self.at(point), self.at((point.0 + 1, point.1 + 1)));
        self.inner.draw_rect(from, to, &ink.color(), true)
    }

    fn text(&mut self, text: &str, font: &Font, pos: BackendCoord) -> Drawn {
        let desc = FontDesc::new(
            FontFamily::Name(&font.family),
            font.size * self.scale,
            font.style,
        )
        .transform(font.transform.clone());
        let style = TextStyle {
            font: desc,
            color: font.ink.color(),
            pos: font.anchor,
        };
        let at = self.at(pos);
        self.inner.draw_text(text, &style, at)
    }

    /// `src` (RGB, `size` pixels) enlarged by the scale, nearest neighbour.
    fn blit(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Drawn {
        if self.unscaled() {
            return self.inner.blit_bitmap(pos, size, src);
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
        self.inner.blit_bitmap((x0, y0), (w, h), &big)
    }
}
