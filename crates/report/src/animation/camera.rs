//! The fixed cameras: a view direction and axis ranges chosen once per animation, so the
//! picture does not jump from frame to frame; and the layout that scales the axis box,
//! one metre as long on every axis, to fill the picture with room for the labels (the
//! renderer and [`Camera::project`] share it).

use std::ops::Range;

use nalgebra::Vector3;
use plotters::coord::CoordTranslate;
use plotters::coord::cartesian::Cartesian3d;
use plotters::coord::ranged3d::{ProjectionMatrix, ProjectionMatrixBuilder};
use plotters::coord::types::RangedCoordf64;

use super::clip::Crossing;

/// The chart's margin inside the picture on every side \[px\].
pub(crate) const MARGIN_PX: i32 = 4;
/// Room left beside the projected axis box for the tick labels \[px\].
const ROOM_SIDE_PX: i32 = 44;
/// Room left above it for the time and the keyframe label \[px\] (and, from above, for
/// the x labels, which the top view puts on its upper edge).
const ROOM_TOP_PX: i32 = 26;
/// Room left below it for the tick labels and the view caption \[px\].
const ROOM_BOTTOM_PX: i32 = 34;
/// The scale of the trial projection that measures the box \[px/m\].
const TRIAL_PX_PER_M: f64 = 1000.0;

/// plotters' 3D coordinates of a chart: base-frame (x, z, −y).
pub(crate) type Coord3d = Cartesian3d<RangedCoordf64, RangedCoordf64, RangedCoordf64>;

/// Where the animation is seen from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum View {
    /// From the front right, above (yaw 35°, elevation 30°).
    #[default]
    Iso,
    /// From the robot's right side (−y), level: x to the right, z up.
    Side,
    /// From above: x to the right, y up.
    Top,
}

impl View {
    /// The name used on the command line and in captions.
    pub fn name(self) -> &'static str {
        match self {
            View::Iso => "iso",
            View::Side => "side",
            View::Top => "top",
        }
    }

    /// The room left above the projected axis box \[px\].
    fn room_top_px(self) -> i32 {
        match self {
            View::Top => ROOM_TOP_PX + 22,
            View::Iso | View::Side => ROOM_TOP_PX,
        }
    }

    /// Whether the view looks along the base axis `k` (0 x, 1 y, 2 z), which then has no
    /// labels.
    pub(crate) fn looks_along(self, k: usize) -> bool {
        matches!((self, k), (View::Side, 1) | (View::Top, 2))
    }

    /// plotters' projection angles (yaw, pitch) \[rad\]. With the chart axes (x, z, −y) of
    /// the base frame, yaw ψ turns the viewer about z from −y toward +x and pitch φ raises
    /// it: the direction toward the viewer is (cos φ sin ψ, −cos φ cos ψ, sin φ).
    pub(crate) fn yaw_pitch(self) -> (f64, f64) {
        match self {
            View::Iso => (35f64.to_radians(), 30f64.to_radians()),
            View::Side => (0.0, 0.0),
            View::Top => (0.0, std::f64::consts::FRAC_PI_2),
        }
    }
}

/// How far the axis box reaches beyond everything it frames \[m\].
pub const CAMERA_PADDING_M: f64 = 0.03;
/// The smallest side of the axis box \[m\].
const MIN_SPAN_M: f64 = 0.05;
/// How far below the mounting plane something may reach (a fingertip's corner at a grasp
/// near the floor) with the box's floor still at z = 0 (it is cut there) \[m\].
const FLOOR_SLACK_M: f64 = 0.005;

/// A fixed camera: the view and the axis ranges in the base frame.
///
/// The ranges form a box that holds every point it was fitted to plus a padding; its
/// floor is the mounting plane z = 0 unless something goes well below it. One metre is as
/// long on every axis: the renderer scales the box to fill the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Where it looks from.
    pub view: View,
    /// x range \[m\].
    pub x: (f64, f64),
    /// y range \[m\].
    pub y: (f64, f64),
    /// z range \[m\].
    pub z: (f64, f64),
    /// What becomes of a solid that crosses the box's walls.
    pub crossing: Crossing,
}

