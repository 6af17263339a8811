//! Charts of programs and analyses, as PNG and SVG, drawn with plotters and an embedded
//! font (DejaVu Sans; no system fonts).
//!
//! Each chart is built in two steps: a data module turns a program or trace into plain
//! series ([`Chart`]), which tests can check against the program; [`render`] draws a chart
//! into an SVG, and the PNG is that SVG rasterised (resvg, with the same embedded font),
//! so both show the same picture.

mod animation;
pub mod calibration;
pub mod captions;
mod chart;
pub mod demo;
mod error;
mod font;
mod heatmap;
mod html;
pub mod job;
pub mod limits;
mod program_charts;
mod raster;
mod render;
mod ticks;
pub mod weld;
pub mod workspace;

pub use animation::{
    AnimatedArm, AnimationOptions, AnimationSummary, BASE_RADIUS_M, CAMERA_PADDING_M, Camera,
    CarriedObject, Caster, Crossing, FINGER_THICKNESS_M, FINGER_WIDTH_M, FOREARM_SECTION_M,
    Framing, GRASP_DISTANCE_M, GRASP_MARGIN_M, HAND_SECTION_M, HeightGuide, LABEL_PX, Link,
    MAX_FPS, MAX_FRAMES, MAX_STRIP_FRAMES, Overlay, OverlaySim, OverlayState, PALM_SECTION_M,
    POINT_MARK_M, Part, Polyline, SEAM_MARGIN_M, SHOULDER_OFFSET_WIDTH_M, SPEED_RANGE,
    STRIP_COLUMNS, Scene, Shape, Solid, StripSummary, TARGET_MARGIN_M, UPPER_ARM_SECTION_M, View,
    WIRE_RADIUS_M, WRIST_SECTION_M, animate_gif, animate_gif_with_progress, drawn_solids,
    fit_camera, frame_times, key_frame_strip, keyframe_label, scenes, shown_span, tool_path,
};
pub use chart::{Chart, Series, SeriesStyle};
pub use error::ReportError;
pub use heatmap::{Category, Heatmap, Palette, render_heatmap};
pub use html::{HtmlReport, HtmlSection, write_index};
pub use program_charts::{
    PathView, add_weld_paths, arm_simulation_charts, inputs_chart, side_view_chart,
    simulation_charts, top_view_chart,
};
pub use render::{render, render_png, render_svg};
pub use ticks::{Ticks, linear_ticks, log_ticks, tick_labels};
