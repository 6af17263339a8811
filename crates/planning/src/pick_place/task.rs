//! The pick-and-place task file (TOML).

use nalgebra::Vector3;
use serde::Deserialize;
use toml::Spanned;
use toml_input::{InputError, Source, Vec3};

/// One object to move.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Its name (used in labels and messages).
    pub name: String,
    /// The tool point at the grasp \[m\], base frame.
    pub pick: [f64; 3],
    /// The tool point at the release \[m\], base frame.
    pub place: [f64; 3],
    /// The object's width across the fingers \[m\].
    pub width_m: f64,
}

/// How the gripper is used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperSpec {
    /// Finger gap when open \[m\]; `None` opens fully.
    pub open_gap_m: Option<f64>,
    /// How much narrower than the object the fingers are commanded when closing \[m\].
    pub squeeze_m: f64,
    /// Time to wait after closing or opening \[s\].
    pub dwell_s: f64,
    /// How far the approach at a grasp or release (and its descent and lift) may tilt
    /// from straight down \[rad\], in \[0, 45°\]; 0 is the paper's vertical gripper.
    pub pitch_tolerance_rad: f64,
}

/// Speeds and tolerances of the motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Fraction of each servo's maximum speed used for every move, in (0, 1].
    pub joint_speed_fraction: f64,
    /// Speed of the straight descents and lifts \[m/s\].
    pub vertical_speed_m_s: f64,
    /// How far the tool may stray from a straight descent or lift \[m\].
    pub line_tolerance_m: f64,
    /// How far the links, the fingers and the carried object keep from every scene box and
    /// every other object, at every commanded state and between them \[m\].
    pub clearance_m: f64,
    /// How far the tool point of the written ticks may lie from a pick or place point for
    /// the plan to meet its tolerance \[m\] (the verdict; a plan beyond it is still
    /// written).
    pub target_tolerance_m: f64,
}

/// A pick-and-place task.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The task's name.
    pub name: String,
    /// Descents start and lifts end at this tool height where the whole vertical line is
    /// reachable (lower where it is not) \[m\].
    pub clearance_height_m: f64,
    /// Gripper use.
    pub gripper: GripperSpec,
    /// Speeds and tolerances.
    pub motion: Motion,
    /// The objects, in the order they are moved.
    pub objects: Vec<Object>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    name: Spanned<String>,
    clearance_height_m: Spanned<f64>,
    #[serde(default)]
    gripper: RawGripper,
    #[serde(default)]
    motion: RawMotion,
    #[serde(rename = "object")]
    objects: Spanned<Vec<RawObject>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawGripper {
    open_gap_m: Option<Spanned<f64>>,
    squeeze_m: Option<Spanned<f64>>,
    dwell_s: Option<Spanned<f64>>,
    pitch_tolerance_deg: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMotion {
    joint_speed_fraction: Option<Spanned<f64>>,
    vertical_speed_m_s: Option<Spanned<f64>>,
    line_tolerance_m: Option<Spanned<f64>>,
    clearance_m: Option<Spanned<f64>>,
    target_tolerance_m: Option<Spanned<f64>>,
}

/// One of an object's points in the file (its pick or its place).
type PointOf = fn(&RawObject) -> &Spanned<Vec3>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: Spanned<String>,
    pick: Spanned<Vec3>,
    place: Spanned<Vec3>,
    width_m: Spanned<f64>,
}

/// The most objects a task may list: 100. The planner's effort grows with the objects
/// (every transfer is checked against every block), and 100 copies of one object at one
/// spot ran 4 s before failing, 1000 copies over 200 s.
pub const MAX_OBJECTS: usize = 100;
/// Default finger squeeze \[m\].
pub const DEFAULT_SQUEEZE_M: f64 = 0.004;
/// Task coordinates lie within this distance of the base \[m\].
pub const MAX_COORDINATE_M: f64 = 10.0;
/// The widest object or finger gap a task may give \[m\].
pub const MAX_GAP_M: f64 = 0.2;
/// The largest pitch tolerance a task may ask for \[deg\].
pub const MAX_PITCH_TOLERANCE_DEG: f64 = 45.0;
/// Default dwell after closing or opening \[s\].
pub const DEFAULT_DWELL_S: f64 = 0.5;
/// Default fraction of the servos' maximum speed.
pub const DEFAULT_JOINT_SPEED_FRACTION: f64 = 0.5;
/// Default descent and lift speed \[m/s\].
pub const DEFAULT_VERTICAL_SPEED_M_S: f64 = 0.05;
/// Default straight-line tolerance \[m\].
pub const DEFAULT_LINE_TOLERANCE_M: f64 = 0.001;
/// Default tolerance on the pick and place points \[m\]: 3 mm, the contact allowance of
/// the program check ([`collision::CONTACT_ALLOWANCE_M`]), which lets a carried block
/// settle up to that far into what it is set on because the ticks that set it down miss
/// the place point by up to that much. A grasp 3 mm off centre still closes on a 20 mm
/// block (the nominal fingers open 50 mm: 15 mm a side to spare), pushing it 3 mm at
/// most, and a 20 mm block set 3 mm off the one beneath it stands with its centre 7 mm
/// inside that block's edge.
pub const DEFAULT_TARGET_TOLERANCE_M: f64 = collision::CONTACT_ALLOWANCE_M;
/// The largest target tolerance a task may ask for \[m\]: 50 mm, wider than any block the
/// gripper can hold; beyond it the verdict would say nothing.
pub const MAX_TARGET_TOLERANCE_M: f64 = 0.05;

