//! Heatmaps: a grid of values over a rectangle, drawn as coloured cells beside a colour
//! bar (or, for a grid of categories, a legend of them), with outlines drawn over the
//! cells, into an SVG and the same picture as a PNG.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::chart::{Series, with_margin};
use crate::render::{
    Frame, LABEL_PX, PALETTE, TICK_SPACING_PX, Y_LABEL_AREA_PX, axis, axis_ticks, draw_legend,
    draw_notes, e, framed, split_notes, write_file,
};
use crate::{ReportError, font, raster};

/// Colour scales.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Palette {
    #[default]
    /// Dark violet through blue and green to yellow (viridis), for magnitudes: the
    /// luminance grows monotonically from the low to the high end of the range.
    Sequential,
    /// Blue through white to red, white at 0, for signed values: the scale runs from
    /// `-m` to `m`, `m` the larger magnitude of the two ends of the range.
    Diverging,
}

/// One value of a categorical grid: the cells holding `value` take `color`, and the
/// legend names it.
#[derive(Debug, Clone, PartialEq)]
pub struct Category {
    /// The cell value that stands for the category.
    pub value: f64,
    /// Legend text.
    pub name: String,
    /// The cells' colour `(r, g, b)`.
    pub color: (u8, u8, u8),
}

/// A grid of values over a rectangle, drawn as coloured cells with a colour bar.
///
/// The axes are cropped to the drawn cells and the overlays, with margins.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Heatmap {
    /// The caption.
    pub title: String,
    /// The x axis label, with its unit.
    pub x_label: String,
    /// The y axis label, with its unit.
    pub y_label: String,
    /// The centre of the first column (units of the x axis).
    pub x0: f64,
    /// The column width (units of the x axis, positive).
    pub dx: f64,
    /// The number of columns.
    pub nx: usize,
    /// The centre of the first row (units of the y axis).
    pub y0: f64,
    /// The row height (units of the y axis, positive).
    pub dy: f64,
    /// The number of rows.
    pub ny: usize,
    /// The cell values, row-major: index `iy * nx + ix`; `None` (or a non-finite value)
    /// leaves the cell blank (e.g. unreachable).
    pub values: Vec<Option<f64>>,
    /// The colour bar caption, with its unit.
    pub value_label: String,
    /// The colour scale range; `None` fits it to the data (symmetric about 0 for
    /// [`Palette::Diverging`]).
    pub range: Option<(f64, f64)>,
    /// The colour scale.
    pub palette: Palette,
    /// Draw one unit as long on both axes (for geometric grids).
    pub equal_aspect: bool,
    /// When not empty, the grid is categorical: a cell whose value is a category's takes
    /// its colour (a cell matching none is blank), and a legend of the categories
    /// replaces the colour bar.
    pub categories: Vec<Category>,
    /// Lines and markers drawn over the cells (e.g. the arm's base, the mounting plane),
    /// in the charts' palette, named in a legend under the plot.
    pub overlays: Vec<Series>,
    /// Lines of text under the plot.
    pub notes: Vec<String>,
}

/// Viridis at 0, 1/8, …, 1 (matplotlib's values); interpolated linearly in between.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 45, 123),
    (59, 82, 139),
    (44, 114, 142),
    (33, 145, 140),
    (40, 174, 128),
    (94, 201, 98),
    (173, 220, 48),
    (253, 231, 37),
];

/// The blue end of the diverging scale.
const DIVERGING_LOW: (u8, u8, u8) = (33, 102, 172);
/// The red end of the diverging scale.
const DIVERGING_HIGH: (u8, u8, u8) = (178, 24, 43);
/// The middle (value 0) of the diverging scale.
const DIVERGING_MID: (u8, u8, u8) = (255, 255, 255);

/// The colour returned for a non-finite value.
const NAN_COLOR: (u8, u8, u8) = (255, 255, 255);

/// The width of the colour bar area at the right \[px\] (at most a third of the picture).
const BAR_AREA_WIDTH: u32 = 120;
/// The number of bands the colour bar is drawn with.
const BAR_BANDS: usize = 128;

fn lerp(a: (u8, u8, u8), b: (u8, u8, u8), t: f64) -> (u8, u8, u8) {
    let one = |a: u8, b: u8| {
        let v = f64::from(a) + (f64::from(b) - f64::from(a)) * t;
        // In 0..=255 by construction (t in 0..=1); the cast only drops the fraction.
        v.round().clamp(0.0, 255.0) as u8
    };
    (one(a.0, b.0), one(a.1, b.1), one(a.2, b.2))
}

