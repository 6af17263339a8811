//! Drawing one frame with plotters' 3D chart: the static background (axis panels, the
//! mounting-plane grid; the axis triad's arrows, placed by the backdrop) and the scene on
//! top of it (the shadows on the
//! mounting plane first, then faces sorted back to front along the view direction, the
//! painter's algorithm, with Lambert shading; the seam, the wire trace, the target
//! outlines and the dashed drop lines as lines; the time and keyframe label).
//!
//! The chart's axes are the base frame's (x, z, −y): plotters puts its second axis up and
//! its third toward the viewer, and this keeps the picture right-handed. The −y axis is
//! labelled with y values.

use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian3d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use nalgebra::Vector3;

use super::camera::{Camera, MARGIN_PX};
use super::clip::{Bounds, drawn_solids};
use super::mesh::{Face, faces};
use super::palette::{
    self, AXIS, BACKGROUND, DROP_LINE, FLOOR_GRID, PANEL, PANEL_GRID, SHADOW, TEXT,
};
use super::scene::Scene;
use crate::font;

/// The size of the tick labels, the view caption and the legend \[px\]: a page shows a
/// key-frame strip of two 640 px tiles at some 1150 px, where these read at 11–12 px.
pub const LABEL_PX: u32 = 13;
/// Spacing of the grid on the mounting plane \[m\].
const FLOOR_GRID_STEP_M: f64 = 0.05;
/// Width of the seam and trace lines and of the target outlines \[px\].
const LINE_WIDTH_PX: u32 = 2;
/// The drawn length of a drop line's dashes \[px\].
const DASH_PX: f64 = 4.0;
/// The gap between them \[px\].
const DASH_GAP_PX: f64 = 3.0;

type Chart3d<'a, DB> =
    ChartContext<'a, DB, Cartesian3d<RangedCoordf64, RangedCoordf64, RangedCoordf64>>;

/// A base-frame point as chart coordinates (x, z, −y).
fn chart_point(p: &Vector3<f64>) -> (f64, f64, f64) {
    (p.x, p.z, -p.y)
}

fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    cam: &Camera,
) -> Result<Chart3d<'a, DB>, String> {
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN_PX)
        .build_cartesian_3d(cam.x.0..cam.x.1, cam.z.0..cam.z.1, -cam.y.1..-cam.y.0)
        .map_err(|e| e.to_string())?;
    // The same layout as Camera::project: the box scaled to fill the picture.
    let (sizes, centre) = cam.layout(chart.plotting_area().get_pixel_range());
    chart.set_3d_pixel_range(sizes);
    chart.with_projection(cam.projection(sizes, centre));
    Ok(chart)
}

/// plotters' projection as linear maps of base-frame vectors: screen x, screen y (down)
/// and depth (larger is farther) per metre along each base axis.
struct Projector {
    screen_x: Vector3<f64>,
    screen_y: Vector3<f64>,
    depth: Vector3<f64>,
}

impl Projector {
    fn of<DB: DrawingBackend>(chart: &Chart3d<'_, DB>, cam: &Camera) -> Projector {
        let coord = chart.plotting_area().as_coord_spec();
        let m = coord.projection().as_ref();
        // Pixels per metre of the chart's cube (the same on every axis: equal spans).
        let (x0, z0, ny0) = (cam.x.0, cam.z.0, -cam.y.1);
        let size = coord.map_3d(&cam.x.1, &z0, &ny0).0 - coord.map_3d(&x0, &z0, &ny0).0;
        let k = f64::from(size) / (cam.x.1 - cam.x.0);
        // Chart pixel coordinates are k·(x, z, −y) plus a constant.
        let row = |r: usize| Vector3::new(m[r][0], -m[r][2], m[r][1]) * k;
        Projector {
            screen_x: row(0),
            screen_y: row(1),
            depth: row(2),
        }
    }

    /// The unit vector toward the viewer, base frame.
    fn toward_viewer(&self) -> Vector3<f64> {
        -self.depth.normalize()
    }
}