impl Task {
    /// Parses and checks a task file; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Task, InputError> {
        let src = Source::new(text, file);
        let raw: RawTask = src.deserialize()?;
        if let Some(why) = toml_input::bad_name(raw.name.get_ref()) {
            return Err(src.error_at("name", &raw.name, why));
        }
        let clearance = src.number(
            "clearance_height_m",
            &raw.clearance_height_m,
            |x| x.abs() <= MAX_COORDINATE_M,
            "a height within ±10 m",
        )?;
        let g = &raw.gripper;
        let gripper = GripperSpec {
            open_gap_m: match &g.open_gap_m {
                Some(v) => Some(src.number(
                    "gripper.open_gap_m",
                    v,
                    |x| x > 0.0 && x <= MAX_GAP_M,
                    "a gap above 0 and at most 0.2 m",
                )?),
                None => None,
            },
            squeeze_m: src.optional_number(
                "gripper.squeeze_m",
                &g.squeeze_m,
                DEFAULT_SQUEEZE_M,
                |x| (0.0..=MAX_GAP_M).contains(&x),
                "from 0 to 0.2 m",
            )?,
            dwell_s: src.optional_number(
                "gripper.dwell_s",
                &g.dwell_s,
                DEFAULT_DWELL_S,
                |x| (0.0..=60.0).contains(&x),
                "from 0 to 60 s",
            )?,
            pitch_tolerance_rad: src
                .optional_number(
                    "gripper.pitch_tolerance_deg",
                    &g.pitch_tolerance_deg,
                    0.0,
                    |x| (0.0..=MAX_PITCH_TOLERANCE_DEG).contains(&x),
                    "an angle in [0, 45] degrees",
                )?
                .to_radians(),
        };
        let m = &raw.motion;
        let motion = Motion {
            joint_speed_fraction: src.optional_number(
                "motion.joint_speed_fraction",
                &m.joint_speed_fraction,
                DEFAULT_JOINT_SPEED_FRACTION,
                |x| (0.01..=1.0).contains(&x),
                "in [0.01, 1]",
            )?,
            vertical_speed_m_s: src.optional_number(
                "motion.vertical_speed_m_s",
                &m.vertical_speed_m_s,
                DEFAULT_VERTICAL_SPEED_M_S,
                |x| (1e-4..=0.5).contains(&x),
                "from 0.0001 to 0.5 m/s",
            )?,
            line_tolerance_m: src.optional_number(
                "motion.line_tolerance_m",
                &m.line_tolerance_m,
                DEFAULT_LINE_TOLERANCE_M,
                |x| (1e-5..=0.05).contains(&x),
                "from 0.01 mm to 50 mm",
            )?,
            clearance_m: src.optional_number(
                "motion.clearance_m",
                &m.clearance_m,
                collision::DEFAULT_CLEARANCE_M,
                |x| (0.0..=collision::MAX_CLEARANCE_M).contains(&x),
                "from 0 to 0.1 m",
            )?,
            target_tolerance_m: src.optional_number(
                "motion.target_tolerance_m",
                &m.target_tolerance_m,
                DEFAULT_TARGET_TOLERANCE_M,
                |x| (0.0..=MAX_TARGET_TOLERANCE_M).contains(&x),
                "from 0 to 0.05 m",
            )?,
        };
        if raw.objects.get_ref().is_empty() {
            return Err(src.error_at("object", &raw.objects, "the task lists no objects"));
        }
        let count = raw.objects.get_ref().len();
        if count > MAX_OBJECTS {
            return Err(src.error_at(
                "object",
                &raw.objects,
                format!("the task lists {count} objects, at most {MAX_OBJECTS} are planned"),
            ));
        }
        let mut objects = Vec::new();
        for (i, o) in raw.objects.get_ref().iter().enumerate() {
            let key = |k: &str| format!("object[{i}].{k}");
            if let Some(why) = toml_input::bad_label(o.name.get_ref()) {
                return Err(src.error_at(&key("name"), &o.name, why));
            }
            if objects.iter().any(|p: &Object| &p.name == o.name.get_ref()) {
                return Err(src.error_at(&key("name"), &o.name, "names must be unique"));
            }
            for (k, p) in [("pick", &o.pick), ("place", &o.place)] {
                if p.get_ref()
                    .0
                    .iter()
                    .any(|v| !(v.is_finite() && v.abs() <= MAX_COORDINATE_M))
                {
                    return Err(src.error_at(
                        &key(k),
                        p,
                        "coordinates must be finite and within ±10 m",
                    ));
                }
                if p.get_ref().0[2] >= clearance {
                    return Err(src.error_at(
                        &key(k),
                        p,
                        format!(
                            "height {} m is not below the clearance height {clearance} m",
                            p.get_ref().0[2]
                        ),
                    ));
                }
            }
            let width = src.number(
                &key("width_m"),
                &o.width_m,
                |x| x > 0.0 && x <= MAX_GAP_M,
                "a width above 0 and at most 0.2 m",
            )?;
            // The fingers must open wider than the object, and squeeze less than it is wide.
            if let Some(open) = gripper.open_gap_m
                && open <= width
            {
                return Err(src.error_at(
                    &key("width_m"),
                    &o.width_m,
                    format!(
                        "the object is {width} m wide but the gripper opens only {open} m (gripper.open_gap_m): it could never be gripped"
                    ),
                ));
            }
            if gripper.squeeze_m >= width {
                return Err(src.error_at(
                    &key("width_m"),
                    &o.width_m,
                    format!(
                        "the object is {width} m wide; squeezing it by {} m (gripper.squeeze_m) would close the fingers through it",
                        gripper.squeeze_m
                    ),
                ));
            }
            objects.push(Object {
                name: o.name.get_ref().clone(),
                pick: o.pick.get_ref().0,
                place: o.place.get_ref().0,
                width_m: width,
            });
        }
        // Two objects in one place, at the start or at the goal: no plan moves them.
        let points: [(&str, PointOf); 2] = [("pick", |o| &o.pick), ("place", |o| &o.place)];
        for (k, point) in points {
            let cubes: Vec<(Vector3<f64>, f64)> = objects
                .iter()
                .zip(raw.objects.get_ref())
                .map(|(o, r)| (Vector3::from(point(r).get_ref().0), o.width_m))
                .collect();
            if let Some((first, second)) = first_overlap(&cubes) {
                let (a, b) = (
                    &raw.objects.get_ref()[first],
                    &raw.objects.get_ref()[second],
                );
                return Err(src.error_at(
                    &format!("object[{second}].{k}"),
                    point(b),
                    format!(
                        "object `{}` at its {k} point overlaps object `{}` ({}:{}) at its \
                         {k} point: two objects cannot stand in one place (they may touch)",
                        b.name.get_ref(),
                        a.name.get_ref(),
                        file,
                        src.line_of(point(a).span().start),
                    ),
                ));
            }
        }
        Ok(Task {
            name: raw.name.into_inner(),
            clearance_height_m: clearance,
            gripper,
            motion,
            objects,
        })
    }
}

