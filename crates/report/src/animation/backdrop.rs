//! The static picture every frame of an animation shares: the axis box with its panels,
//! grids, labels and view caption ([`render::draw_background`]), then the axis triad and
//! the legend of the lines drawn (the seam, the wire tip's trace, the tool path), each
//! put where that picture is still empty — nothing but the background's white, clear of
//! the caption row at the top that each frame writes — so that neither covers a tick
//! label, the axis box or the other.

use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::camera::Camera;
use super::overlay::Overlay;
use super::palette::{self, AXIS, BACKGROUND};
use super::render::{self, LABEL_PX};
use super::scene::Part;
use crate::font;

/// The rows a frame's caption (time and keyframe label) takes at the top \[px\].
const CAPTION_ROW_PX: i32 = 30;
/// The margin kept from the picture's edges \[px\].
const EDGE_PX: i32 = 3;
/// The grid the free places are looked for on \[px\].
const SEARCH_STEP_PX: usize = 2;
/// The length of a legend swatch \[px\].
pub(crate) const SWATCH_PX: i32 = 22;
/// The height of a legend row \[px\].
const ROW_PX: i32 = 17;
/// The gap between a swatch and its name \[px\].
const GAP_PX: i32 = 6;

/// A rectangle of pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl Rect {
    fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }
}

/// Where the backdrop put the triad and the legend (none without entries).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layout {
    /// The axis triad's box.
    pub triad: Rect,
    /// The legend's box and, per entry, the swatch's left end and row (its middle) \[px\].
    pub legend: Option<(Rect, Vec<(i32, i32)>)>,
}

/// The lines an overlay draws, as the legend names them: the seam, the wire tip's trace
/// and the tool path, those present.
pub(crate) fn legend_entries(overlay: &Overlay) -> Vec<(Part, &'static str)> {
    let mut out = Vec::new();
    if overlay.seam.as_ref().is_some_and(|s| !s.is_empty()) {
        out.push((Part::Seam, "seam"));
    }
    if overlay.wire_stick_out_m.is_some() {
        out.push((Part::WireTrace, "wire tip"));
    }
    if overlay.tool_path.is_some() {
        out.push((Part::ToolPath, "tool path"));
    }
    out
}

/// Counts of non-background pixels over every rectangle from the origin (a summed-area
/// table), to tell in constant time whether a rectangle is empty.
struct Occupancy {
    w: usize,
    sums: Vec<u32>,
}

impl Occupancy {
    fn of(rgb: &[u8], (w, h): (usize, usize)) -> Occupancy {
        let bg = [BACKGROUND.0, BACKGROUND.1, BACKGROUND.2];
        let mut sums = vec![0u32; (w + 1) * (h + 1)];
        for y in 0..h {
            let mut row = 0u32;
            for x in 0..w {
                let i = (y * w + x) * 3;
                row += u32::from(rgb[i..i + 3] != bg);
                sums[(y + 1) * (w + 1) + x + 1] = sums[y * (w + 1) + x + 1] + row;
            }
        }
        Occupancy { w, sums }
    }

    /// Non-background pixels inside `r` (which lies in the picture).
    fn count(&self, r: &Rect) -> u32 {
        let at = |x: i32, y: i32| self.sums[y as usize * (self.w + 1) + x as usize];
        let (x1, y1) = (r.x + r.w, r.y + r.h);
        at(x1, y1) + at(r.x, r.y) - at(r.x, y1) - at(x1, r.y)
    }
}

/// The corner a box is looked for near first.
#[derive(Debug, Clone, Copy)]
enum Corner {
    BottomLeft,
    TopRight,
}