/// Draws the axes every frame shares: the background, the axis panels with their grids
/// and labels, the mounting-plane grid and the view's caption (the backdrop adds the
/// triad and the legend where this leaves room).
pub(crate) fn draw_background<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    cam: &Camera,
) -> Result<(), String> {
    area.fill(&BACKGROUND).map_err(|e| e.to_string())?;
    let mut chart = chart(area, cam)?;
    // Enough decimals to tell the labels apart.
    let decimals = |(a, b): (f64, f64)| match b - a {
        s if s >= 0.5 => 1,
        s if s >= 0.05 => 2,
        _ => 3,
    };
    let (dx, dy, dz) = (decimals(cam.x), decimals(cam.y), decimals(cam.z));
    let x_label = move |v: &f64| format!("{:.*}", dx, v + 0.0);
    let z_label = move |v: &f64| format!("{:.*}", dz, v + 0.0);
    let y_label = move |v: &f64| format!("{:.*}", dy, -v + 0.0);
    chart
        .configure_axes()
        .axis_panel_style(PANEL.filled())
        .bold_grid_style(PANEL_GRID.stroke_width(1))
        .light_grid_style(PANEL_GRID.stroke_width(1))
        .max_light_lines(1)
        .x_labels(6)
        .y_labels(if cam.view.looks_along(2) { 0 } else { 6 })
        .z_labels(if cam.view.looks_along(1) { 0 } else { 6 })
        .tick_size(4)
        .label_style((font::FAMILY, LABEL_PX).into_font().color(&AXIS))
        .x_formatter(&x_label)
        .y_formatter(&z_label)
        .z_formatter(&y_label)
        .draw()
        .map_err(|e| e.to_string())?;
    // The mounting plane z = 0, where the axis box holds it.
    if cam.z.0 <= 0.0 && cam.z.1 >= 0.0 {
        let lines = |lo: f64, hi: f64| {
            let first = (lo / FLOOR_GRID_STEP_M).ceil() as i64;
            let last = (hi / FLOOR_GRID_STEP_M).floor() as i64;
            (first..=last).map(|i| i as f64 * FLOOR_GRID_STEP_M)
        };
        let style = FLOOR_GRID.stroke_width(1);
        let area3 = chart.plotting_area();
        for x in lines(cam.x.0, cam.x.1) {
            let ends = [Vector3::new(x, cam.y.0, 0.0), Vector3::new(x, cam.y.1, 0.0)];
            area3
                .draw(&PathElement::new(
                    ends.iter().map(chart_point).collect::<Vec<_>>(),
                    style,
                ))
                .map_err(|e| e.to_string())?;
        }
        for y in lines(cam.y.0, cam.y.1) {
            let ends = [Vector3::new(cam.x.0, y, 0.0), Vector3::new(cam.x.1, y, 0.0)];
            area3
                .draw(&PathElement::new(
                    ends.iter().map(chart_point).collect::<Vec<_>>(),
                    style,
                ))
                .map_err(|e| e.to_string())?;
        }
    }
    let (_, h) = area.dim_in_pixel();
    let caption = format!("{} view; base frame [m]", cam.view.name());
    let h = i32::try_from(h).unwrap_or(i32::MAX);
    area.draw(&Text::new(
        caption,
        (90, h - 18),
        (font::FAMILY, LABEL_PX).into_font().color(&AXIS),
    ))
    .map_err(|e| e.to_string())
}

/// The length of an arrow of the axis triad \[px\].
const TRIAD_ARROW_PX: f64 = 25.0;
/// How far from the triad's origin an arrow's letter goes \[px\].
const TRIAD_LETTER_PX: f64 = 34.0;
/// The size of a triad letter's box (width, height) \[px\].
const TRIAD_LETTER_BOX_PX: (i32, i32) = (10, 16);

/// One arrow of the axis triad: its axis' name, its direction on the picture (a unit of
/// the picture's scale per metre of the axis) and its colour.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arrow {
    name: &'static str,
    dir: (f64, f64),
    color: RGBColor,
}

