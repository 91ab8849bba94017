//! A figure as vector graphics: what [`AnyBackend`](super::AnyBackend)
//! recorded, turned into filled and stroked paths (text as the bundled
//! font's outlines, [`super::glyphs`]) and written as SVG or as a one-page
//! PDF (through pdf-writer, the page's content compressed). Runs of opaque
//! marks of one kind and one paint (a scatter layer's circles, a heat map's
//! cells, a mesh's lines) become one path, so a dense layer is one element
//! rather than one per mark.

use super::drawn::{FigureError, Ink, Op, Pen, Seg};
use plotters_backend::BackendCoord;
use std::fmt::Write as _;
use std::path::Path;

/// How a path is painted.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Paint {
    Fill(Ink),
    Stroke(Ink, u32),
}

impl Paint {
    fn ink(&self) -> Ink {
        match *self {
            Paint::Fill(i) | Paint::Stroke(i, _) => i,
        }
    }
}

/// What marks may share one path: any two strokes of one paint; fills of
/// one paint only if made the same way (rectangles, circles), so none
/// turns against another and cuts a hole under the non-zero rule.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Stroke,
    Rects,
    Circles,
    /// Never merged: polygons (any orientation) and text (its own label).
    Alone,
}

/// One path to paint, or a bitmap.
enum Item<'a> {
    Path {
        paint: Paint,
        kind: Kind,
        segs: Vec<Seg>,
        label: Option<&'a str>,
    },
    Bitmap(BackendCoord, (u32, u32), &'a [u8]),
}

fn rect(a: BackendCoord, z: BackendCoord) -> Vec<Seg> {
    let (x0, y0, x1, y1) = (a.0 as f64, a.1 as f64, z.0 as f64, z.1 as f64);
    vec![
        Seg::Move(x0, y0),
        Seg::Line(x1, y0),
        Seg::Line(x1, y1),
        Seg::Line(x0, y1),
        Seg::Close,
    ]
}

/// A circle as four cubic arcs (radial error 2.7e-4 of the radius).
fn circle(c: BackendCoord, r: u32) -> Vec<Seg> {
    let (x, y, r) = (c.0 as f64, c.1 as f64, r as f64);
    let k = 0.552_284_749_8 * r;
    vec![
        Seg::Move(x + r, y),
        Seg::Cubic(x + r, y + k, x + k, y + r, x, y + r),
        Seg::Cubic(x - k, y + r, x - r, y + k, x - r, y),
        Seg::Cubic(x - r, y - k, x - k, y - r, x, y - r),
        Seg::Cubic(x + k, y - r, x + r, y - k, x + r, y),
        Seg::Close,
    ]
}

fn polyline(points: &[BackendCoord], close: bool) -> Vec<Seg> {
    let mut segs: Vec<Seg> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (x, y) = (p.0 as f64, p.1 as f64);
            if i == 0 {
                Seg::Move(x, y)
            } else {
                Seg::Line(x, y)
            }
        })
        .collect();
    if close && !segs.is_empty() {
        segs.push(Seg::Close);
    }
    segs
}

