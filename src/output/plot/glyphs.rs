//! Text as the outlines of the bundled font, laid out as plotters lays it
//! out for the bitmap (the same advances, kerning, box and anchors, the
//! baseline half the font size below the box's top), so a figure's text
//! sits in its SVG and PDF where it sits in its PNG.

use super::drawn::{Font, Seg};
use ab_glyph::{Font as _, FontRef, OutlineCurve, Point, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{BackendCoord, FontTransform};
use std::sync::OnceLock;

/// The bundled font, parsed once.
fn bundled() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(super::FONT).expect("the bundled font is valid"))
}

/// The outlines of `text` in `font` placed at `pos`, in figure units.
pub(super) fn outline(text: &str, font: &Font, pos: BackendCoord) -> Vec<Seg> {
    let face = bundled();
    let scaled = face.as_scaled(font.size as f32);
    let s = scaled.h_scale_factor() as f64;
    // The layout box plotters measures (its `estimate_layout`).
    let mut width = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        width += scaled.h_advance(id);
        if let Some(p) = prev {
            width += scaled.kern(p, id);
        }
        prev = Some(id);
    }
    let (width, height) = (width as i32, (font.size / 1.24) as i32);
    let dx = match font.anchor.h_pos {
        HPos::Left => 0,
        HPos::Right => -width,
        HPos::Center => -width / 2,
    };
    let dy = match font.anchor.v_pos {
        VPos::Top => 0,
        VPos::Center => -height / 2,
        VPos::Bottom => -height,
    };
    let place = |x: f64, y: f64| -> (f64, f64) {
        let (x, y) = rotate(&font.transform, x + dx as f64, y + dy as f64);
        (pos.0 as f64 + x, pos.1 as f64 + y)
    };
    let baseline = font.size / 2.0;
    let mut segs = Vec::new();
    let mut pen = 0f64;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id) as f64;
        }
        prev = Some(id);
        if let Some(o) = face.outline(id) {
            let at = |p: Point| place(pen + p.x as f64 * s, baseline - p.y as f64 * s);
            glyph(&o.curves, at, &mut segs);
        }
        pen += scaled.h_advance(id) as f64;
    }
    segs
}

/// One glyph's curves as closed contours (a contour ends where the next
/// curve does not start at its end).
fn glyph(curves: &[OutlineCurve], at: impl Fn(Point) -> (f64, f64), segs: &mut Vec<Seg>) {
    let mut end: Option<Point> = None;
    for curve in curves {
        let start = match curve {
            OutlineCurve::Line(p, _) | OutlineCurve::Quad(p, _, _) | OutlineCurve::Cubic(p, ..) => {
                *p
            }
        };
        if end != Some(start) {
            if end.is_some() {
                segs.push(Seg::Close);
            }
            let (x, y) = at(start);
            segs.push(Seg::Move(x, y));
        }
        match *curve {
            OutlineCurve::Line(_, p1) => {
                let (x, y) = at(p1);
                segs.push(Seg::Line(x, y));
                end = Some(p1);
            }
            OutlineCurve::Quad(p0, p1, p2) => {
                // The quadratic as the cubic that traces it.
                let (a, b, c) = (at(p0), at(p1), at(p2));
                let two_thirds = |from: (f64, f64)| {
                    (
                        from.0 + 2.0 / 3.0 * (b.0 - from.0),
                        from.1 + 2.0 / 3.0 * (b.1 - from.1),
                    )
                };
                let (c1, c2) = (two_thirds(a), two_thirds(c));
                segs.push(Seg::Cubic(c1.0, c1.1, c2.0, c2.1, c.0, c.1));
                end = Some(p2);
            }
            OutlineCurve::Cubic(_, p1, p2, p3) => {
                let (b, c, d) = (at(p1), at(p2), at(p3));
                segs.push(Seg::Cubic(b.0, b.1, c.0, c.1, d.0, d.1));
                end = Some(p3);
            }
        }
    }
    if end.is_some() {
        segs.push(Seg::Close);
    }
}

/// plotters' text rotation (`FontTransform::transform`) on real coordinates.
fn rotate(t: &FontTransform, x: f64, y: f64) -> (f64, f64) {
    match t {
        FontTransform::None => (x, y),
        FontTransform::Rotate90 => (-y, x),
        FontTransform::Rotate180 => (-x, -y),
        FontTransform::Rotate270 => (y, -x),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::drawn::Ink;
    use plotters::style::FontStyle;
    use plotters_backend::text_anchor::Pos;

    fn font(anchor: Pos, transform: FontTransform) -> Font {
        Font {
            family: super::super::FONT_FAMILY.into(),
            size: 20.0,
            style: FontStyle::Normal,
            transform,
            anchor,
            ink: Ink {
                rgb: (0, 0, 0),
                alpha: 1.0,
            },
        }
    }

    fn bounds(segs: &[Seg]) -> (f64, f64, f64, f64) {
        let mut b = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for s in segs {
            if let Seg::Move(x, y) | Seg::Line(x, y) | Seg::Cubic(.., x, y) = *s {
                b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
            }
        }
        b
    }

    /// "o" is two closed contours (the ring and its hole); text right of
    /// its anchor at Left, left of it at Right, and turned by Rotate90
    /// (plotters' y labels) to run downwards from its anchor.
    #[test]
    fn text_is_closed_contours_placed_by_its_anchor() {
        let left = font(Pos::new(HPos::Left, VPos::Top), FontTransform::None);
        let o = outline("o", &left, (100, 100));
        assert_eq!(o.iter().filter(|s| matches!(s, Seg::Move(..))).count(), 2);
        assert_eq!(o.iter().filter(|s| matches!(s, Seg::Close)).count(), 2);
        let (x0, y0, x1, y1) = bounds(&outline("Hz", &left, (100, 100)));
        assert!(x0 >= 100.0 && x1 < 140.0 && x1 > 115.0, "{x0} {x1}");
        // Cap height of 20 px type, baseline 10 px below the anchor.
        assert!(y1 <= 110.5 && y0 > 90.0, "{y0} {y1}");
        let right = font(Pos::new(HPos::Right, VPos::Top), FontTransform::None);
        let (_, _, x1, _) = bounds(&outline("Hz", &right, (100, 100)));
        assert!(x1 <= 100.5 && x1 > 95.0, "{x1}");
        let turned = font(Pos::new(HPos::Left, VPos::Top), FontTransform::Rotate90);
        let (x0, y0, x1, y1) = bounds(&outline("Hz", &turned, (100, 100)));
        assert!(y1 - y0 > x1 - x0, "runs along y");
        assert!(y0 >= 99.5, "{y0}");
        assert!(outline("", &left, (0, 0)).is_empty());
    }
}