impl Arrow {
    /// The arrow's tip and the letter's position about the triad's origin \[px\].
    fn tip_and_letter(&self) -> ((i32, i32), (i32, i32)) {
        let (dx, dy) = self.dir;
        (
            ((dx * TRIAD_ARROW_PX) as i32, (dy * TRIAD_ARROW_PX) as i32),
            (
                (dx * TRIAD_LETTER_PX) as i32 - 3,
                (dy * TRIAD_LETTER_PX) as i32 - 6,
            ),
        )
    }

    /// The points the arrow and its letter cover about the triad's origin \[px\].
    pub fn extent(&self) -> [(i32, i32); 4] {
        let (tip, letter) = self.tip_and_letter();
        let (w, h) = TRIAD_LETTER_BOX_PX;
        [(0, 0), tip, letter, (letter.0 + w, letter.1 + h)]
    }
}

/// The arrows of the axis triad of `cam` on `area`: the base axes x, y, z as the view
/// shows them (an axis seen end-on has none).
pub(crate) fn triad_arrows<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    cam: &Camera,
) -> Result<Vec<Arrow>, String> {
    let chart = chart(area, cam)?;
    let proj = Projector::of(&chart, cam);
    let axes = [
        ("x", Vector3::x(), RGBColor(255, 0, 0)),
        ("y", Vector3::y(), RGBColor(0, 128, 0)),
        ("z", Vector3::z(), RGBColor(0, 0, 255)),
    ];
    let norm = proj.screen_x.norm().max(1e-12);
    Ok(axes
        .into_iter()
        .filter_map(|(name, axis, color)| {
            let dir = (
                proj.screen_x.dot(&axis) / norm,
                proj.screen_y.dot(&axis) / norm,
            );
            // An axis seen end-on has no arrow.
            (dir.0.hypot(dir.1) >= 0.1).then_some(Arrow { name, dir, color })
        })
        .collect())
}