/// The paths and bitmaps of `ops`, in drawing order, runs merged (see the
/// module's header). Invisible marks (no ink, no width) are left out.
fn items(ops: &[Op]) -> Vec<Item<'_>> {
    let mut out: Vec<Item> = Vec::new();
    let stroke = |pen: &Pen| Paint::Stroke(pen.ink, pen.width);
    for op in ops {
        let (paint, kind, segs, label) = match op {
            Op::Pixel(p, ink) => (
                Paint::Fill(*ink),
                Kind::Rects,
                rect(*p, (p.0 + 1, p.1 + 1)),
                None,
            ),
            Op::Line(a, z, pen) => (stroke(pen), Kind::Stroke, polyline(&[*a, *z], false), None),
            Op::Rect(a, z, pen, true) => (Paint::Fill(pen.ink), Kind::Rects, rect(*a, *z), None),
            Op::Rect(a, z, pen, false) => (stroke(pen), Kind::Stroke, rect(*a, *z), None),
            Op::Path(points, pen) if points.len() >= 2 => {
                (stroke(pen), Kind::Stroke, polyline(points, false), None)
            }
            Op::Path(..) => continue,
            Op::Circle(c, r, pen, true) => {
                (Paint::Fill(pen.ink), Kind::Circles, circle(*c, *r), None)
            }
            Op::Circle(c, r, pen, false) => (stroke(pen), Kind::Stroke, circle(*c, *r), None),
            Op::Polygon(points, ink) if points.len() >= 3 => {
                (Paint::Fill(*ink), Kind::Alone, polyline(points, true), None)
            }
            Op::Polygon(..) => continue,
            Op::Text(text, font, pos) => {
                let segs = super::glyphs::outline(text, font, *pos);
                (
                    Paint::Fill(font.ink),
                    Kind::Alone,
                    segs,
                    Some(text.as_str()),
                )
            }
            Op::Bitmap(pos, size, rgb) => {
                out.push(Item::Bitmap(*pos, *size, rgb));
                continue;
            }
        };
        let invisible = paint.ink().alpha <= 0.0 || matches!(paint, Paint::Stroke(_, 0));
        if invisible || segs.is_empty() {
            continue;
        }
        if let Some(Item::Path {
            paint: p,
            kind: k,
            segs: s,
            ..
        }) = out.last_mut()
        {
            if *p == paint && *k == kind && kind != Kind::Alone && paint.ink().alpha >= 1.0 {
                s.extend(segs);
                continue;
            }
        }
        out.push(Item::Path {
            paint,
            kind,
            segs,
            label,
        });
    }
    out
}

/// A coordinate with at most two decimals, as short as it reads.
fn num(out: &mut String, v: f64) {
    let r = (v * 100.0).round() / 100.0;
    let _ = if r == r.trunc() {
        write!(out, "{}", r as i64)
    } else {
        write!(out, "{r}")
    };
}

fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            c if c.is_control() => {}
            c => s.push(c),
        }
    }
    s
}

fn svg_path(out: &mut String, segs: &[Seg]) {
    for s in segs {
        match *s {
            Seg::Move(x, y) | Seg::Line(x, y) => {
                out.push(if matches!(s, Seg::Move(..)) { 'M' } else { 'L' });
                num(out, x);
                out.push(' ');
                num(out, y);
            }
            Seg::Cubic(a, b, c, d, e, f) => {
                out.push('C');
                for (i, v) in [a, b, c, d, e, f].into_iter().enumerate() {
                    if i > 0 {
                        out.push(' ');
                    }
                    num(out, v);
                }
            }
            Seg::Close => out.push('Z'),
        }
    }
}

/// An RGB bitmap of `size` as PNG bytes.
fn png_bytes(size: (u32, u32), rgb: &[u8]) -> Result<Vec<u8>, FigureError> {
    let mut bytes = Vec::new();
    let fail = |e: png::EncodingError| FigureError(format!("cannot encode a bitmap: {e}"));
    let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut w = encoder.write_header().map_err(fail)?;
    w.write_image_data(rgb).map_err(fail)?;
    w.finish().map_err(fail)?;
    Ok(bytes)
}