/// The place of a box of `(w, h)` px: of the places below the caption row, inside the
/// picture and clear of `taken`, the empty one nearest `corner`, else the one with the
/// fewest pixels drawn (nearest `corner` among equals).
fn free_place(
    occ: &Occupancy,
    size: (i32, i32),
    (w, h): (i32, i32),
    corner: Corner,
    taken: &[Rect],
) -> Rect {
    let (x_max, y_max) = (size.0 - w - EDGE_PX, size.1 - h - EDGE_PX);
    let target = match corner {
        Corner::BottomLeft => (EDGE_PX, y_max),
        Corner::TopRight => (x_max, CAPTION_ROW_PX),
    };
    let fallback = Rect {
        x: target.0.max(0),
        y: target.1.max(0),
        w,
        h,
    };
    let mut best: Option<(u32, i64, Rect)> = None;
    for y in (CAPTION_ROW_PX..=y_max).step_by(SEARCH_STEP_PX) {
        for x in (EDGE_PX..=x_max).step_by(SEARCH_STEP_PX) {
            let r = Rect { x, y, w, h };
            if taken.iter().any(|t| t.overlaps(&r)) {
                continue;
            }
            let key = (
                occ.count(&r),
                i64::from(x - target.0).pow(2) + i64::from(y - target.1).pow(2),
            );
            if best.as_ref().is_none_or(|b| key < (b.0, b.1)) {
                best = Some((key.0, key.1, r));
            }
        }
    }
    best.map_or(fallback, |b| b.2)
}

/// The backdrop of an animation through `camera` at `size`, with a legend of `entries`:
/// the RGB pixels and where the triad and the legend went.
pub(crate) fn backdrop(
    camera: &Camera,
    size: (u32, u32),
    entries: &[(Part, &str)],
) -> Result<(Vec<u8>, Layout), String> {
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    let arrows = {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut rgb, size)
            .map_err(|e| e.to_string())?;
        let area = backend.into_drawing_area();
        render::draw_background(&area, camera)?;
        let arrows = render::triad_arrows(&area, camera)?;
        area.present().map_err(|e| e.to_string())?;
        arrows
    };
    let occ = Occupancy::of(&rgb, (size.0 as usize, size.1 as usize));
    let whole = (
        i32::try_from(size.0).unwrap_or(i32::MAX),
        i32::try_from(size.1).unwrap_or(i32::MAX),
    );
    // The triad's extent about its origin: the arrows and their letters.
    let (mut lo, mut hi) = ((0i32, 0i32), (0i32, 0i32));
    for a in &arrows {
        for (x, y) in a.extent() {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
    }
    let triad = free_place(
        &occ,
        whole,
        (hi.0 - lo.0 + 1, hi.1 - lo.1 + 1),
        Corner::BottomLeft,
        &[],
    );
    let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut rgb, size)
        .map_err(|e| e.to_string())?;
    let area = backend.into_drawing_area();
    render::draw_triad(&area, (triad.x - lo.0, triad.y - lo.1), &arrows)?;
    let legend = if entries.is_empty() {
        None
    } else {
        let style = TextStyle::from((font::FAMILY, LABEL_PX).into_font());
        let widths: Vec<i32> = entries
            .iter()
            .map(|(_, n)| {
                area.estimate_text_size(n, &style)
                    .map_or(0, |(w, _)| i32::try_from(w).unwrap_or(0))
            })
            .collect();
        let rows = i32::try_from(entries.len()).unwrap_or(0);
        // Stacked, or in one row where no empty place holds the stack.
        let widest = widths.iter().copied().max().unwrap_or(0);
        let stacked = (4 + SWATCH_PX + GAP_PX + widest + 4, rows * ROW_PX + 4);
        let across = (
            widths
                .iter()
                .map(|w| SWATCH_PX + GAP_PX + w + 12)
                .sum::<i32>()
                + 4,
            ROW_PX + 4,
        );
        let place = |dims| {
            let r = free_place(&occ, whole, dims, Corner::TopRight, &[triad]);
            (occ.count(&r), r)
        };
        let (a, b) = (place(stacked), place(across));
        let (r, in_a_row) = if a.0 <= b.0 {
            (a.1, false)
        } else {
            (b.1, true)
        };
        let swatches = draw_legend(&area, &r, entries, in_a_row.then_some(&widths[..]))?;
        Some((r, swatches))
    };
    area.present().map_err(|e| e.to_string())?;
    drop(area);
    Ok((rgb, Layout { triad, legend }))
}