impl Camera {
    /// The camera for `view` whose box holds every point of `points` (base frame \[m\])
    /// with `padding_m` around them; its floor is z = 0 unless they go more than
    /// [`FLOOR_SLACK_M`] below it.
    pub(crate) fn fit(
        view: View,
        points: impl IntoIterator<Item = Vector3<f64>>,
        padding_m: f64,
    ) -> Camera {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in points {
            if p.iter().all(|c| c.is_finite()) {
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
        }
        if lo.x > hi.x {
            (lo, hi) = (Vector3::zeros(), Vector3::zeros());
        }
        let range = |a: f64, b: f64| {
            let half = ((b - a) / 2.0 + padding_m).max(MIN_SPAN_M / 2.0);
            let c = (a + b) / 2.0;
            (c - half, c + half)
        };
        let z0 = if lo.z < -FLOOR_SLACK_M {
            lo.z - padding_m
        } else {
            0.0
        };
        let z1 = (hi.z.max(z0) + padding_m).max(z0 + MIN_SPAN_M);
        Camera {
            view,
            x: range(lo.x, hi.x),
            y: range(lo.y, hi.y),
            z: (z0, z1),
            crossing: Crossing::Cut,
        }
    }

    /// Whether the view from above is turned a quarter so that y runs across the
    /// picture (x down it): when the box is longer in y than in x, so that its longer side
    /// lies along the picture's wider side.
    pub fn turned(&self) -> bool {
        self.view == View::Top && self.y.1 - self.y.0 > self.x.1 - self.x.0
    }

    /// The projection's angles (yaw, pitch) \[rad\]: the view's, the view from above
    /// turned a quarter when [`Camera::turned`].
    pub(crate) fn yaw_pitch(&self) -> (f64, f64) {
        let (yaw, pitch) = self.view.yaw_pitch();
        if self.turned() {
            (yaw + std::f64::consts::FRAC_PI_2, pitch)
        } else {
            (yaw, pitch)
        }
    }

    /// The chart's axis ranges: base-frame x, z and −y \[m\].
    fn chart_ranges(&self) -> [Range<f64>; 3] {
        [self.x.0..self.x.1, self.z.0..self.z.1, -self.y.1..-self.y.0]
    }

    /// The pixel lengths of the chart's axes at `px_per_m` (the same scale on each).
    fn axis_pixels(&self, px_per_m: f64) -> (i32, i32, i32) {
        let [a, b, c] = self.chart_ranges().map(|r| {
            // The spans are metres and the scale some thousands: far inside i32.
            ((r.end - r.start) * px_per_m).round().max(1.0) as i32
        });
        (a, b, c)
    }

    /// The projection for axes of `sizes` pixels: the view's yaw and pitch, scale 1, the
    /// box's centre at `centre` on the picture \[px\].
    pub(crate) fn projection(
        &self,
        sizes: (i32, i32, i32),
        centre: (i32, i32),
    ) -> impl FnOnce(ProjectionMatrixBuilder) -> ProjectionMatrix {
        let (yaw, pitch) = self.yaw_pitch();
        move |mut pb| {
            pb.yaw = yaw;
            pb.pitch = pitch;
            pb.scale = 1.0;
            pb.set_pivot((sizes.0 / 2, sizes.1 / 2, sizes.2 / 2), centre);
            pb.into_matrix()
        }
    }

    /// The chart's coordinates at scale `px_per_m` with the box's centre at `centre`.
    fn coord_at(
        &self,
        area: (Range<i32>, Range<i32>),
        px_per_m: f64,
        centre: (i32, i32),
    ) -> (Coord3d, (i32, i32, i32)) {
        let [x, z, ny] = self.chart_ranges();
        let sizes = self.axis_pixels(px_per_m);
        let mut coord = Coord3d::with_projection(x, z, ny, area.clone(), |pb| pb.into_matrix());
        coord.set_coord_pixel_range(area.0.clone(), area.1.clone(), sizes);
        coord.set_projection(area.0, area.1, self.projection(sizes, centre));
        (coord, sizes)
    }

    /// How the box is laid out on a chart area of these pixel ranges: the axes' pixel
    /// lengths and where the box's centre goes, so that the projected box, with room for
    /// the labels and captions around it, fills the picture.
    pub(crate) fn layout(&self, area: (Range<i32>, Range<i32>)) -> ((i32, i32, i32), (i32, i32)) {
        let (k, centre) = self.scale_and_centre(area);
        (self.axis_pixels(k), centre)
    }

    /// The scale \[px/m\] and the box's centre \[px\] of [`Camera::layout`].
    fn scale_and_centre(&self, area: (Range<i32>, Range<i32>)) -> (f64, (i32, i32)) {
        let middle = (
            (area.0.start + area.0.end) / 2,
            (area.1.start + area.1.end) / 2,
        );
        let (trial, _) = self.coord_at(area.clone(), TRIAL_PX_PER_M, middle);
        let (mut lo, mut hi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        for i in 0..8 {
            let pick = |bit: usize, (a, b): (f64, f64)| if i & bit == 0 { a } else { b };
            let p = (pick(1, self.x), pick(2, self.z), -pick(4, self.y));
            let (u, v) = trial.translate(&p);
            lo = (lo.0.min(u), lo.1.min(v));
            hi = (hi.0.max(u), hi.1.max(v));
        }
        let (w, h) = (
            f64::from(hi.0 - lo.0).max(1.0),
            f64::from(hi.1 - lo.1).max(1.0),
        );
        let room_w = f64::from(area.0.end - area.0.start - 2 * ROOM_SIDE_PX).max(16.0);
        let top = self.view.room_top_px();
        let room_h = f64::from(area.1.end - area.1.start - top - ROOM_BOTTOM_PX).max(16.0);
        let k = TRIAL_PX_PER_M * (room_w / w).min(room_h / h);
        let centre = (middle.0, middle.1 + (top - ROOM_BOTTOM_PX) / 2);
        (k, centre)
    }

    /// The chart coordinates of a picture of `size` \[px\] (what the renderer draws with).
    pub(crate) fn coord(&self, size: (u32, u32)) -> Coord3d {
        let area = chart_area(size);
        let (k, centre) = self.scale_and_centre(area.clone());
        self.coord_at(area, k, centre).0
    }

    /// Where a base-frame point \[m\] lands on a picture of `size` drawn with this camera
    /// \[px from the top left\].
    pub fn project(&self, size: (u32, u32), p: &Vector3<f64>) -> (i32, i32) {
        self.coord(size).translate(&(p.x, p.z, -p.y))
    }

    /// Whether the box holds `p` (within `tolerance_m`).
    pub fn holds(&self, p: &Vector3<f64>, tolerance_m: f64) -> bool {
        let inside = |v: f64, (a, b): (f64, f64)| v >= a - tolerance_m && v <= b + tolerance_m;
        inside(p.x, self.x) && inside(p.y, self.y) && inside(p.z, self.z)
    }
}

/// The pixel ranges of the chart inside a picture of `size`: all of it but a margin of
/// [`MARGIN_PX`].
pub(crate) fn chart_area(size: (u32, u32)) -> (Range<i32>, Range<i32>) {
    let side = |n: u32| MARGIN_PX..(i32::try_from(n).unwrap_or(i32::MAX) - MARGIN_PX);
    (side(size.0), side(size.1))
}