fn viridis(t: f64) -> (u8, u8, u8) {
    let t = t.clamp(0.0, 1.0);
    let n = (VIRIDIS.len() - 1) as f64;
    let s = t * n;
    // s in 0..=8: the cast is exact after floor.
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    lerp(VIRIDIS[i], VIRIDIS[i + 1], s - i as f64)
}

fn widen((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

impl Heatmap {
    /// The finite values of the grid.
    fn finite_values(&self) -> impl Iterator<Item = f64> + '_ {
        self.values
            .iter()
            .filter_map(|v| v.filter(|v| v.is_finite()))
    }

    /// The colour scale range `(lo, hi)`, `lo < hi`: [`Heatmap::range`] if set (ends put in
    /// order), otherwise the data's min..max (`-m..m` with `m` the largest magnitude for
    /// [`Palette::Diverging`]); widened by 0.5 on each side if flat, `(0, 1)` if there is
    /// no finite value.
    pub fn value_range(&self) -> (f64, f64) {
        let (lo, hi) = match self.range {
            Some((a, b)) => (a.min(b), a.max(b)),
            None => {
                let (lo, hi) = self
                    .finite_values()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        (lo.min(v), hi.max(v))
                    });
                match self.palette {
                    Palette::Sequential => (lo, hi),
                    Palette::Diverging => {
                        let m = lo.abs().max(hi.abs());
                        (-m, m)
                    }
                }
            }
        };
        widen((lo, hi))
    }

    /// The colour of value `v` as `(r, g, b)`; values outside [`Heatmap::value_range`]
    /// take the colour of the nearer end, a non-finite value is white. Deterministic.
    pub fn color_of(&self, v: f64) -> (u8, u8, u8) {
        self.scale().color_of(v)
    }

    /// The colour scale, with its range computed once.
    fn scale(&self) -> Scale {
        let (lo, hi) = self.value_range();
        Scale {
            lo,
            hi,
            palette: self.palette,
        }
    }

    /// Checks the grid's shape; the reason if it is unusable.
    fn check(&self) -> Result<(), String> {
        let cells = self
            .nx
            .checked_mul(self.ny)
            .ok_or_else(|| format!("the grid {} x {} has too many cells", self.nx, self.ny))?;
        if self.values.len() != cells {
            return Err(format!(
                "the heatmap has {} values for a grid of {} x {} = {cells} cells",
                self.values.len(),
                self.nx,
                self.ny
            ));
        }
        for (name, v) in [
            ("x0", self.x0),
            ("dx", self.dx),
            ("y0", self.y0),
            ("dy", self.dy),
        ] {
            if !v.is_finite() {
                return Err(format!("the heatmap's {name} is {v}, not finite"));
            }
        }
        if self.dx <= 0.0 || self.dy <= 0.0 {
            return Err(format!(
                "the heatmap's cell size {} x {} is not positive",
                self.dx, self.dy
            ));
        }
        if let Some((a, b)) = self.range
            && !(a.is_finite() && b.is_finite())
        {
            return Err(format!("the colour range {a}..{b} is not finite"));
        }
        Ok(())
    }

    /// The colour of cell value `v` (`None`: not drawn).
    fn cell_color(&self, scale: &Scale, v: f64) -> Option<(u8, u8, u8)> {
        if self.categories.is_empty() {
            return Some(scale.color_of(v));
        }
        self.categories
            .iter()
            .find(|c| (c.value - v).abs() <= 1e-9 * (1.0 + c.value.abs()))
            .map(|c| c.color)
    }

    /// The box shown: `((x_lo, x_hi), (y_lo, y_hi))`, the drawn cells and the overlays'
    /// points with a margin of 4 % at each side; the whole grid when nothing is drawn.
    pub fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let scale = self.scale();
        let nx = self.nx.max(1);
        let mut x = (f64::INFINITY, f64::NEG_INFINITY);
        let mut y = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, v) in self.values.iter().enumerate() {
            let Some(v) = v.filter(|v| v.is_finite()) else {
                continue;
            };
            if self.cell_color(&scale, v).is_none() {
                continue;
            }
            let (ix, iy) = ((i % nx) as f64, (i / nx) as f64);
            let (xa, ya) = (
                self.x0 + (ix - 0.5) * self.dx,
                self.y0 + (iy - 0.5) * self.dy,
            );
            x = (x.0.min(xa), x.1.max(xa + self.dx));
            y = (y.0.min(ya), y.1.max(ya + self.dy));
        }
        for p in self.overlays.iter().flat_map(|s| &s.points) {
            if p.0.is_finite() && p.1.is_finite() {
                x = (x.0.min(p.0), x.1.max(p.0));
                y = (y.0.min(p.1), y.1.max(p.1));
            }
        }
        if !x.0.is_finite() {
            let ext = |c0: f64, d: f64, n: usize| {
                let lo = c0 - d / 2.0;
                widen((lo, lo + d * n as f64))
            };
            return (
                ext(self.x0, self.dx, self.nx),
                ext(self.y0, self.dy, self.ny),
            );
        }
        (with_margin(x), with_margin(y))
    }
}