/// Draws the legend inside `r`: for each line a swatch of its colour, then its name,
/// one row each or, given the names' `widths` \[px\], all in one row; returns each
/// swatch's left end and row.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    r: &Rect,
    entries: &[(Part, &str)],
    widths: Option<&[i32]>,
) -> Result<Vec<(i32, i32)>, String> {
    let mut swatches = Vec::new();
    let mut x = r.x + 4;
    for (i, (part, name)) in entries.iter().enumerate() {
        let (x0, row) = match widths {
            Some(_) => (x, r.y + 2 + ROW_PX / 2),
            None => (
                r.x + 4,
                r.y + 2 + i32::try_from(i).unwrap_or(0) * ROW_PX + ROW_PX / 2,
            ),
        };
        let color = palette::part_color(*part);
        area.draw(&Rectangle::new(
            [(x0, row - 1), (x0 + SWATCH_PX, row + 1)],
            color.filled(),
        ))
        .map_err(|e| e.to_string())?;
        area.draw(&Text::new(
            name.to_string(),
            (x0 + SWATCH_PX + GAP_PX, row - LABEL_PX as i32 / 2 - 1),
            (font::FAMILY, LABEL_PX).into_font().color(&AXIS),
        ))
        .map_err(|e| e.to_string())?;
        swatches.push((x0, row));
        if let Some(w) = widths {
            x += SWATCH_PX + GAP_PX + w.get(i).copied().unwrap_or(0) + 12;
        }
    }
    Ok(swatches)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::*;
    use crate::animation::View;
    use crate::animation::clip::Crossing;

    fn camera(view: View) -> Camera {
        Camera {
            view,
            x: (0.385, 0.445),
            y: (-0.045, 0.045),
            z: (0.0, 0.06),
            crossing: Crossing::LeftOut,
        }
    }

    const ENTRIES: [(Part, &str); 3] = [
        (Part::Seam, "seam"),
        (Part::WireTrace, "wire tip"),
        (Part::ToolPath, "tool path"),
    ];

    #[test]
    fn the_legend_shows_each_lines_colour_and_neither_it_nor_the_triad_covers_a_label() {
        crate::font::ensure().unwrap();
        let size = (640u32, 480u32);
        for view in [View::Iso, View::Side, View::Top] {
            let cam = camera(view);
            // The axes alone, as the places were chosen on.
            let mut axes = vec![0u8; 640 * 480 * 3];
            {
                let backend =
                    BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut axes, size).unwrap();
                let area = backend.into_drawing_area();
                render::draw_background(&area, &cam).unwrap();
                area.present().unwrap();
            }
            let (rgb, layout) = backdrop(&cam, size, &ENTRIES).unwrap();
            let occ = Occupancy::of(&axes, (640, 480));
            let (legend, swatches) = layout.legend.clone().unwrap();
            assert_eq!(
                occ.count(&layout.triad),
                0,
                "{view:?}: the triad covers {layout:?}"
            );
            assert_eq!(
                occ.count(&legend),
                0,
                "{view:?}: the legend covers {layout:?}"
            );
            assert!(!legend.overlaps(&layout.triad), "{view:?}");
            assert!(
                legend.y >= CAPTION_ROW_PX,
                "{view:?}: under the caption row"
            );
            // Each swatch is drawn in its line's colour, along its whole length.
            for ((part, _), (x0, row)) in ENTRIES.iter().zip(&swatches) {
                let c = palette::part_color(*part);
                for x in *x0..*x0 + SWATCH_PX {
                    let i = (*row as usize * 640 + x as usize) * 3;
                    assert_eq!(
                        (rgb[i], rgb[i + 1], rgb[i + 2]),
                        (c.0, c.1, c.2),
                        "{view:?}: {part:?} swatch at ({x}, {row})"
                    );
                }
            }
            // The triad was drawn where it was placed.
            let drawn = Occupancy::of(&rgb, (640, 480));
            assert!(drawn.count(&layout.triad) > 40, "{view:?}");
        }
    }

    #[test]
    fn without_lines_there_is_no_legend() {
        crate::font::ensure().unwrap();
        let (_, layout) = backdrop(&camera(View::Iso), (320, 240), &[]).unwrap();
        assert!(layout.legend.is_none());
        assert!(legend_entries(&Overlay::default()).is_empty());
    }
}
