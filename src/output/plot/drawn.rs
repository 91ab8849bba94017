//! What a figure drew, recorded in the figure's units before it is
//! written: the operations (lines, rectangles, paths, circles, polygons,
//! text, bitmaps), their inks, pens and fonts, the path segments text
//! outlines become, and the resolution rules every format shares.

use plotters::prelude::*;
use plotters_backend::text_anchor::Pos;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle};

/// A figure failed to be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct FigureError(pub(super) String);

/// The resolution figure sizes are given at: a PNG of `--size 1600x900`
/// at this dpi has 1600 × 900 pixels.
pub const BASE_DPI: u32 = 100;

/// The resolutions a PNG may be drawn at.
pub const DPI_RANGE: (u32, u32) = (25, 1200);

/// Most pixels a PNG may have.
pub(super) const MAX_PIXELS: u64 = 400_000_000;

/// A colour with its opacity, as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ink {
    pub rgb: (u8, u8, u8),
    pub alpha: f64,
}

impl From<BackendColor> for Ink {
    fn from(c: BackendColor) -> Ink {
        Ink {
            rgb: c.rgb,
            alpha: c.alpha,
        }
    }
}

impl Ink {
    pub(super) fn color(self) -> BackendColor {
        BackendColor {
            rgb: self.rgb,
            alpha: self.alpha,
        }
    }
}

/// A line style: its ink and width (in the figure's units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Pen {
    pub ink: Ink,
    pub width: u32,
}

impl Pen {
    pub(super) fn of<S: BackendStyle>(style: &S) -> Pen {
        Pen {
            ink: style.color().into(),
            width: style.stroke_width(),
        }
    }
}

impl BackendStyle for Pen {
    fn color(&self) -> BackendColor {
        self.ink.color()
    }

    fn stroke_width(&self) -> u32 {
        self.width
    }
}

/// A text's font and placement, as plotters gave them.
#[derive(Clone)]
pub(super) struct Font {
    pub family: String,
    pub size: f64,
    pub style: FontStyle,
    pub transform: FontTransform,
    pub anchor: Pos,
    pub ink: Ink,
}

/// One thing a figure drew, in the figure's units (pixels at [`BASE_DPI`],
/// points in SVG and PDF).
#[derive(Clone)]
pub(super) enum Op {
    Pixel(BackendCoord, Ink),
    Line(BackendCoord, BackendCoord, Pen),
    Rect(BackendCoord, BackendCoord, Pen, bool),
    Path(Vec<BackendCoord>, Pen),
    Circle(BackendCoord, u32, Pen, bool),
    Polygon(Vec<BackendCoord>, Ink),
    Text(String, Font, BackendCoord),
    Bitmap(BackendCoord, (u32, u32), Vec<u8>),
}

/// A path segment, in figure units (y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Seg {
    Move(f64, f64),
    Line(f64, f64),
    Cubic(f64, f64, f64, f64, f64, f64),
    Close,
}

/// The pixels of a PNG of logical `size` at `dpi`; refused outside [`DPI_RANGE`].
pub(super) fn pixels(size: (u32, u32), dpi: u32) -> Result<(u32, u32), FigureError> {
    let (lo, hi) = DPI_RANGE;
    if !(lo..=hi).contains(&dpi) {
        return Err(FigureError(format!(
            "a resolution of {dpi} dpi is outside {lo} to {hi}"
        )));
    }
    let scale = dpi as f64 / BASE_DPI as f64;
    let px = |n: u32| ((n as f64 * scale).round() as u32).max(1);
    Ok((px(size.0), px(size.1)))
}
