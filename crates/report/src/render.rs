//! Drawing a [`Chart`] with plotters into PNG and SVG.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::chart::{Chart, SeriesStyle};
use crate::{ReportError, font};

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), String> {
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let ((mut x0, mut x1), (mut y0, mut y1)) = chart.bounds();
    if chart.equal_aspect {
        // Grow the narrower range so one metre is as long on both axes.
        let (w, h) = area.dim_in_pixel();
        let (pw, ph) = (
            f64::from(w.saturating_sub(110)).max(1.0),
            f64::from(h.saturating_sub(90)).max(1.0),
        );
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (x0, x1) = (cx - scale * pw / 2.0, cx + scale * pw / 2.0);
        (y0, y1) = (cy - scale * ph / 2.0, cy + scale * ph / 2.0);
    }
    let mut ctx = ChartBuilder::on(area)
        .caption(&chart.title, (font::FAMILY, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .label_style((font::FAMILY, 13))
        .draw()
        .map_err(|e| e.to_string())?;
    // Pixels per unit on each axis, for thinning long series to what can be seen.
    let (w, h) = area.dim_in_pixel();
    let px = (
        f64::from(w.saturating_sub(110)).max(1.0) / (x1 - x0).abs().max(f64::MIN_POSITIVE),
        f64::from(h.saturating_sub(90)).max(1.0) / (y1 - y0).abs().max(f64::MIN_POSITIVE),
    );
    for s in &chart.series {
        let color = PALETTE[s.color % PALETTE.len()];
        let drawn = match s.style {
            SeriesStyle::Line => {
                // A long line as runs that never redraw a segment already drawn; the first
                // run carries the legend entry.
                let runs = unique_runs(&thin(&s.points, px), px);
                let mut first = None;
                for run in runs.iter().skip(1) {
                    ctx.draw_series(LineSeries::new(run.iter().copied(), color.stroke_width(2)))
                        .map_err(|e| e.to_string())?;
                }
                let run = runs.first().cloned().unwrap_or_default();
                first.get_or_insert(
                    ctx.draw_series(LineSeries::new(run, color.stroke_width(2)))
                        .map_err(|e| e.to_string())?,
                );
                first.take()
            }
            SeriesStyle::Points => {
                let pts = thin_marks(&s.points, px);
                Some(
                    ctx.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                        .map_err(|e| e.to_string())?,
                )
            }
        };
        let Some(drawn) = drawn else { continue };
        drawn.label(s.name.clone()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
        });
    }
    if chart.series.len() > 1 {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((font::FAMILY, 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    area.present().map_err(|e| e.to_string())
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

/// Draws `chart` into a PNG of `size` pixels.
pub fn render_png(chart: &Chart, path: &Path, size: (u32, u32)) -> Result<(), ReportError> {
    prepare(path)?;
    let area = BitMapBackend::new(path, size).into_drawing_area();
    draw(&area, chart).map_err(|reason| ReportError::Draw {
        file: path.display().to_string(),
        reason,
    })
}

/// Draws `chart` into an SVG of `size` pixels.
pub fn render_svg(chart: &Chart, path: &Path, size: (u32, u32)) -> Result<(), ReportError> {
    prepare(path)?;
    let area = SVGBackend::new(path, size).into_drawing_area();
    draw(&area, chart).map_err(|reason| ReportError::Draw {
        file: path.display().to_string(),
        reason,
    })
}

/// Draws `chart` as `<stem>.png` and `<stem>.svg`; returns both paths.
pub fn render(chart: &Chart, stem: &Path, size: (u32, u32)) -> Result<[PathBuf; 2], ReportError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    render_png(chart, &png, size)?;
    render_svg(chart, &svg, size)?;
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