/// Draws the axis triad's `arrows` from `origin` \[px\].
pub(crate) fn draw_triad<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    origin: (i32, i32),
    arrows: &[Arrow],
) -> Result<(), String> {
    for a in arrows {
        let (tip, letter) = a.tip_and_letter();
        let tip = (origin.0 + tip.0, origin.1 + tip.1);
        area.draw(&PathElement::new(
            vec![origin, tip],
            a.color.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?;
        area.draw(&Text::new(
            a.name,
            (origin.0 + letter.0, origin.1 + letter.1),
            (font::FAMILY, 12).into_font().color(&AXIS),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// What is written on a frame.
pub(crate) struct Caption<'a> {
    /// Program time \[s\].
    pub time_s: f64,
    /// The label of the keyframe that ends the current move.
    pub label: &'a str,
}

enum Primitive {
    Face(Vec<(f64, f64, f64)>, RGBColor),
    Segment([(f64, f64, f64); 2], RGBColor, u32),
}

/// The painter's layers, drawn in this order, each back to front: the faces that lie on
/// or below the mounting plane (a deck's top), the shadows on it, then everything else.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Layer {
    BelowFloor,
    Shadow,
    Above,
}

/// The layer of a solid's face with these corners.
fn layer_of<'p>(mut points: impl Iterator<Item = &'p Vector3<f64>>) -> Layer {
    if points.all(|p| p.z <= 1e-9) {
        Layer::BelowFloor
    } else {
        Layer::Above
    }
}

/// The dashes of a drop line from `a` to `b`: [`DASH_PX`] drawn, [`DASH_GAP_PX`] left
/// out, as seen through `proj`.
fn dashes(a: Vector3<f64>, b: Vector3<f64>, proj: &Projector) -> Vec<[Vector3<f64>; 2]> {
    let d = b - a;
    let on_screen = proj.screen_x.dot(&d).hypot(proj.screen_y.dot(&d));
    if on_screen < 1.0 {
        // Seen end-on (from above): a point, which the shadow marks.
        return Vec::new();
    }
    let period = DASH_PX + DASH_GAP_PX;
    let n = (on_screen / period).ceil() as usize;
    (0..n)
        .map(|i| {
            let f0 = i as f64 * period / on_screen;
            let f1 = ((i as f64 * period + DASH_PX) / on_screen).min(1.0);
            [a + d * f0, a + d * f1]
        })
        .collect()
}

/// Draws the scene and the caption over a background drawn by [`draw_background`].
pub(crate) fn draw_scene<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    cam: &Camera,
    scene: &Scene,
    caption: &Caption<'_>,
) -> Result<(), String> {
    let chart = chart(area, cam)?;
    let proj = Projector::of(&chart, cam);
    let toward = proj.toward_viewer();
    let right = proj.screen_x.normalize();
    // A light above, slightly left of and behind the viewer.
    let light = (toward + Vector3::z() * 0.9 - right * 0.4).normalize();
    // Everything is cut at the walls of the axis box.
    let bounds = Bounds::of(cam);
    let mut prims: Vec<(Layer, f64, Primitive)> = Vec::with_capacity(scene.solids.len() * 8);
    for guide in &scene.guides {
        let shadow = bounds.clip_polygon(&guide.shadow);
        if shadow.len() >= 3 {
            prims.push((
                Layer::Shadow,
                proj.depth.dot(&Face::centroid_of(&shadow)),
                Primitive::Face(shadow.iter().map(chart_point).collect(), SHADOW),
            ));
        }
        // Only from a point inside the box (not from the parked pose above it).
        let drop = guide
            .drop
            .filter(|[top, _]| bounds.holds(top))
            .and_then(|[a, b]| bounds.clip_segment(a, b));
        if let Some([top, foot]) = drop {
            for [a, b] in dashes(top, foot, &proj) {
                prims.push((
                    Layer::Above,
                    proj.depth.dot(&((a + b) / 2.0)),
                    Primitive::Segment([chart_point(&a), chart_point(&b)], DROP_LINE, 1),
                ));
            }
        }
    }
    for solid in drawn_solids(cam, scene) {
        for face in faces(&solid.shape) {
            if face.normal.dot(&toward) <= 1e-9 {
                continue; // back face of a convex solid: hidden by its front faces
            }
            let points = bounds.clip_polygon(&face.points);
            if points.len() < 3 {
                continue;
            }
            let color = palette::shaded(solid.part, face.normal.dot(&light));
            prims.push((
                layer_of(points.iter()),
                proj.depth.dot(&Face::centroid_of(&points)),
                Primitive::Face(points.iter().map(chart_point).collect(), color),
            ));
        }
    }
    for line in &scene.lines {
        let color = palette::part_color(line.part);
        for w in line.points.windows(2) {
            let Some([a, b]) = bounds.clip_segment(w[0], w[1]) else {
                continue;
            };
            // Lines on the floor (a target's bottom edges) stay above the shadows.
            prims.push((
                Layer::Above,
                proj.depth.dot(&((a + b) / 2.0)),
                Primitive::Segment([chart_point(&a), chart_point(&b)], color, LINE_WIDTH_PX),
            ));
        }
    }
    // By layer, then farthest first; equal keys keep the scene's order (a stable sort).
    prims.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    let area3 = chart.plotting_area();
    for (_, _, p) in prims {
        match p {
            Primitive::Face(points, color) => area3.draw(&Polygon::new(points, color.filled())),
            Primitive::Segment(ends, color, width) => {
                area3.draw(&PathElement::new(ends.to_vec(), color.stroke_width(width)))
            }
        }
        .map_err(|e| e.to_string())?;
    }
    // One line at the top, clear of the axis labels: the time, then the label.
    let time = format!("t = {:.2} s", caption.time_s);
    let time_style = (font::FAMILY, 16).into_font().color(&TEXT);
    let (time_w, _) = area
        .estimate_text_size(&time, &time_style)
        .map_err(|e| e.to_string())?;
    area.draw(&Text::new(time, (10, 8), time_style))
        .map_err(|e| e.to_string())?;
    if !caption.label.is_empty() {
        let x = 10 + i32::try_from(time_w).unwrap_or(0) + 14;
        area.draw(&Text::new(
            caption.label.to_string(),
            (x, 11),
            (font::FAMILY, 13).into_font().color(&TEXT),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}
