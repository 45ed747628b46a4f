//! The world drawing surface of the map figures: world coordinates in metres mapped to
//! pixels (y up), axes with round ticks in metres along the bottom and the left, and bands
//! below the axes for a legend and captions, wrapped to the figure's width.

use crate::text::{escape, width_px, wrap};
use crate::ticks::{fmt_tick, nice_ticks, tick_step};
use mmr_core::geometry::Point2;
use std::fmt::Write;

/// How a legend entry is drawn.
#[derive(Debug, Clone)]
pub enum Symbol {
    /// A filled square: SVG attributes of the shape (fill, stroke, opacity).
    Area(&'static str),
    /// A line: SVG attributes of the stroke.
    Line(&'static str),
    /// A small disc: SVG attributes of the circle.
    Dot(&'static str),
}

/// World-to-SVG mapping with axes in metres, and the legend and caption bands below them.
pub struct Canvas {
    bounds: [f64; 4],
    scale: f64,
    font_px: f64,
    left: f64,
    top: f64,
    right: f64,
    axis_h: f64,
    x_ticks: Vec<f64>,
    y_ticks: Vec<f64>,
    bands: String,
    bands_h: f64,
    body: String,
}

/// Distance between the image's edge and the legend or caption text (px).
const PAD: f64 = 8.0;

impl Canvas {
    /// A canvas whose longer world side is 800 px.
    pub fn new(bounds: [f64; 4]) -> Self {
        Self::with_size(bounds, 800.0)
    }

    /// A canvas whose longer world side is `size_px`; the fonts scale with it (14 px at
    /// 800, 9 px from 300 down).
    pub fn with_size(bounds: [f64; 4], size_px: f64) -> Self {
        let span = (bounds[2] - bounds[0]).max(bounds[3] - bounds[1]).max(1e-9);
        let scale = size_px / span;
        let font_px = (5.0 + 9.0 * size_px / 800.0).clamp(9.0, 14.0);
        let tick_px = Self::tick_font(font_px);
        let count = |len_px: f64| ((len_px / (7.0 * font_px)).round() as usize).clamp(3, 10);
        let x_ticks = nice_ticks(bounds[0], bounds[2], count((bounds[2] - bounds[0]) * scale));
        let y_ticks = nice_ticks(bounds[1], bounds[3], count((bounds[3] - bounds[1]) * scale));
        let widest = |ticks: &[f64]| {
            let step = tick_step(ticks);
            ticks
                .iter()
                .map(|&v| width_px(&fmt_tick(v, step), tick_px))
                .fold(0.0, f64::max)
        };
        let last_x = x_ticks.last().map_or(0.0, |&v| {
            width_px(&fmt_tick(v, tick_step(&x_ticks)), tick_px)
        });
        Self {
            bounds,
            scale,
            font_px,
            // rotated axis label, gap, the widest tick label, gap, the tick mark
            left: 4.0 + 1.2 * font_px + 4.0 + widest(&y_ticks) + 8.0,
            top: tick_px.max(8.0) + 2.0,
            right: (0.5 * last_x).max(6.0) + 6.0,
            // tick mark, tick labels, axis label
            axis_h: 5.0 + 3.0 + 1.2 * tick_px + 2.0 + 1.2 * font_px + 4.0,
            x_ticks,
            y_ticks,
            bands: String::new(),
            bands_h: 0.0,
            body: String::new(),
        }
    }

    fn tick_font(font_px: f64) -> f64 {
        (0.85 * font_px).max(8.0)
    }

    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The font size of legends and captions (px).
    pub fn font_px(&self) -> f64 {
        self.font_px
    }

    /// Width of the whole figure (px).
    pub fn width(&self) -> f64 {
        self.left + (self.bounds[2] - self.bounds[0]) * self.scale + self.right
    }

    fn axes_bottom(&self) -> f64 {
        self.top + (self.bounds[3] - self.bounds[1]) * self.scale + self.axis_h
    }

    /// World point to pixel coordinates.
    pub fn px(&self, p: Point2) -> (f64, f64) {
        (
            (p[0] - self.bounds[0]) * self.scale + self.left,
            (self.bounds[3] - p[1]) * self.scale + self.top,
        )
    }

    /// A closed polygon with SVG attributes `style`.
    pub fn polygon(&mut self, pts: &[Point2], style: &str) {
        let d = self.points(pts);
        let _ = writeln!(self.body, r#"<polygon points="{d}" {style}/>"#);
    }

    /// Closed rings as one path (a polygon with holes under `fill-rule="evenodd"`).
    pub fn rings(&mut self, rings: &[&[Point2]], style: &str) {
        let d: Vec<String> = rings
            .iter()
            .filter(|r| !r.is_empty())
            .map(|r| format!("M{}Z", self.points(r)))
            .collect();
        let _ = writeln!(self.body, r#"<path d="{}" {style}/>"#, d.join(" "));
    }

    /// An open polyline.
    pub fn polyline(&mut self, pts: &[Point2], style: &str) {
        let d = self.points(pts);
        let _ = writeln!(self.body, r#"<polyline points="{d}" {style}/>"#);
    }

    fn points(&self, pts: &[Point2]) -> String {
        let mut d = String::new();
        for p in pts {
            let (x, y) = self.px(*p);
            let _ = write!(d, "{x:.2},{y:.2} ");
        }
        d.trim_end().to_string()
    }

    /// A circle of radius `r_px` pixels.
    pub fn circle(&mut self, c: Point2, r_px: f64, style: &str) {
        let (x, y) = self.px(c);
        let _ = writeln!(
            self.body,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r_px:.2}" {style}/>"#
        );
    }

    /// A circle of radius `r_m` metres.
    pub fn circle_m(&mut self, c: Point2, r_m: f64, style: &str) {
        self.circle(c, r_m * self.scale, style);
    }

    /// Text at a world point, shifted by `dx` px right and up (`s` is XML-escaped).
    pub fn text(&mut self, p: Point2, dx: f64, s: &str, style: &str) {
        let (x, y) = self.px(p);
        let _ = writeln!(
            self.body,
            r#"<text x="{:.2}" y="{:.2}" {style}>{}</text>"#,
            x + dx,
            y - dx,
            escape(s)
        );
    }

    /// Raw SVG inside the world drawing.
    pub fn raw(&mut self, svg: &str) {
        self.body.push_str(svg);
        self.body.push('\n');
    }

    /// A legend below the axes (and below any earlier band): the entries in rows as wide
    /// as the figure.
    pub fn legend(&mut self, entries: &[(Symbol, &str)]) {
        let fs = self.font_px;
        let row_h = 1.45 * fs;
        let (sym_w, gap) = (1.8 * fs, fs);
        let max_x = self.width() - PAD;
        let y0 = self.axes_bottom() + self.bands_h;
        let (mut x, mut row) = (PAD, 0usize);
        let _ = writeln!(self.bands, r#"<g class="legend" font-size="{fs:.1}">"#);
        for (symbol, label) in entries {
            let w = sym_w + 0.4 * fs + width_px(label, fs);
            if x > PAD && x + w > max_x {
                (x, row) = (PAD, row + 1);
            }
            let cy = y0 + row_h * (row as f64 + 0.5);
            match symbol {
                Symbol::Area(style) => {
                    let _ = writeln!(
                        self.bands,
                        r#"<rect x="{x:.1}" y="{:.1}" width="{sym_w:.1}" height="{:.1}" {style}/>"#,
                        cy - 0.35 * fs,
                        0.7 * fs
                    );
                }
                Symbol::Line(style) => {
                    let _ = writeln!(
                        self.bands,
                        r#"<line x1="{x:.1}" y1="{cy:.1}" x2="{:.1}" y2="{cy:.1}" {style}/>"#,
                        x + sym_w
                    );
                }
                Symbol::Dot(style) => {
                    let _ = writeln!(
                        self.bands,
                        r#"<circle cx="{:.1}" cy="{cy:.1}" r="{:.1}" {style}/>"#,
                        x + 0.5 * sym_w,
                        0.4 * fs
                    );
                }
            }
            let _ = writeln!(
                self.bands,
                r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                x + sym_w + 0.4 * fs,
                cy + 0.35 * fs,
                escape(label)
            );
            x += w + gap;
        }
        self.bands.push_str("</g>\n");
        self.bands_h += row_h * (row as f64 + 1.0) + 0.3 * fs;
    }

    /// A caption below the axes (and below any earlier band), wrapped to the figure's
    /// width; `class` names its `<text>` elements.
    pub fn caption(&mut self, text: &str, class: &str) {
        let fs = self.font_px;
        let line_h = 1.3 * fs;
        let y0 = self.axes_bottom() + self.bands_h;
        for (k, line) in wrap(text, fs, self.width() - 2.0 * PAD).iter().enumerate() {
            let _ = writeln!(
                self.bands,
                r#"<text class="{class}" x="{PAD}" y="{:.1}" font-size="{fs:.1}">{}</text>"#,
                y0 + line_h * (k as f64 + 1.0) - 0.25 * fs,
                escape(line)
            );
            self.bands_h += line_h;
        }
        self.bands_h += 0.3 * fs;
    }

    fn axes(&self) -> String {
        let tick_px = Self::tick_font(self.font_px);
        let (x_lo, y_top) = self.px([self.bounds[0], self.bounds[3]]);
        let (x_hi, y_bottom) = self.px([self.bounds[2], self.bounds[1]]);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r##"<g class="axis" data-axis="x" font-size="{tick_px:.1}" text-anchor="middle" stroke-width="1">"##
        );
        let step = tick_step(&self.x_ticks);
        for &v in &self.x_ticks {
            let (x, _) = self.px([v, self.bounds[1]]);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{y_bottom:.1}" x2="{x:.1}" y2="{:.1}" stroke="#000"/><text class="tick" x="{x:.1}" y="{:.1}">{}</text>"##,
                y_bottom + 5.0,
                y_bottom + 8.0 + tick_px,
                fmt_tick(v, step)
            );
        }
        s.push_str("</g>\n");
        let _ = writeln!(
            s,
            r##"<g class="axis" data-axis="y" font-size="{tick_px:.1}" text-anchor="end" stroke-width="1">"##
        );
        let step = tick_step(&self.y_ticks);
        for &v in &self.y_ticks {
            let (_, y) = self.px([self.bounds[0], v]);
            let _ = writeln!(
                s,
                r##"<line x1="{:.1}" y1="{y:.1}" x2="{x_lo:.1}" y2="{y:.1}" stroke="#000"/><text class="tick" x="{:.1}" y="{:.1}">{}</text>"##,
                x_lo - 5.0,
                x_lo - 8.0,
                y + 0.35 * tick_px,
                fmt_tick(v, step)
            );
        }
        s.push_str("</g>\n");
        let fs = self.font_px;
        let _ = writeln!(
            s,
            r#"<text class="axis-label" x="{:.1}" y="{:.1}" font-size="{fs:.1}" text-anchor="middle">x (m)</text>"#,
            0.5 * (x_lo + x_hi),
            y_bottom + 10.0 + 1.2 * tick_px + fs
        );
        let _ = writeln!(
            s,
            r#"<text class="axis-label" transform="translate({:.1},{:.1}) rotate(-90)" font-size="{fs:.1}" text-anchor="middle">y (m)</text>"#,
            4.0 + fs,
            0.5 * (y_top + y_bottom)
        );
        s
    }

    /// The SVG document.
    pub fn finish(self) -> String {
        let w = self.width();
        let h = self.axes_bottom() + self.bands_h + if self.bands_h > 0.0 { PAD } else { 0.0 };
        // the world drawing is clipped to the bounds (and their outline): a prediction or
        // a formation beyond them does not cover the axes
        let (x0, y0) = self.px([self.bounds[0], self.bounds[3]]);
        let (x1, y1) = self.px([self.bounds[2], self.bounds[1]]);
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"DejaVu Sans, sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<clipPath id=\"world\"><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\"/></clipPath>\n<g clip-path=\"url(#world)\">\n{}</g>\n{}{}</svg>\n",
            x0 - 2.0,
            y0 - 2.0,
            x1 - x0 + 4.0,
            y1 - y0 + 4.0,
            self.body,
            self.axes(),
            self.bands
        )
    }
}
