//! A chain arm's description file: TOML that holds the URDF's joints exactly, each with
//! its servo, and the tool frame; every fault located by line and key.
//!
//! ```toml
//! name = "SO-101"
//! structure = "pitch-roll"
//! [urdf]
//! file = "so101_new_calib.urdf"
//! base_link = "base_link"
//! [[joint]]
//! name = "shoulder_pan"
//! parent = "base_link"
//! child = "shoulder_link"
//! xyz = [0.0388353, -8.97657e-09, 0.0624]
//! rpy = [3.14159, 4.18253e-17, -3.14159]
//! axis = [0.0, 0.0, 1.0]
//! [joint.servo]
//! id = 1
//! # ... the other four joints, [tool], and optionally [gripper] with its [gripper.servo]
//! ```

use serde::Deserialize;
use toml::Spanned;
use toml_input::Vec3;

use super::body::{LinkBody, MAX_BODY_EDGE_M, MAX_BODY_MASS_KG, MIN_BODY_EDGE_M};
use super::servo::{MAX_TICK, TurnServo};
use super::{CHAIN_JOINTS, ChainArm, ChainJoint, ToolFrame};
use crate::error::{DescriptionError, DescriptionErrorKind as Kind};

/// The longest joint offset a description may give \[m\].
const MAX_OFFSET_M: f64 = 1.0;
/// The largest roll, pitch or yaw of a joint origin \[rad\] (a turn and a bit).
const MAX_RPY_RAD: f64 = 7.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArm {
    name: Spanned<String>,
    structure: Spanned<String>,
    urdf: RawUrdf,
    joint: Spanned<Vec<RawJoint>>,
    tool: RawTool,
    #[serde(default)]
    gripper: Option<RawJoint>,
    #[serde(default)]
    body: Vec<RawBody>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    link: Spanned<String>,
    mass_kg: Spanned<f64>,
    xyz: Spanned<Vec3>,
    rpy: Spanned<Vec3>,
    size: Spanned<Vec3>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUrdf {
    #[serde(default)]
    file: Option<String>,
    base_link: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: Spanned<String>,
    parent: Spanned<String>,
    child: Spanned<String>,
    xyz: Spanned<Vec3>,
    rpy: Spanned<Vec3>,
    axis: Spanned<Vec3>,
    servo: RawServo,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawServo {
    id: Spanned<i64>,
    ticks_per_turn: Spanned<i64>,
    center: Spanned<i64>,
    min: Spanned<i64>,
    max: Spanned<i64>,
    home: Spanned<i64>,
    sign: Spanned<i64>,
    angle_at_center_deg: Spanned<f64>,
    max_speed_ticks_per_s: Spanned<f64>,
    #[serde(default)]
    homing_offset: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTool {
    link: Spanned<String>,
    xyz: Spanned<Vec3>,
    rpy: Spanned<Vec3>,
}

struct Source<'a> {
    inner: toml_input::Source<'a>,
}

impl Source<'_> {
    fn error<T>(&self, key: &str, at: &Spanned<T>, message: String) -> DescriptionError {
        DescriptionError {
            file: self.inner.file.to_string(),
            line: Some(self.inner.line_of(at.span().start)),
            key: Some(key.to_string()),
            kind: Kind::Chain(message),
        }
    }

    fn vector(
        &self,
        key: &str,
        v: &Spanned<Vec3>,
        max: f64,
        unit: &str,
    ) -> Result<[f64; 3], DescriptionError> {
        let x = v.get_ref().0;
        if x.iter().all(|c| c.is_finite() && c.abs() <= max) {
            Ok(x)
        } else {
            Err(self.error(
                key,
                v,
                format!("each number must be finite and within ±{max} {unit}, got {x:?}"),
            ))
        }
    }

    fn int(&self, key: &str, v: &Spanned<i64>, lo: i64, hi: i64) -> Result<i64, DescriptionError> {
        let x = *v.get_ref();
        if (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(self.error(key, v, format!("must be in {lo}..={hi}, got {x}")))
        }
    }

    fn servo(&self, prefix: &str, raw: &RawServo) -> Result<TurnServo, DescriptionError> {
        let k = |n: &str| format!("{prefix}.servo.{n}");
        let top = i64::from(MAX_TICK);
        // Each cast below is bounded by the range just checked.
        let id = self.int(&k("id"), &raw.id, 0, 253)? as u8;
        let per_turn = self.int(&k("ticks_per_turn"), &raw.ticks_per_turn, 16, top + 1)? as u16;
        let center = self.int(&k("center"), &raw.center, 0, top)? as u16;
        let min = self.int(&k("min"), &raw.min, 0, top)? as u16;
        let max = self.int(&k("max"), &raw.max, 0, top)? as u16;
        if min > max {
            return Err(self.error(
                &k("min"),
                &raw.min,
                format!("min {min} is greater than max {max}"),
            ));
        }
        let home = self.int(&k("home"), &raw.home, i64::from(min), i64::from(max))? as u16;
        let sign = match *raw.sign.get_ref() {
            1 => 1,
            -1 => -1,
            other => {
                return Err(self.error(
                    &k("sign"),
                    &raw.sign,
                    format!("sign must be 1 or -1, got {other}"),
                ));
            }
        };
        let deg = *raw.angle_at_center_deg.get_ref();
        if !(deg.is_finite() && (-180.0..=180.0).contains(&deg)) {
            return Err(self.error(
                &k("angle_at_center_deg"),
                &raw.angle_at_center_deg,
                format!("must be in [-180, 180] deg, got {deg:?}"),
            ));
        }
        let speed = *raw.max_speed_ticks_per_s.get_ref();
        if !(speed.is_finite() && (1.0..=10_000.0).contains(&speed)) {
            return Err(self.error(
                &k("max_speed_ticks_per_s"),
                &raw.max_speed_ticks_per_s,
                format!("must be in [1, 10000] ticks/s, got {speed:?}"),
            ));
        }
        // The register holds ±2047 (sign-magnitude, 12 bits).
        let homing_offset = match &raw.homing_offset {
            Some(h) => Some(self.int(&k("homing_offset"), h, -2047, 2047)? as i16),
            None => None,
        };
        Ok(TurnServo {
            id,
            ticks_per_turn: per_turn,
            center,
            min,
            max,
            home,
            sign,
            angle_at_center: deg.to_radians(),
            max_speed_ticks_per_s: speed,
            homing_offset,
        })
    }

    fn link_name(&self, key: &str, v: &Spanned<String>) -> Result<String, DescriptionError> {
        let s = v.get_ref();
        if s.is_empty() || s.chars().any(char::is_control) || s.chars().count() > 200 {
            return Err(self.error(
                key,
                v,
                "must be a name of 1 to 200 characters without control characters".into(),
            ));
        }
        Ok(s.clone())
    }

    fn body(&self, prefix: &str, raw: &RawBody) -> Result<LinkBody, DescriptionError> {
        let k = |n: &str| format!("{prefix}.{n}");
        let mass = *raw.mass_kg.get_ref();
        if !(mass.is_finite() && mass > 0.0 && mass <= MAX_BODY_MASS_KG) {
            return Err(self.error(
                &k("mass_kg"),
                &raw.mass_kg,
                format!("must be in (0, {MAX_BODY_MASS_KG}] kg, got {mass:?}"),
            ));
        }
        let size = raw.size.get_ref().0;
        if !size
            .iter()
            .all(|e| (MIN_BODY_EDGE_M..=MAX_BODY_EDGE_M).contains(e))
        {
            return Err(self.error(
                &k("size"),
                &raw.size,
                format!(
                    "each edge must be from {MIN_BODY_EDGE_M} to {MAX_BODY_EDGE_M} m, got {size:?}"
                ),
            ));
        }
        Ok(LinkBody {
            link: self.link_name(&k("link"), &raw.link)?,
            mass_kg: mass,
            xyz: self.vector(&k("xyz"), &raw.xyz, MAX_OFFSET_M, "m")?,
            rpy: self.vector(&k("rpy"), &raw.rpy, MAX_RPY_RAD, "rad")?,
            size,
        })
    }

    fn joint(&self, prefix: &str, raw: &RawJoint) -> Result<ChainJoint, DescriptionError> {
        let k = |n: &str| format!("{prefix}.{n}");
        let axis = self.vector(&k("axis"), &raw.axis, 1.0, "")?;
        if nalgebra::Vector3::from(axis).norm() < 1e-3 {
            return Err(self.error(
                &k("axis"),
                &raw.axis,
                format!("must be a direction (a unit vector), got {axis:?}"),
            ));
        }
        Ok(ChainJoint {
            name: self.link_name(&k("name"), &raw.name)?,
            parent: self.link_name(&k("parent"), &raw.parent)?,
            child: self.link_name(&k("child"), &raw.child)?,
            xyz: self.vector(&k("xyz"), &raw.xyz, MAX_OFFSET_M, "m")?,
            rpy: self.vector(&k("rpy"), &raw.rpy, MAX_RPY_RAD, "rad")?,
            axis,
            servo: self.servo(prefix, &raw.servo)?,
        })
    }
}

/// An angle \[rad\] in degrees, as the shortest text whose value in radians
/// (`f64::to_radians`, as the reader converts it) is the angle exactly: the degree value
/// itself or one of its nearest neighbours, so that a description reads back equal.
fn degrees_text(rad: f64) -> String {
    let d = rad.to_degrees();
    let (mut up, mut down) = (d, d);
    for _ in 0..8 {
        for c in [up, down] {
            if c.to_radians() == rad {
                return format!("{c:?}");
            }
        }
        up = up.next_up();
        down = down.next_down();
    }
    format!("{d:?}")
}

/// The angle \[rad\] a description file gives back for `rad` (its text is in degrees):
/// `rad` itself where a degree value reads back to it exactly, else the nearest that does
/// (within about 1e-17 rad). What a computed angle is set to before it is written, so
/// that the arm written and the arm read are the same.
pub fn as_stored_angle(rad: f64) -> f64 {
    degrees_text(rad)
        .parse::<f64>()
        .map_or(rad, f64::to_radians)
}

/// Whether a description's text is a chain arm's (it names a `structure`); the Pioneer
/// Arm's description has none.
pub fn is_chain_description(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("structure"))
}

