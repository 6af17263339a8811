//! Chart data: what is drawn, independent of how.

/// How a series is drawn (and its legend swatch: the same, in small).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A polyline through the points.
    Line,
    /// A filled disc at each point.
    Points,
    /// An open circle at each point (for markers that must not hide what lies under).
    Hollow,
    /// A cross at each point.
    Cross,
    /// A dashed polyline through the points (a reference: a tolerance, a target).
    Dashed,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// The points, in drawing order; a non-finite point breaks a line there.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: SeriesStyle,
    /// Palette index (colours are stable per index).
    pub color: usize,
}

/// A 2-D chart: title, axis labels, series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    /// The caption.
    pub title: String,
    /// The x axis label, with its unit.
    pub x_label: String,
    /// The y axis label, with its unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Fixed y range, if any (otherwise fitted to the data with margins).
    pub y_range: Option<(f64, f64)>,
    /// Draw with equal scales on both axes (for geometric views).
    pub equal_aspect: bool,
    /// Fixed x range, if any (otherwise fitted to the data with margins); what lies
    /// outside a fixed range is clipped at the frame.
    pub x_range: Option<(f64, f64)>,
    /// A log10 y axis: points with y ≤ 0 are left out; `y_range` is in the data's units.
    pub y_log: bool,
    /// Lines of text under the plot: what the reader must know to read it (a reference
    /// direction, what was clipped).
    pub notes: Vec<String>,
}

/// The share of a range added at each end as a margin around the data.
pub(crate) const MARGIN: f64 = 0.04;

/// `(lo, hi)` with a margin of [`MARGIN`] at both ends; a flat range is widened by 0.5
/// (by a tenth of its magnitude when that is larger), an empty one is `(0, 1)`.
pub(crate) fn with_margin((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        (0.0, 1.0)
    } else if hi - lo < 1e-9 * (1.0 + lo.abs().max(hi.abs())) {
        let w = (0.1 * lo.abs()).max(0.5);
        (lo - w, hi + w)
    } else {
        let pad = MARGIN * (hi - lo);
        (lo - pad, hi + pad)
    }
}

impl Chart {
    /// The y value as plotted: itself, or its log10 on a log axis (`None` when ≤ 0 there).
    pub(crate) fn plotted_y(&self, y: f64) -> Option<f64> {
        if !self.y_log {
            Some(y)
        } else if y > 0.0 {
            Some(y.log10())
        } else {
            None
        }
    }

    /// The box shown, in plotted units (log10 of y on a log axis):
    /// `((x0, x1), (y0, y1))`; the fixed ranges where set, otherwise the smallest box
    /// holding every point with a margin of 4 % at each side (widened where flat).
    pub fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let mut x = (f64::INFINITY, f64::NEG_INFINITY);
        let mut y = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for &(px, py) in &s.points {
                let Some(py) = self.plotted_y(py) else {
                    continue;
                };
                if px.is_finite() && py.is_finite() {
                    x = (x.0.min(px), x.1.max(px));
                    y = (y.0.min(py), y.1.max(py));
                }
            }
        }
        let y = match self.y_range {
            Some((a, b)) => match (self.plotted_y(a.min(b)), self.plotted_y(a.max(b))) {
                (Some(a), Some(b)) if b > a => (a, b),
                _ => with_margin(y),
            },
            None => with_margin(y),
        };
        let x = match self.x_range {
            Some((a, b)) if b > a => (a, b),
            _ => with_margin(x),
        };
        (x, y)
    }
}

/// The parts of a polyline inside the box `x × y`: each segment cut at the box's edges
/// (Liang–Barsky), consecutive inside parts joined into one run.
pub(crate) fn clip_polyline(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: &(f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    if points.iter().all(inside) {
        return vec![points.to_vec()];
    }
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x.0),
            (dx, x.1 - a.0),
            (-dy, a.1 - y.0),
            (dy, y.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 || !(t0.is_finite() && t1.is_finite()) {
            if run.len() > 1 {
                runs.push(std::mem::take(&mut run));
            }
            run.clear();
            continue;
        }
        let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
        let (p0, p1) = (at(t0), at(t1));
        if run.last() != Some(&p0) {
            if run.len() > 1 {
                runs.push(std::mem::take(&mut run));
            }
            run.clear();
            run.push(p0);
        }
        run.push(p1);
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut run));
        }
    }
    if run.len() > 1 {
        runs.push(run);
    }
    runs
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::{Chart, Series, SeriesStyle, clip_polyline};

    #[test]
    fn clipping_keeps_what_is_inside_and_cuts_at_the_edges() {
        let b = ((0.0, 1.0), (0.0, 1.0));
        // Wholly inside: unchanged.
        let p = vec![(0.1, 0.1), (0.5, 0.9), (0.9, 0.2)];
        assert_eq!(clip_polyline(&p, b.0, b.1), vec![p.clone()]);
        // Out, in, out: one run from edge to edge.
        let p = vec![(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5)];
        assert_eq!(
            clip_polyline(&p, b.0, b.1),
            vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]
        );
        // In, out, in: two runs.
        let p = vec![(0.5, 0.5), (0.5, 3.0), (0.6, 0.5)];
        let runs = clip_polyline(&p, b.0, b.1);
        assert_eq!(runs.len(), 2, "{runs:?}");
        for r in &runs {
            assert!(
                r.iter()
                    .all(|q| (0.0..=1.0).contains(&q.0) && (0.0..=1.0).contains(&q.1))
            );
        }
        // Wholly outside: nothing.
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 2.0)], b.0, b.1).is_empty());
    }

    #[test]
    fn bounds_hold_the_data_with_margins_and_a_log_axis_in_decades() {
        let c = Chart {
            series: vec![Series {
                name: "e".into(),
                points: vec![(0.0, 0.001), (10.0, 10.0), (5.0, 0.0)],
                style: SeriesStyle::Line,
                color: 0,
            }],
            y_log: true,
            ..Chart::default()
        };
        let ((x0, x1), (y0, y1)) = c.bounds();
        assert!(
            (x0 + 0.4).abs() < 1e-12 && (x1 - 10.4).abs() < 1e-12,
            "{x0} {x1}"
        );
        // log10 from -3 to 1, 4 % margins; the y = 0 point is left out.
        assert!(
            (y0 + 3.16).abs() < 1e-12 && (y1 - 1.16).abs() < 1e-12,
            "{y0} {y1}"
        );
    }
}
