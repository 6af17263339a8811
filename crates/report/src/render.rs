//! Drawing a [`Chart`] with plotters into an SVG, and that SVG into a PNG (so both files
//! show the same picture: plotters' own bitmap backend breaks thick lines into dashes).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::chart::{Chart, Series, SeriesStyle, clip_polyline};
use crate::ticks::{Ticks, linear_ticks, log_ticks};
use crate::{ReportError, font, raster};

/// The colours of series, by [`Series::color`] (modulo its length).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Text sizes \[px\].
pub(crate) const TITLE_PX: u32 = 20;
/// Tick labels, legend and notes.
pub(crate) const LABEL_PX: u32 = 13;
/// Height of a note or legend line \[px\].
const LINE_PX: u32 = 18;
/// Width of the y tick label area \[px\].
pub(crate) const Y_LABEL_AREA_PX: u32 = 72;
/// Height of the x tick label area \[px\].
pub(crate) const X_LABEL_AREA_PX: u32 = 42;
/// Pixels per tick at most, along x and along y.
pub(crate) const TICK_SPACING_PX: (u32, u32) = (70, 50);

/// A chart axis: linear over f64, with our own ticks (and so our own labels).
pub(crate) struct Axis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Mesh lines at the ticks only; no light lines between them.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

pub(crate) fn e<E: std::fmt::Display>(err: E) -> String {
    err.to_string()
}

/// The ticks of an axis over `range` drawn `pixels` long.
pub(crate) fn axis_ticks(range: (f64, f64), pixels: u32, spacing: u32, log: bool) -> Ticks {
    let most = (pixels / spacing.max(1)).clamp(2, 12) as usize;
    if log {
        log_ticks(range.0, range.1, most)
    } else {
        linear_ticks(range.0, range.1, most)
    }
}

/// One axis with its ticks, for `build_cartesian_2d`.
pub(crate) fn axis(range: (f64, f64), ticks: &Ticks) -> Axis {
    Axis {
        inner: (range.0..range.1).into(),
        ticks: ticks.values.clone(),
    }
}

/// A plot's frame as drawn: the axis ranges (after [`equalise`] for equal aspect), their
/// ticks, and the plotting area's size \[px\].
pub(crate) struct Frame {
    /// The x range drawn.
    pub x: (f64, f64),
    /// The y range drawn.
    pub y: (f64, f64),
    /// The x axis' ticks.
    pub xt: Ticks,
    /// The y axis' ticks.
    pub yt: Ticks,
    /// The plotting area's width and height \[px\].
    pub plot_px: (u32, u32),
}

/// A chart context over our axes.
pub(crate) type Plot<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// The chart on `area` over `bounds` (`(x, y)` ranges), with our tick label areas: built
/// once to learn the plotting area's size (building draws nothing without a caption),
/// the ranges equalised when `equal_aspect`, the ticks fitted to that size (`y_log`: a
/// log y axis), then built for good.
pub(crate) fn framed<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    bounds: ((f64, f64), (f64, f64)),
    equal_aspect: bool,
    y_log: bool,
) -> Result<(Plot<'a, DB>, Frame), String> {
    let builder = |x: Axis, y: Axis| {
        ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(x, y)
    };
    let none = Ticks {
        values: Vec::new(),
        labels: Vec::new(),
    };
    let (mut x, mut y) = bounds;
    let (pw, ph) = builder(axis(x, &none), axis(y, &none))
        .map_err(e)?
        .plotting_area()
        .dim_in_pixel();
    if equal_aspect {
        (x, y) = equalise(x, y, (pw, ph));
    }
    let xt = axis_ticks(x, pw, TICK_SPACING_PX.0, false);
    let yt = axis_ticks(y, ph, TICK_SPACING_PX.1, y_log);
    let ctx = builder(axis(x, &xt), axis(y, &yt)).map_err(e)?;
    Ok((
        ctx,
        Frame {
            x,
            y,
            xt,
            yt,
            plot_px: (pw, ph),
        },
    ))
}