/// The SVG of `ops` drawn at `size` (points).
fn svg(size: (u32, u32), ops: &[Op]) -> Result<String, FigureError> {
    use base64::Engine as _;
    let (w, h) = size;
    let mut out = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    out.push('\n');
    for item in items(ops) {
        match item {
            Item::Path {
                paint, segs, label, ..
            } => {
                out.push_str("<path");
                if let Some(text) = label {
                    let _ = write!(out, r#" role="img" aria-label="{}""#, escape(text));
                }
                out.push_str(r#" d=""#);
                svg_path(&mut out, &segs);
                out.push('"');
                let ink = paint.ink();
                let _ = match paint {
                    Paint::Fill(_) => write!(out, r#" fill="{}""#, hex(ink.rgb)),
                    Paint::Stroke(_, width) => write!(
                        out,
                        r#" fill="none" stroke="{}" stroke-width="{width}""#,
                        hex(ink.rgb)
                    ),
                };
                if ink.alpha < 1.0 {
                    let what = if matches!(paint, Paint::Fill(_)) {
                        "fill"
                    } else {
                        "stroke"
                    };
                    let _ = write!(out, r#" {what}-opacity="{:.3}""#, ink.alpha);
                }
                out.push_str("/>\n");
            }
            Item::Bitmap(pos, size, rgb) => {
                let data = base64::engine::general_purpose::STANDARD.encode(png_bytes(size, rgb)?);
                let _ = writeln!(
                    out,
                    r#"<image x="{}" y="{}" width="{}" height="{}" style="image-rendering:pixelated" href="data:image/png;base64,{data}"/>"#,
                    pos.0, pos.1, size.0, size.1
                );
            }
        }
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// Writes `ops` drawn at `size` as an SVG at `path`.
pub(super) fn write_svg(path: &Path, size: (u32, u32), ops: &[Op]) -> Result<(), FigureError> {
    let text = svg(size, ops)?;
    std::fs::write(path, text)
        .map_err(|e| FigureError(format!("cannot write {}: {e}", path.display())))
}

/// The one-page PDF of `ops` drawn at `size` (points).
fn pdf(size: (u32, u32), ops: &[Op]) -> Vec<u8> {
    use miniz_oxide::deflate::compress_to_vec_zlib;
    use pdf_writer::{Content, Filter, Finish, Name, Pdf, Rect, Ref};
    let (w, h) = (size.0 as f32, size.1 as f32);
    let mut content = Content::new();
    // Figure units have y down from the top: flip the page once.
    content.transform([1.0, 0.0, 0.0, -1.0, 0.0, h]);
    let mut alphas: Vec<f64> = Vec::new();
    let mut bitmaps: Vec<(Vec<u8>, (u32, u32))> = Vec::new();
    let (mut fill, mut stroke, mut width, mut alpha) = (None, None, None, 1.0);
    let channel = |c: u8| c as f32 / 255.0;
    for item in items(ops) {
        match item {
            Item::Path { paint, segs, .. } => {
                let ink = paint.ink();
                if ink.alpha != alpha {
                    let n = alphas
                        .iter()
                        .position(|&a| a == ink.alpha)
                        .unwrap_or_else(|| {
                            alphas.push(ink.alpha);
                            alphas.len() - 1
                        });
                    content.set_parameters(Name(format!("A{n}").as_bytes()));
                    alpha = ink.alpha;
                }
                let (r, g, b) = (channel(ink.rgb.0), channel(ink.rgb.1), channel(ink.rgb.2));
                match paint {
                    Paint::Fill(_) if fill != Some(ink.rgb) => {
                        content.set_fill_rgb(r, g, b);
                        fill = Some(ink.rgb);
                    }
                    Paint::Stroke(_, wd) => {
                        if stroke != Some(ink.rgb) {
                            content.set_stroke_rgb(r, g, b);
                            stroke = Some(ink.rgb);
                        }
                        if width != Some(wd) {
                            content.set_line_width(wd as f32);
                            width = Some(wd);
                        }
                    }
                    _ => {}
                }
                for s in &segs {
                    match *s {
                        Seg::Move(x, y) => content.move_to(x as f32, y as f32),
                        Seg::Line(x, y) => content.line_to(x as f32, y as f32),
                        Seg::Cubic(a, b, c, d, e, f) => content
                            .cubic_to(a as f32, b as f32, c as f32, d as f32, e as f32, f as f32),
                        Seg::Close => content.close_path(),
                    };
                }
                match paint {
                    Paint::Fill(_) => content.fill_nonzero(),
                    Paint::Stroke(..) => content.stroke(),
                };
            }
            Item::Bitmap(pos, size, rgb) => {
                let (x, y, bw, bh) = (pos.0 as f32, pos.1 as f32, size.0 as f32, size.1 as f32);
                content.save_state();
                content.transform([bw, 0.0, 0.0, -bh, x, y + bh]);
                content.x_object(Name(format!("I{}", bitmaps.len()).as_bytes()));
                content.restore_state();
                bitmaps.push((rgb.to_vec(), size));
            }
        }
    }
    let data = compress_to_vec_zlib(&content.finish(), 6);
    let (catalog, tree, page, contents) = (Ref::new(1), Ref::new(2), Ref::new(3), Ref::new(4));
    let first_alpha = 5;
    let first_bitmap = first_alpha + alphas.len() as i32;
    let info = Ref::new(first_bitmap + bitmaps.len() as i32);
    let mut doc = Pdf::new();
    doc.catalog(catalog).pages(tree);
    doc.pages(tree).kids([page]).count(1);
    {
        let mut p = doc.page(page);
        p.parent(tree)
            .media_box(Rect::new(0.0, 0.0, w, h))
            .contents(contents);
        let mut res = p.resources();
        {
            let mut states = res.ext_g_states();
            for n in 0..alphas.len() {
                states.pair(
                    Name(format!("A{n}").as_bytes()),
                    Ref::new(first_alpha + n as i32),
                );
            }
        }
        {
            let mut objects = res.x_objects();
            for n in 0..bitmaps.len() {
                objects.pair(
                    Name(format!("I{n}").as_bytes()),
                    Ref::new(first_bitmap + n as i32),
                );
            }
        }
        res.finish();
        p.finish();
    }
    doc.stream(contents, &data).filter(Filter::FlateDecode);
    for (n, a) in alphas.iter().enumerate() {
        doc.ext_graphics(Ref::new(first_alpha + n as i32))
            .non_stroking_alpha(*a as f32)
            .stroking_alpha(*a as f32);
    }
    for (n, (rgb, size)) in bitmaps.iter().enumerate() {
        let packed = compress_to_vec_zlib(rgb, 6);
        let mut image = doc.image_xobject(Ref::new(first_bitmap + n as i32), &packed);
        image.filter(Filter::FlateDecode);
        image.width(size.0 as i32).height(size.1 as i32);
        image.color_space().device_rgb();
        image.bits_per_component(8);
    }
    let producer = format!("fullcar {}", env!("CARGO_PKG_VERSION"));
    doc.document_info(info)
        .producer(pdf_writer::TextStr(&producer));
    doc.finish()
}

/// Writes `ops` drawn at `size` as a one-page PDF at `path`.
pub(super) fn write_pdf(path: &Path, size: (u32, u32), ops: &[Op]) -> Result<(), FigureError> {
    std::fs::write(path, pdf(size, ops))
        .map_err(|e| FigureError(format!("cannot write {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink(rgb: (u8, u8, u8), alpha: f64) -> Ink {
        Ink { rgb, alpha }
    }

    fn pen(rgb: (u8, u8, u8), alpha: f64) -> Pen {
        Pen {
            ink: ink(rgb, alpha),
            width: 1,
        }
    }

    /// Opaque circles of one colour share one path; a translucent one, a
    /// polygon and a change of colour each start their own.
    #[test]
    fn runs_of_one_paint_become_one_path() {
        let red = pen((255, 0, 0), 1.0);
        let mut ops: Vec<Op> = (0..1000)
            .map(|i| Op::Circle((i, i), 2, red, true))
            .collect();
        ops.push(Op::Circle((0, 0), 2, pen((255, 0, 0), 0.5), true));
        ops.push(Op::Circle((0, 0), 2, pen((255, 0, 0), 0.5), true));
        ops.push(Op::Polygon(vec![(0, 0), (5, 0), (0, 5)], red.ink));
        ops.push(Op::Polygon(vec![(0, 0), (5, 0), (0, 5)], red.ink));
        ops.push(Op::Rect((0, 0), (3, 3), pen((0, 0, 255), 1.0), true));
        ops.push(Op::Line((0, 0), (3, 3), Pen { width: 0, ..red }));
        let items = items(&ops);
        assert_eq!(
            items.len(),
            6,
            "1000 circles, 2 translucent, 2 polygons, a rect"
        );
        let text = svg((100, 100), &ops).unwrap();
        assert_eq!(text.matches("<path").count(), 6);
        assert_eq!(text.matches("fill-opacity=\"0.500\"").count(), 2);
        let pdf = pdf((100, 100), &ops);
        assert!(pdf.starts_with(b"%PDF-"));
        assert!(String::from_utf8_lossy(&pdf).contains("/ca 0.5"));
    }

    #[test]
    fn coordinates_are_written_short() {
        let mut s = String::new();
        for v in [1.0, 2.5, -0.125, 1e-9, 1234.567] {
            num(&mut s, v);
            s.push(' ');
        }
        assert_eq!(s, "1 2.5 -0.13 0 1234.57 ");
        assert_eq!(escape("a<b & \"c\"\u{1b}"), "a&lt;b &amp; &quot;c&quot;");
    }
}