impl ChainArm {
    /// Parses and validates a chain arm's description. `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<ChainArm, DescriptionError> {
        let src = Source {
            inner: toml_input::Source::new(text, file),
        };
        let raw: RawArm = src.inner.deserialize().map_err(|e| DescriptionError {
            file: e.file,
            line: e.line,
            key: e.key,
            kind: Kind::Syntax(e.message),
        })?;
        if let Some(problem) = crate::description::name_problem(raw.name.get_ref()) {
            return Err(DescriptionError {
                file: file.to_string(),
                line: Some(src.inner.line_of(raw.name.span().start)),
                key: Some("name".into()),
                kind: problem,
            });
        }
        if raw.structure.get_ref() != "pitch-roll" {
            return Err(src.error(
                "structure",
                &raw.structure,
                format!(
                    "`{}` is not a structure this toolkit knows; a URDF arm's is \
                     \"pitch-roll\" (the Pioneer Arm's description has no `structure`)",
                    raw.structure.get_ref()
                ),
            ));
        }
        let joints = raw.joint.get_ref();
        if joints.len() != CHAIN_JOINTS {
            return Err(src.error(
                "joint",
                &raw.joint,
                format!(
                    "a 5-DOF arm has {CHAIN_JOINTS} [[joint]] tables, got {}",
                    joints.len()
                ),
            ));
        }
        let mut parsed = Vec::with_capacity(CHAIN_JOINTS);
        for (i, j) in joints.iter().enumerate() {
            parsed.push(src.joint(&format!("joint[{}]", i + 1), j)?);
        }
        let Ok(parsed) = <[ChainJoint; CHAIN_JOINTS]>::try_from(parsed) else {
            unreachable!("the length was checked above")
        };
        let tool = ToolFrame {
            link: src.link_name("tool.link", &raw.tool.link)?,
            xyz: src.vector("tool.xyz", &raw.tool.xyz, MAX_OFFSET_M, "m")?,
            rpy: src.vector("tool.rpy", &raw.tool.rpy, MAX_RPY_RAD, "rad")?,
        };
        let gripper = raw
            .gripper
            .as_ref()
            .map(|g| src.joint("gripper", g))
            .transpose()?;
        let base_link = src.link_name("urdf.base_link", &raw.urdf.base_link)?;
        let mut bodies = Vec::with_capacity(raw.body.len());
        for (i, b) in raw.body.iter().enumerate() {
            bodies.push(src.body(&format!("body[{}]", i + 1), b)?);
        }
        let arm = ChainArm::new(
            raw.name.into_inner(),
            raw.urdf.file,
            base_link,
            parsed,
            tool,
            gripper,
        )
        .map_err(|e| DescriptionError {
            file: file.to_string(),
            line: Some(src.inner.line_of(raw.joint.span().start)),
            key: Some("joint".into()),
            kind: Kind::Chain(e.to_string()),
        })?;
        arm.with_bodies(bodies).map_err(|e| {
            // The body named: the first whose link is refused.
            let i = raw
                .body
                .iter()
                .position(|b| e.at.contains(&format!("`{}`", b.link.get_ref())))
                .unwrap_or(0);
            DescriptionError {
                file: file.to_string(),
                line: raw
                    .body
                    .get(i)
                    .map(|b| src.inner.line_of(b.link.span().start)),
                key: Some(format!("body[{}].link", i + 1)),
                kind: Kind::Chain(e.to_string()),
            }
        })
    }

    /// Every value of the description as `(dotted key, value)`, without the name: a
    /// joint's keys are under its name (`joint.elbow_flex.servo.center`), arrays written
    /// without spaces. What a program records of the arm it was written for.
    pub fn fields(&self) -> Vec<(String, String)> {
        let v3 = |v: &[f64; 3]| format!("[{:?},{:?},{:?}]", v[0], v[1], v[2]);
        let mut out = vec![("urdf.base_link".to_string(), self.base_link.clone())];
        if let Some(f) = &self.source {
            out.push(("urdf.file".to_string(), f.clone()));
        }
        let joints = self.joints.iter().map(|j| ("joint", j));
        for (table, j) in joints.chain(self.gripper.iter().map(|g| ("gripper", g))) {
            let k = |field: &str| format!("{table}.{}.{field}", j.name);
            let s = &j.servo;
            out.extend([
                (k("parent"), j.parent.clone()),
                (k("child"), j.child.clone()),
                (k("xyz"), v3(&j.xyz)),
                (k("rpy"), v3(&j.rpy)),
                (k("axis"), v3(&j.axis)),
                (k("servo.id"), s.id.to_string()),
                (k("servo.ticks_per_turn"), s.ticks_per_turn.to_string()),
                (k("servo.center"), s.center.to_string()),
                (k("servo.min"), s.min.to_string()),
                (k("servo.max"), s.max.to_string()),
                (k("servo.home"), s.home.to_string()),
                (k("servo.sign"), s.sign.to_string()),
                (
                    k("servo.angle_at_center_deg"),
                    degrees_text(s.angle_at_center),
                ),
                (
                    k("servo.max_speed_ticks_per_s"),
                    format!("{:?}", s.max_speed_ticks_per_s),
                ),
            ]);
            // Only when calibrated from the servos: older descriptions keep their hash.
            if let Some(h) = s.homing_offset {
                out.push((k("servo.homing_offset"), h.to_string()));
            }
        }
        out.extend([
            ("tool.link".to_string(), self.tool.link.clone()),
            ("tool.xyz".to_string(), v3(&self.tool.xyz)),
            ("tool.rpy".to_string(), v3(&self.tool.rpy)),
        ]);
        for b in self.bodies() {
            let k = |field: &str| format!("body.{}.{field}", b.link);
            out.extend([
                (k("mass_kg"), format!("{:?}", b.mass_kg)),
                (k("xyz"), v3(&b.xyz)),
                (k("rpy"), v3(&b.rpy)),
                (k("size"), v3(&b.size)),
            ]);
        }
        out.sort();
        out
    }

    /// The description as commented TOML that [`ChainArm::from_toml_str`] reads back to
    /// an equal arm (numbers written in the shortest form that reads back exactly).
    pub fn to_toml(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let v3 = |v: &[f64; 3]| format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2]);
        let q = |t: &str| toml::Value::String(t.to_string()).to_string();
        let _ = writeln!(
            s,
            "# Arm description of a serial chain (pioneer-arm import-urdf).\n\
             # The joints are the URDF's: origin xyz [m] and rpy [rad] in the parent link,\n\
             # axis in the joint frame; model angles are the URDF joint positions.\n\
             # model angle = sign * (tick - center) * 360 deg / ticks_per_turn + angle_at_center_deg\n"
        );
        let _ = writeln!(s, "name = {}", q(&self.name));
        let _ = writeln!(
            s,
            "structure = \"pitch-roll\"  # pan, three parallel pitch axes, then the wrist roll\n"
        );
        let _ = writeln!(s, "[urdf]");
        if let Some(f) = &self.source {
            let _ = writeln!(s, "file = {}  # the URDF it was imported from", q(f));
        }
        let _ = writeln!(s, "base_link = {}  # the base frame\n", q(&self.base_link));
        let joint = |s: &mut String, table: &str, j: &ChainJoint| {
            let _ = writeln!(s, "name = {}", q(&j.name));
            let _ = writeln!(s, "parent = {}", q(&j.parent));
            let _ = writeln!(s, "child = {}", q(&j.child));
            let _ = writeln!(s, "xyz = {}", v3(&j.xyz));
            let _ = writeln!(s, "rpy = {}", v3(&j.rpy));
            let _ = writeln!(s, "axis = {}", v3(&j.axis));
            let sv = &j.servo;
            let _ = writeln!(s, "[{table}.servo]");
            let _ = writeln!(s, "id = {}  # bus ID", sv.id);
            let _ = writeln!(s, "ticks_per_turn = {}", sv.ticks_per_turn);
            let _ = writeln!(s, "center = {}  # tick at angle_at_center_deg", sv.center);
            let _ = writeln!(s, "min = {}  # lowest tick allowed", sv.min);
            let _ = writeln!(s, "max = {}  # highest tick allowed", sv.max);
            let _ = writeln!(s, "home = {}  # tick of the rest pose", sv.home);
            let _ = writeln!(
                s,
                "sign = {}  # +1 or -1: direction of increasing ticks",
                sv.sign
            );
            let _ = writeln!(
                s,
                "angle_at_center_deg = {}",
                degrees_text(sv.angle_at_center)
            );
            let _ = writeln!(
                s,
                "max_speed_ticks_per_s = {:?}  # fastest allowed motion",
                sv.max_speed_ticks_per_s
            );
            if let Some(h) = sv.homing_offset {
                let _ = writeln!(
                    s,
                    "homing_offset = {h}  # the servo's Homing_Offset register when calibrated"
                );
            }
            let _ = writeln!(s);
        };
        for j in &self.joints {
            let _ = writeln!(s, "[[joint]]");
            joint(&mut s, "joint", j);
        }
        let _ = writeln!(s, "[tool]  # fixed to the last joint's link");
        let _ = writeln!(s, "link = {}", q(&self.tool.link));
        let _ = writeln!(s, "xyz = {}", v3(&self.tool.xyz));
        let _ = writeln!(s, "rpy = {}", v3(&self.tool.rpy));
        if let Some(g) = &self.gripper {
            let _ = writeln!(s, "\n[gripper]  # the jaw's joint");
            joint(&mut s, "gripper", g);
        }
        if !self.bodies().is_empty() {
            let _ = writeln!(
                s,
                "# The links' bodies: a box fixed in each link's frame (centre xyz [m], rpy [rad],\n\
                 # edge lengths size [m]), for the collision checks and the animation. Imported:\n\
                 # the box of uniform density with the link's URDF mass and inertia tensor."
            );
        }
        for b in self.bodies() {
            let _ = writeln!(s, "[[body]]");
            let _ = writeln!(s, "link = {}", q(&b.link));
            let _ = writeln!(s, "mass_kg = {:?}", b.mass_kg);
            let _ = writeln!(s, "xyz = {}", v3(&b.xyz));
            let _ = writeln!(s, "rpy = {}", v3(&b.rpy));
            let _ = writeln!(s, "size = {}\n", v3(&b.size));
        }
        s.truncate(s.trim_end().len());
        s.push('\n');
        s
    }
}