/// A colour scale over a fixed range.
#[derive(Debug, Clone, Copy)]
struct Scale {
    lo: f64,
    hi: f64,
    palette: Palette,
}

impl Scale {
    fn color_of(&self, v: f64) -> (u8, u8, u8) {
        if !v.is_finite() {
            return NAN_COLOR;
        }
        let Self { lo, hi, palette } = *self;
        match palette {
            Palette::Sequential => viridis((v - lo) / (hi - lo)),
            Palette::Diverging => {
                let m = lo.abs().max(hi.abs());
                let t = (v / m).clamp(-1.0, 1.0);
                if t < 0.0 {
                    lerp(DIVERGING_MID, DIVERGING_LOW, -t)
                } else {
                    lerp(DIVERGING_MID, DIVERGING_HIGH, t)
                }
            }
        }
    }
}

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, h: &Heatmap) -> Result<(), String> {
    h.check()?;
    area.fill(&WHITE).map_err(e)?;
    let body = area.titled(&h.title, (font::FAMILY, 20)).map_err(e)?;
    let overlays: Vec<&Series> = h.overlays.iter().filter(|s| !s.name.is_empty()).collect();
    let (body, under) = split_notes(body, overlays.len() + h.notes.len());
    let (w, _) = body.dim_in_pixel();
    // A colour bar's column, or one as wide as the longest category name.
    let style = TextStyle::from((font::FAMILY, LABEL_PX).into_font());
    let widest = h
        .categories
        .iter()
        .filter_map(|c| body.estimate_text_size(&c.name, &style).ok())
        .map(|(tw, _)| tw + 40)
        .max()
        .unwrap_or(0);
    let bar_w = BAR_AREA_WIDTH.max(widest).min(w / 3);
    let (main, bar) = body.split_horizontally(w - bar_w);

    let (mut ctx, frame) = framed(&main, h.extent(), h.equal_aspect, false)?;
    let Frame {
        x: (x0, x1),
        y: (y0, y1),
        xt,
        yt,
        ..
    } = frame;
    let scale = h.scale();
    let nx = h.nx.max(1);
    let cells = h.values.iter().enumerate().filter_map(|(i, v)| {
        let v = v.filter(|v| v.is_finite())?;
        let color = h.cell_color(&scale, v)?;
        let (ix, iy) = (i % nx, i / nx);
        let xa = h.x0 + (ix as f64 - 0.5) * h.dx;
        let ya = h.y0 + (iy as f64 - 0.5) * h.dy;
        Some(Rectangle::new(
            [(xa, ya), (xa + h.dx, ya + h.dy)],
            rgb(color).filled(),
        ))
    });
    ctx.draw_series(cells).map_err(e)?;
    // The mesh over the cells: major lines only, faint, so the colours stay readable.
    let x_fmt = |v: &f64| xt.label_at(*v);
    let y_fmt = |v: &f64| yt.label_at(*v);
    ctx.configure_mesh()
        .x_desc(&h.x_label)
        .y_desc(&h.y_label)
        .label_style((font::FAMILY, LABEL_PX))
        .bold_line_style(BLACK.mix(0.18))
        .light_line_style(TRANSPARENT)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .draw()
        .map_err(e)?;
    let (xr, yr) = ((x0.min(x1), x0.max(x1)), (y0.min(y1), y0.max(y1)));
    for s in &h.overlays {
        let color = PALETTE[s.color % PALETTE.len()];
        let style = color.stroke_width(2);
        match s.style {
            crate::SeriesStyle::Line | crate::SeriesStyle::Dashed => {
                for part in crate::chart::clip_polyline(&s.points, xr, yr) {
                    if s.style == crate::SeriesStyle::Line {
                        ctx.draw_series(LineSeries::new(part, style)).map_err(e)?;
                    } else {
                        ctx.draw_series(DashedLineSeries::new(part, 9, 6, style))
                            .map_err(e)?;
                    }
                }
            }
            crate::SeriesStyle::Points => {
                ctx.draw_series(s.points.iter().map(|p| Circle::new(*p, 3, color.filled())))
                    .map_err(e)?;
            }
            crate::SeriesStyle::Hollow => {
                ctx.draw_series(s.points.iter().map(|p| Circle::new(*p, 5, style)))
                    .map_err(e)?;
            }
            crate::SeriesStyle::Cross => {
                ctx.draw_series(s.points.iter().map(|p| Cross::new(*p, 5, style)))
                    .map_err(e)?;
            }
        }
    }
    if h.categories.is_empty() {
        draw_bar(&bar, h)?;
    } else {
        draw_categories(&bar, h)?;
    }
    if let Some(under) = under {
        let left = i32::try_from(Y_LABEL_AREA_PX).unwrap_or(0);
        draw_legend(&under.margin(0, 0, left, 0), &overlays, 0)?;
        let (_, uh) = under.dim_in_pixel();
        let used = overlays.len() as u32 * 18;
        if used < uh {
            let (_, rest) = under.split_vertically(used);
            draw_notes(&rest, &h.notes, left + 6)?;
        }
    }
    area.present().map_err(e)
}

