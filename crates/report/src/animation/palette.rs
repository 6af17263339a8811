//! Colours: of the parts, their Lambert shades, and the one 256-colour GIF palette that
//! every frame shares (so colours do not flicker and frames need no palette of their own).
//!
//! A face's brightness is quantised to [`SHADE_LEVELS`] steps, so every face colour is a
//! palette entry exactly; anti-aliased text and lines fall between entries and go to the
//! nearest one (through a 15-bit lookup table).

use std::collections::HashMap;
use std::sync::OnceLock;

use plotters::style::RGBColor;

use super::scene::Part;
use collision::Link;

/// Brightness steps of a shaded face.
pub(crate) const SHADE_LEVELS: usize = 10;
/// The brightness of a face turned away from the light (ambient light), 0..1: high
/// enough that no part's darkest face reads as black.
pub(crate) const AMBIENT: f64 = 0.5;

/// The picture's background.
pub(crate) const BACKGROUND: RGBColor = RGBColor(255, 255, 255);
/// The text.
pub(crate) const TEXT: RGBColor = RGBColor(0, 0, 0);
/// The axis panels behind the scene.
pub(crate) const PANEL: RGBColor = RGBColor(238, 238, 242);
/// The grid lines on the axis panels.
pub(crate) const PANEL_GRID: RGBColor = RGBColor(222, 222, 230);
/// The grid on the mounting plane.
pub(crate) const FLOOR_GRID: RGBColor = RGBColor(196, 196, 206);
/// The axes and their ticks.
pub(crate) const AXIS: RGBColor = RGBColor(64, 64, 64);
/// The drop lines to the mounting plane (a light grey).
pub(crate) const DROP_LINE: RGBColor = RGBColor(150, 150, 160);
/// The shadows on the mounting plane (darker than the floor, lighter than any solid).
pub(crate) const SHADOW: RGBColor = RGBColor(184, 184, 194);

/// Colours of the objects, by index (cycled): red, green, blue (the stacking task's
/// blocks, in its order), yellow, purple, cyan.
const OBJECT_COLORS: [(u8, u8, u8); 6] = [
    (210, 50, 45),
    (50, 165, 70),
    (45, 90, 210),
    (235, 200, 40),
    (150, 70, 190),
    (40, 180, 190),
];

/// The parts drawn as shaded solids (every object colour once), each in its own colour.
pub(crate) const SOLID_PARTS: [Part; 16] = [
    Part::Arm(Link::Base),
    Part::Arm(Link::ShoulderOffset),
    Part::Arm(Link::UpperArm),
    Part::Arm(Link::Forearm),
    Part::Arm(Link::Wrist),
    Part::Arm(Link::Hand),
    Part::Arm(Link::Palm),
    // Both fingers: the gripper's two jaws, one colour.
    Part::Arm(Link::FingerMinus),
    Part::Wire,
    Part::SceneBox,
    Part::Object(0),
    Part::Object(1),
    Part::Object(2),
    Part::Object(3),
    Part::Object(4),
    Part::Object(5),
];

/// The full-brightness colour of a part.
pub(crate) fn part_color(part: Part) -> RGBColor {
    let (r, g, b) = match part {
        Part::Arm(Link::Base) => (120, 120, 132),
        Part::Arm(Link::ShoulderOffset) => (235, 150, 40),
        Part::Arm(Link::UpperArm) => (60, 110, 190),
        Part::Arm(Link::Forearm) => (95, 165, 230),
        Part::Arm(Link::Wrist) => (140, 95, 185),
        // A chain body is drawn as `Part::Body`, coloured by its place; as a bare link,
        // like the hand.
        Part::Arm(Link::Hand | Link::Body { .. }) => (180, 180, 192),
        Part::Arm(Link::Palm) => (215, 180, 110),
        Part::Arm(Link::FingerMinus | Link::FingerPlus) => (70, 150, 150),
        // A chain arm's body: the colour of the Pioneer's link in its place.
        Part::Body { like, .. } => return part_color(Part::Arm(like)),
        // The scene's boxes (a deck, a wall): a warm light grey, apart from the arm.
        Part::SceneBox => (200, 188, 165),
        // A target in its object's colour, at full brightness (a palette entry).
        Part::Object(i) | Part::Target(i) => OBJECT_COLORS[i % OBJECT_COLORS.len()],
        Part::Wire => (200, 120, 50),
        Part::Seam => (200, 30, 160),
        Part::WireTrace => (20, 150, 60),
        Part::ToolPath => (230, 120, 0),
        Part::DropLine => (DROP_LINE.0, DROP_LINE.1, DROP_LINE.2),
    };
    RGBColor(r, g, b)
}

/// The colour of a face of `part` lit with diffuse intensity `diffuse` (0..1, the cosine
/// between its normal and the light), quantised to [`SHADE_LEVELS`] steps.
pub(crate) fn shaded(part: Part, diffuse: f64) -> RGBColor {
    let level = (diffuse.clamp(0.0, 1.0) * (SHADE_LEVELS - 1) as f64).round() as usize;
    level_color(part_color(part), level)
}

