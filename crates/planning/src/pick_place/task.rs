//! The pick-and-place task file (TOML).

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: Spanned<String>,
    pick: Spanned<Vec3>,
    place: Spanned<Vec3>,
    width_m: Spanned<f64>,
}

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
        let mut objects = Vec::new();
        for (i, o) in raw.objects.get_ref().iter().enumerate() {
            let key = |k: &str| format!("object[{i}].{k}");
            if o.name.get_ref().trim().is_empty() {
                return Err(src.error_at(&key("name"), &o.name, "must not be empty"));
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
        Ok(Task {
            name: raw.name.into_inner(),
            clearance_height_m: clearance,
            gripper,
            motion,
            objects,
        })
    }
}