/// The legend of a categorical grid: a swatch and a name per category.
fn draw_categories<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &Heatmap,
) -> Result<(), String> {
    area.draw(&Text::new(
        h.value_label.clone(),
        (4, 14),
        (font::FAMILY, LABEL_PX),
    ))
    .map_err(e)?;
    for (i, c) in h.categories.iter().enumerate() {
        let y = 40 + 24 * i as i32;
        area.draw(&Rectangle::new(
            [(4, y), (22, y + 16)],
            rgb(c.color).filled(),
        ))
        .map_err(e)?;
        area.draw(&Rectangle::new(
            [(4, y), (22, y + 16)],
            BLACK.stroke_width(1),
        ))
        .map_err(e)?;
        area.draw(&Text::new(
            c.name.clone(),
            (28, y + 1),
            (font::FAMILY, LABEL_PX),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// The colour bar: bands of the scale from the low to the high end, ticks at the right.
fn draw_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, h: &Heatmap) -> Result<(), String> {
    let scale = h.scale();
    let (lo, hi) = (scale.lo, scale.hi);
    let (w, bh) = area.dim_in_pixel();
    let ticks = axis_ticks((lo, hi), bh.saturating_sub(64), TICK_SPACING_PX.1, false);
    let mut bar = ChartBuilder::on(area)
        .margin_top(12)
        .margin_bottom(52)
        .margin_left(8)
        .margin_right(10)
        .right_y_label_area_size(w.saturating_sub(8 + 10 + 22).max(1))
        .build_cartesian_2d(0.0..1.0, axis((lo, hi), &ticks))
        .map_err(e)?;
    let step = (hi - lo) / BAR_BANDS as f64;
    bar.draw_series((0..BAR_BANDS).map(|i| {
        let a = lo + step * i as f64;
        let b = if i + 1 == BAR_BANDS { hi } else { a + step };
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            rgb(scale.color_of((a + b) / 2.0)).filled(),
        )
    }))
    .map_err(e)?;
    let fmt = |v: &f64| ticks.label_at(*v);
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .x_labels(0)
        .y_desc(&h.value_label)
        .y_label_formatter(&fmt)
        .label_style((font::FAMILY, LABEL_PX))
        .draw()
        .map_err(e)?;
    bar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, lo), (1.0, hi)],
        BLACK.stroke_width(1),
    )))
    .map_err(e)?;
    Ok(())
}

/// The SVG text of `h` at `size` pixels.
fn svg_text(h: &Heatmap, size: (u32, u32), file: &Path) -> Result<String, ReportError> {
    let mut text = String::new();
    {
        let area = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(&area, h).map_err(|reason| ReportError::Draw {
            file: file.display().to_string(),
            reason,
        })?;
    }
    Ok(raster::with_crisp_cells(text))
}

/// Draws `h` as `<stem>.png` and `<stem>.svg` of `size` pixels (creating the parent
/// directories); returns both paths. A grid whose `values` do not number `nx * ny`, or
/// with a non-finite origin or a non-positive cell size, is a [`ReportError::Draw`].
pub fn render_heatmap(
    h: &Heatmap,
    stem: &Path,
    size: (u32, u32),
) -> Result<[PathBuf; 2], ReportError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    // Refuse a bad grid before creating any file.
    h.check().map_err(|reason| ReportError::Draw {
        file: png.display().to_string(),
        reason,
    })?;
    crate::render::prepare(&png)?;
    let text = svg_text(h, size, &svg)?;
    let bytes = raster::png_of_svg(&text, &png)?;
    write_file(&png, &bytes)?;
    write_file(&svg, text.as_bytes())?;
    Ok([png, svg])
}