/// The first pair (by the later object's index, then the earlier's) of cubes — centre,
/// edge \[m\] — that overlap ([`collision::blocks_overlap`]), found with a spatial hash
/// of cells as wide as the widest cube: two that overlap are in the same or adjacent
/// cells, so each is compared with the cubes of its 27 cells only (linear in the number
/// of cubes for cubes that do not pile up in one place).
fn first_overlap(cubes: &[(Vector3<f64>, f64)]) -> Option<(usize, usize)> {
    let cell_m = cubes.iter().map(|c| c.1).fold(0.0, f64::max);
    if cell_m.is_nan() || cell_m <= 0.0 {
        return None;
    }
    // Coordinates are within ±10 m and edges above 0: the cast saturates for absurdly
    // small edges, which only puts more cubes in one cell.
    let cell = |p: &Vector3<f64>| p.map(|v| (v / cell_m).floor() as i64);
    let mut grid: std::collections::HashMap<Vector3<i64>, Vec<usize>> =
        std::collections::HashMap::with_capacity(cubes.len());
    for (i, (p, w)) in cubes.iter().enumerate() {
        let c = cell(p);
        let mut hit: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(near) = grid.get(&(c + Vector3::new(dx, dy, dz))) else {
                        continue;
                    };
                    for &j in near {
                        let (q, v) = &cubes[j];
                        if collision::blocks_overlap(*v, q, *w, p) {
                            hit = Some(hit.map_or(j, |h| h.min(j)));
                        }
                    }
                }
            }
        }
        if let Some(j) = hit {
            return Some((j, i));
        }
        grid.entry(c).or_default().push(i);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "name = \"t\"\nclearance_height_m = 0.065\n";

    /// An object's table: name, pick, place, width.
    fn object(name: &str, pick: [f64; 3], place: [f64; 3], width: f64) -> String {
        format!(
            "[[object]]\nname = {name:?}\npick = {pick:?}\nplace = {place:?}\nwidth_m = {width}\n"
        )
    }

    fn refused(text: &str) -> InputError {
        match Task::from_toml_str(text, "t.toml") {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e,
        }
    }

    #[test]
    fn an_object_name_with_a_control_character_is_refused_where_it_is_written() {
        // As TOML writes them: a newline, a tab, a bell.
        for bad in [r"re\nd", r"tab\there", r"bell\u0007"] {
            let text = format!(
                "{HEAD}{}{}",
                object("ok", [0.22, -0.14, 0.01], [0.26, 0.05, 0.01], 0.02),
                object("X", [0.22, 0.14, 0.01], [0.26, -0.05, 0.01], 0.02)
                    .replace("\"X\"", &format!("\"{bad}\""))
            );
            let e = refused(&text);
            assert_eq!(e.line, Some(9), "{e}");
            assert_eq!(e.key.as_deref(), Some("object[1].name"), "{e}");
            assert!(e.message.contains("control characters"), "{e}");
        }
    }

    #[test]
    fn more_objects_than_the_limit_are_refused_with_the_count() {
        let many = |n: usize| {
            let objects: String = (0..n)
                .map(|i| {
                    // A grid 10 mm apart of 5 mm cubes, up to 20 a row.
                    let x = 0.2 + 0.01 * (i % 20) as f64;
                    let y = -0.1 + 0.01 * (i / 20) as f64;
                    object(
                        &format!("o{i}"),
                        [x, y, 0.0025],
                        [x, y + 0.1, 0.0025],
                        0.005,
                    )
                })
                .collect();
            format!("{HEAD}{objects}")
        };
        assert!(Task::from_toml_str(&many(MAX_OBJECTS), "t.toml").is_ok());
        let e = refused(&many(MAX_OBJECTS + 1));
        assert_eq!(e.line, Some(3), "{e}");
        assert!(
            e.message.contains(&format!("{} objects", MAX_OBJECTS + 1)),
            "{e}"
        );
        assert!(e.message.contains(&format!("at most {MAX_OBJECTS}")), "{e}");
    }

    #[test]
    fn two_objects_in_one_place_are_refused_naming_both() {
        // The same start: lines 3 and 8 begin the two objects' tables.
        let text = format!(
            "{HEAD}{}{}",
            object("red", [0.22, -0.14, 0.01], [0.26, 0.05, 0.01], 0.02),
            object("green", [0.225, -0.135, 0.015], [0.26, 0.05, 0.03], 0.02)
        );
        let e = refused(&text);
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(10), Some("object[1].pick"))
        );
        assert!(e.message.contains("`green`"), "{e}");
        assert!(e.message.contains("`red` (t.toml:5)"), "{e}");
        // The same goal.
        let text = format!(
            "{HEAD}{}{}{}",
            object("red", [0.22, -0.14, 0.01], [0.26, 0.05, 0.01], 0.02),
            object("green", [0.275, -0.03, 0.01], [0.26, 0.05, 0.03], 0.02),
            object("blue", [0.23, 0.14, 0.01], [0.261, 0.05, 0.015], 0.02)
        );
        let e = refused(&text);
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(16), Some("object[2].place"))
        );
        assert!(e.message.contains("`red` (t.toml:6)"), "{e}");
    }

    #[test]
    fn stacked_and_side_by_side_objects_that_touch_are_accepted() {
        // The stacking task: the places touch, one on another (and pressing by less
        // than the contact allowance); starts side by side, touching.
        let text = format!(
            "{HEAD}{}{}{}",
            object("red", [0.22, -0.02, 0.01], [0.26, 0.05, 0.01], 0.02),
            object("green", [0.22, 0.0, 0.01], [0.26, 0.05, 0.03], 0.02),
            object("blue", [0.24, 0.0, 0.01], [0.26, 0.05, 0.048], 0.02)
        );
        assert!(Task::from_toml_str(&text, "t.toml").is_ok(), "{text}");
    }
}