/// Grows the narrower of the two ranges so that one unit is as long on both axes in a
/// plot of `(w, h)` pixels.
pub(crate) fn equalise(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    (w, h): (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let (pw, ph) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    (
        (cx - scale * pw / 2.0, cx + scale * pw / 2.0),
        (cy - scale * ph / 2.0, cy + scale * ph / 2.0),
    )
}

/// The legend's rows: swatch drawn as the series is, then its name; `area` is a column
/// beside the plot, so the legend never covers data.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[&Series],
    top_px: i32,
) -> Result<(), String> {
    for (i, s) in series.iter().enumerate() {
        let color = PALETTE[s.color % PALETTE.len()];
        let y = top_px + (i as i32) * LINE_PX as i32 + LINE_PX as i32 / 2;
        let (x0, x1) = (6, 30);
        let mid = (x0 + x1) / 2;
        match s.style {
            SeriesStyle::Line => area
                .draw(&PathElement::new(
                    vec![(x0, y), (x1, y)],
                    color.stroke_width(2),
                ))
                .map_err(e)?,
            SeriesStyle::Dashed => {
                for k in 0..3 {
                    let a = x0 + k * 9;
                    area.draw(&PathElement::new(
                        vec![(a, y), (a + 5, y)],
                        color.stroke_width(2),
                    ))
                    .map_err(e)?;
                }
            }
            SeriesStyle::Points => area
                .draw(&Circle::new((mid, y), 4, color.filled()))
                .map_err(e)?,
            SeriesStyle::Hollow => area
                .draw(&Circle::new((mid, y), 5, color.stroke_width(2)))
                .map_err(e)?,
            SeriesStyle::Cross => area
                .draw(&Cross::new((mid, y), 5, color.stroke_width(2)))
                .map_err(e)?,
        }
        area.draw(&Text::new(
            s.name.clone(),
            (x1 + 8, y - LABEL_PX as i32 / 2 - 1),
            (font::FAMILY, LABEL_PX),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// The width a legend of these series takes \[px\].
pub(crate) fn legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[&Series],
) -> u32 {
    let style = TextStyle::from((font::FAMILY, LABEL_PX).into_font());
    let widest = series
        .iter()
        .filter_map(|s| area.estimate_text_size(&s.name, &style).ok())
        .map(|(w, _)| w)
        .max()
        .unwrap_or(0);
    widest + 30 + 8 + 12
}

/// Lines of text at the top left of `area`.
pub(crate) fn draw_notes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    notes: &[String],
    left_px: i32,
) -> Result<(), String> {
    for (i, n) in notes.iter().enumerate() {
        area.draw(&Text::new(
            n.clone(),
            (left_px, 2 + (i as i32) * LINE_PX as i32),
            (font::FAMILY, LABEL_PX),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// Splits off a band of `lines` text lines at the bottom of `area` (none when 0).
pub(crate) fn split_notes<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    lines: usize,
) -> (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>) {
    if lines == 0 {
        return (area, None);
    }
    let (_, h) = area.dim_in_pixel();
    let band = (LINE_PX * lines as u32 + 6).min(h / 3);
    let (top, bottom) = area.split_vertically(h - band);
    (top, Some(bottom))
}

/// Splits off a legend column at the right of `area` for `series` (none if unneeded).
pub(crate) fn split_legend<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    series: &[&Series],
) -> (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>) {
    if series.is_empty() {
        return (area, None);
    }
    let (w, _) = area.dim_in_pixel();
    let lw = legend_width(&area, series).min(w * 2 / 5);
    let (main, legend) = area.split_horizontally(w - lw);
    (main, Some(legend))
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), String> {
    area.fill(&WHITE).map_err(e)?;
    let body = area
        .titled(&chart.title, (font::FAMILY, TITLE_PX))
        .map_err(e)?;
    let (body, notes) = split_notes(body, chart.notes.len());
    // Every named series is in the legend when there is more than one series.
    let named: Vec<&Series> = chart.series.iter().filter(|s| !s.name.is_empty()).collect();
    let named = if chart.series.len() > 1 {
        named
    } else {
        Vec::new()
    };
    let (main, legend) = split_legend(body, &named);

    let (mut ctx, frame) = framed(&main, chart.bounds(), chart.equal_aspect, chart.y_log)?;
    let Frame {
        x: (x0, x1),
        y: (y0, y1),
        xt,
        yt,
        plot_px: (pw, ph),
    } = frame;
    let x_fmt = |v: &f64| xt.label_at(*v);
    let y_fmt = |v: &f64| yt.label_at(*v);
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .label_style((font::FAMILY, LABEL_PX))
        .bold_line_style(BLACK.mix(0.15))
        .light_line_style(TRANSPARENT)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .draw()
        .map_err(e)?;
    // Pixels per unit on each axis, for thinning long series to what can be seen.
    let px = (
        f64::from(pw.max(1)) / (x1 - x0).abs().max(f64::MIN_POSITIVE),
        f64::from(ph.max(1)) / (y1 - y0).abs().max(f64::MIN_POSITIVE),
    );
    let (xr, yr) = ((x0.min(x1), x0.max(x1)), (y0.min(y1), y0.max(y1)));
    for s in &chart.series {
        let color = PALETTE[s.color % PALETTE.len()];
        match s.style {
            SeriesStyle::Line | SeriesStyle::Dashed => {
                // A non-finite point breaks the line; a long line is drawn as runs that
                // never redraw a segment already drawn, each cut at the frame.
                let pieces = s
                    .points
                    .split(|&(x, y)| {
                        !(x.is_finite() && chart.plotted_y(y).is_some_and(f64::is_finite))
                    })
                    .map(|piece| {
                        piece
                            .iter()
                            .filter_map(|&(x, y)| Some((x, chart.plotted_y(y)?)))
                            .collect::<Vec<_>>()
                    });
                for run in pieces.flat_map(|piece| unique_runs(&thin(&piece, px), px)) {
                    for part in clip_polyline(&run, xr, yr) {
                        if s.style == SeriesStyle::Line {
                            ctx.draw_series(LineSeries::new(part, color.stroke_width(2)))
                                .map_err(e)?;
                        } else {
                            ctx.draw_series(DashedLineSeries::new(
                                part,
                                9,
                                6,
                                color.stroke_width(2),
                            ))
                            .map_err(e)?;
                        }
                    }
                }
            }
            SeriesStyle::Points | SeriesStyle::Hollow | SeriesStyle::Cross => {
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .filter_map(|&(x, y)| Some((x, chart.plotted_y(y)?)))
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
                let inside = thin_marks(&pts, px)
                    .into_iter()
                    .filter(|p| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1);
                match s.style {
                    SeriesStyle::Points => ctx
                        .draw_series(inside.map(|p| Circle::new(p, 3, color.filled())))
                        .map(|_| ()),
                    SeriesStyle::Hollow => ctx
                        .draw_series(inside.map(|p| Circle::new(p, 5, color.stroke_width(2))))
                        .map(|_| ()),
                    _ => ctx
                        .draw_series(inside.map(|p| Cross::new(p, 5, color.stroke_width(2))))
                        .map(|_| ()),
                }
                .map_err(e)?;
            }
        }
    }
    if let Some(legend) = legend {
        draw_legend(&legend, &named, 12)?;
    }
    if let Some(notes) = notes {
        draw_notes(&notes, &chart.notes, 12)?;
    }
    area.present().map_err(e)
}

/// The points of a line that differ on the page, so that a trace of a million samples
/// draws (and an SVG holds) a few thousand (a long program's SVG was 18 MB) and looks the
/// same. `px` is pixels per unit on each axis.
///
/// - A series in time order (x never decreasing) keeps, per pixel column, its first and
///   last point and its lowest and highest: the drawn envelope is exact.
/// - Any other line (a path) keeps a point when it lies at least a quarter pixel from the
///   last point kept, on either axis, and always its last point: every point dropped lies
///   within a quarter pixel of one drawn.
pub(crate) fn thin(points: &[(f64, f64)], px: (f64, f64)) -> Vec<(f64, f64)> {
    if points.len() < 2048 {
        return points.to_vec();
    }
    let monotonic = points.windows(2).all(|w| w[0].0 <= w[1].0);
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(8192);
    if monotonic {
        let column = |p: &(f64, f64)| (p.0 * px.0).floor();
        let mut i = 0;
        while i < points.len() {
            let c = column(&points[i]);
            let mut j = i;
            let (mut lo, mut hi) = (i, i);
            while j + 1 < points.len() && column(&points[j + 1]) == c {
                j += 1;
                if points[j].1 < points[lo].1 {
                    lo = j;
                }
                if points[j].1 > points[hi].1 {
                    hi = j;
                }
            }
            let mut keep = [i, lo, hi, j];
            keep.sort_unstable();
            for (n, &k) in keep.iter().enumerate() {
                if n == 0 || keep[n - 1] != k {
                    out.push(points[k]);
                }
            }
            i = j + 1;
        }
    } else {
        for (i, &p) in points.iter().enumerate() {
            let keep = match out.last() {
                None => true,
                Some(&(x, y)) => {
                    ((p.0 - x) * px.0).abs() >= 0.25
                        || ((p.1 - y) * px.1).abs() >= 0.25
                        || i + 1 == points.len()
                }
            };
            if keep {
                out.push(p);
            }
        }
    }
    out
}

/// A line cut into runs that draw each of its segments once: a segment whose ends fall
/// in the same quarter-pixel cells as one already drawn (either way round) is skipped, and
/// the line goes on from its end in a new run. A path that goes back and forth over the
/// same pixels a hundred thousand times is drawn once; any other line is one run.
pub(crate) fn unique_runs(points: &[(f64, f64)], px: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    if points.len() < 2048 {
        return vec![points.to_vec()];
    }
    let cell = |p: &(f64, f64)| {
        (
            (p.0 * px.0 * 4.0).floor() as i64,
            (p.1 * px.1 * 4.0).floor() as i64,
        )
    };
    let mut drawn = std::collections::HashSet::new();
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for &p in points {
        if let Some(last) = run.last() {
            let (a, b) = (cell(last), cell(&p));
            if !drawn.insert((a.min(b), a.max(b))) {
                if run.len() > 1 {
                    runs.push(std::mem::take(&mut run));
                } else {
                    run.clear();
                }
            }
        }
        run.push(p);
    }
    if run.len() > 1 || runs.is_empty() {
        runs.push(run);
    }
    runs
}

/// Markers that land on a pixel already marked are not drawn again (a marker is a few
/// pixels wide: one per pixel looks the same).
pub(crate) fn thin_marks(points: &[(f64, f64)], px: (f64, f64)) -> Vec<(f64, f64)> {
    if points.len() < 2048 {
        return points.to_vec();
    }
    let mut seen = std::collections::HashSet::new();
    points
        .iter()
        .copied()
        .filter(|p| seen.insert(((p.0 * px.0).floor() as i64, (p.1 * px.1).floor() as i64)))
        .collect()
}

/// Registers the font and creates the parent directory of `path`.
pub(crate) fn prepare(path: &Path) -> Result<(), ReportError> {
    font::ensure()?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        output::create_dir_all(dir).map_err(|source| ReportError::Io {
            file: dir.display().to_string(),
            source,
        })?;
    }
    Ok(())
}

/// Draws `chart` into SVG text of `size` pixels.
fn svg_text(chart: &Chart, size: (u32, u32), file: &Path) -> Result<String, ReportError> {
    let mut text = String::new();
    {
        let area = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(&area, chart).map_err(|reason| ReportError::Draw {
            file: file.display().to_string(),
            reason,
        })?;
    }
    Ok(raster::with_crisp_cells(text))
}

/// Writes `bytes` to `path`.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    std::fs::write(path, bytes).map_err(|source| ReportError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// Draws `chart` into a PNG of `size` pixels (its SVG, rasterised).
pub fn render_png(chart: &Chart, path: &Path, size: (u32, u32)) -> Result<(), ReportError> {
    prepare(path)?;
    let svg = svg_text(chart, size, path)?;
    write_file(path, &raster::png_of_svg(&svg, path)?)
}

/// Draws `chart` into an SVG of `size` pixels.
pub fn render_svg(chart: &Chart, path: &Path, size: (u32, u32)) -> Result<(), ReportError> {
    prepare(path)?;
    let svg = svg_text(chart, size, path)?;
    write_file(path, svg.as_bytes())
}

/// Draws `chart` as `<stem>.svg` and the same picture as `<stem>.png`; returns both
/// paths (PNG first).
pub fn render(chart: &Chart, stem: &Path, size: (u32, u32)) -> Result<[PathBuf; 2], ReportError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    prepare(&png)?;
    let text = svg_text(chart, size, &svg)?;
    let bytes = raster::png_of_svg(&text, &png)?;
    write_file(&png, &bytes)?;
    write_file(&svg, text.as_bytes())?;
    Ok([png, svg])
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::{thin, thin_marks};

    /// A deterministic pseudo-random sequence in [0, 1).
    fn noise(n: usize) -> Vec<f64> {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    }

    #[test]
    fn a_time_series_keeps_its_envelope_in_every_pixel_column() {
        let px = (0.01, 100.0); // 100 samples per pixel column
        let y = noise(200_000);
        let pts: Vec<(f64, f64)> = y.iter().enumerate().map(|(i, &v)| (i as f64, v)).collect();
        let kept = thin(&pts, px);
        assert!(kept.len() <= 4 * 2000 + 4, "{}", kept.len());
        assert_eq!(kept.first(), pts.first());
        assert_eq!(kept.last(), pts.last());
        // Per column, the same lowest and highest value.
        let col = |p: &(f64, f64)| (p.0 * px.0).floor() as i64;
        let envelope = |v: &[(f64, f64)]| {
            let mut m = std::collections::BTreeMap::new();
            for p in v {
                let e = m
                    .entry(col(p))
                    .or_insert((f64::INFINITY, f64::NEG_INFINITY));
                e.0 = e.0.min(p.1);
                e.1 = e.1.max(p.1);
            }
            m
        };
        assert_eq!(envelope(&kept), envelope(&pts));
        // In order: a subsequence of the input.
        assert!(kept.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn a_path_keeps_every_point_within_a_quarter_pixel_of_one_drawn() {
        let px = (1000.0, 1000.0);
        let r = noise(20_000);
        // A random walk in small steps (a path, not in x order).
        let mut p = (0.0, 0.0);
        let pts: Vec<(f64, f64)> = r
            .chunks(2)
            .map(|c| {
                p = (p.0 + (c[0] - 0.5) * 1e-4, p.1 + (c[1] - 0.5) * 1e-4);
                p
            })
            .collect();
        let kept = thin(&pts, px);
        assert!(
            kept.len() < pts.len() / 2,
            "{} of {}",
            kept.len(),
            pts.len()
        );
        assert_eq!(kept.last(), pts.last());
        for q in &pts {
            let near = kept.iter().any(|k| {
                ((q.0 - k.0) * px.0).abs() < 0.25 + 1e-9 && ((q.1 - k.1) * px.1).abs() < 0.25 + 1e-9
            });
            assert!(near, "{q:?} is far from every point drawn");
        }
    }

    #[test]
    fn short_series_and_marks_are_kept_whole_and_marks_once_per_pixel() {
        let pts: Vec<(f64, f64)> = (0..100).map(|i| (f64::from(i), 0.0)).collect();
        assert_eq!(thin(&pts, (1.0, 1.0)), pts);
        assert_eq!(thin_marks(&pts, (1.0, 1.0)), pts);
        let many: Vec<(f64, f64)> = (0..10_000).map(|i| (f64::from(i % 10), 0.0)).collect();
        assert_eq!(thin_marks(&many, (1.0, 1.0)).len(), 10);
    }
}

#[cfg(test)]
mod run_tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::unique_runs;

    #[test]
    fn a_path_back_and_forth_is_drawn_once_and_every_segment_is_kept() {
        let px = (100.0, 100.0);
        // A triangle walked 10 000 times.
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.5, 1.0)];
        let pts: Vec<(f64, f64)> = (0..30_001).map(|i| corners[i % 3]).collect();
        let runs = unique_runs(&pts, px);
        let segments: usize = runs.iter().map(|r| r.len() - 1).sum();
        assert_eq!(segments, 3, "{runs:?}");
        // A line that never repeats itself stays one run, point for point.
        let spiral: Vec<(f64, f64)> = (0..5000)
            .map(|i| {
                let t = f64::from(i) * 0.01;
                (t * t.cos(), t * t.sin())
            })
            .collect();
        assert_eq!(unique_runs(&spiral, px), vec![spiral]);
    }
}