fn level_color(c: RGBColor, level: usize) -> RGBColor {
    let s = AMBIENT + (1.0 - AMBIENT) * level as f64 / (SHADE_LEVELS - 1) as f64;
    // s ≤ 1, so each product stays within 0..=255.
    let f = |v: u8| (f64::from(v) * s).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// The palette index left for "unchanged since the previous frame" (transparent).
pub(crate) const TRANSPARENT_INDEX: u8 = 255;

/// The shared GIF palette and the RGB → index mapping.
pub(crate) struct Palette {
    /// 256 RGB triples.
    pub rgb: Vec<u8>,
    /// The exact index of every colour the palette was built from.
    exact: HashMap<(u8, u8, u8), u8>,
    /// The nearest entry for each 5-bit-per-channel colour.
    lut: Vec<u8>,
}

impl Palette {
    /// The palette (built once per process).
    pub fn get() -> &'static Palette {
        static PALETTE: OnceLock<Palette> = OnceLock::new();
        PALETTE.get_or_init(Palette::build)
    }

    fn build() -> Palette {
        let mut colors: Vec<(u8, u8, u8)> = vec![(255, 255, 255), (0, 0, 0)];
        colors.extend((1..32u8).map(|i| (i * 8, i * 8, i * 8)));
        for c in [
            PANEL,
            PANEL_GRID,
            FLOOR_GRID,
            AXIS,
            DROP_LINE,
            SHADOW,
            part_color(Part::Seam),
            part_color(Part::WireTrace),
            part_color(Part::ToolPath),
        ] {
            colors.push((c.0, c.1, c.2));
        }
        for part in SOLID_PARTS {
            for level in 0..SHADE_LEVELS {
                let c = level_color(part_color(part), level);
                colors.push((c.0, c.1, c.2));
            }
        }
        for r in [0u8, 128, 255] {
            for g in [0u8, 128, 255] {
                for b in [0u8, 128, 255] {
                    colors.push((r, g, b));
                }
            }
        }
        let mut unique: Vec<(u8, u8, u8)> = Vec::with_capacity(256);
        for c in colors {
            if !unique.contains(&c) && unique.len() < usize::from(TRANSPARENT_INDEX) {
                unique.push(c);
            }
        }
        let exact: HashMap<(u8, u8, u8), u8> = unique
            .iter()
            .enumerate()
            .map(|(i, &c)| (c, i as u8)) // fewer than 255 entries: fits a u8
            .collect();
        let mut lut = vec![0u8; 1 << 15];
        for (key, slot) in lut.iter_mut().enumerate() {
            let centre = |shift: usize| (((key >> shift) & 31) * 8 + 4) as i32;
            let (r, g, b) = (centre(10), centre(5), centre(0));
            let mut best = (i32::MAX, 0usize);
            for (i, &(pr, pg, pb)) in unique.iter().enumerate() {
                let d = (r - i32::from(pr)).pow(2)
                    + (g - i32::from(pg)).pow(2)
                    + (b - i32::from(pb)).pow(2);
                if d < best.0 {
                    best = (d, i);
                }
            }
            *slot = best.1 as u8;
        }
        let mut rgb: Vec<u8> = unique.iter().flat_map(|&(r, g, b)| [r, g, b]).collect();
        // Pad with white up to the transparent entry, then the transparent entry itself.
        rgb.resize(usize::from(TRANSPARENT_INDEX) * 3, 255);
        rgb.extend([255, 0, 255]);
        Palette { rgb, exact, lut }
    }

    /// The palette index of an RGB colour: exact for palette colours, else the nearest
    /// entry of its 5-bit-per-channel cell.
    #[inline]
    pub fn index(&self, r: u8, g: u8, b: u8) -> u8 {
        match self.exact.get(&(r, g, b)) {
            Some(&i) => i,
            None => {
                self.lut
                    [(usize::from(r >> 3) << 10) | (usize::from(g >> 3) << 5) | usize::from(b >> 3)]
            }
        }
    }

    /// Maps an RGB buffer to palette indices (consecutive equal pixels looked up once).
    pub fn quantise(&self, rgb: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(rgb.len() / 3);
        let mut last: Option<([u8; 3], u8)> = None;
        for px in rgb.chunks_exact(3) {
            let key = [px[0], px[1], px[2]];
            let i = match last {
                Some((k, i)) if k == key => i,
                _ => {
                    let i = self.index(key[0], key[1], key[2]);
                    last = Some((key, i));
                    i
                }
            };
            out.push(i);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_part_has_its_own_colour_and_every_shade_is_a_palette_entry_that_is_not_black() {
        let colours: Vec<RGBColor> = SOLID_PARTS.iter().map(|&p| part_color(p)).collect();
        for (i, a) in colours.iter().enumerate() {
            for b in &colours[i + 1..] {
                assert_ne!(a, b, "two parts share {a:?}");
            }
        }
        // The fingers and the scene's boxes differ from the base, the wrist from the
        // shoulder offset: the parts that once shared a colour.
        let c = |l| part_color(Part::Arm(l));
        assert_ne!(c(Link::FingerMinus), c(Link::Base));
        assert_ne!(part_color(Part::SceneBox), c(Link::Base));
        assert_ne!(c(Link::Wrist), c(Link::ShoulderOffset));
        assert_eq!(c(Link::FingerMinus), c(Link::FingerPlus));
        let palette = Palette::get();
        for part in SOLID_PARTS {
            for level in 0..SHADE_LEVELS {
                let s = level_color(part_color(part), level);
                let i = palette.index(s.0, s.1, s.2);
                let at = usize::from(i) * 3;
                assert_eq!(
                    &palette.rgb[at..at + 3],
                    &[s.0, s.1, s.2],
                    "{part:?} shade {level} is not exact"
                );
                assert!(s.0.max(s.1).max(s.2) >= 45, "{part:?} shade {level}: {s:?}");
            }
        }
    }
}
