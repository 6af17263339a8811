//! A chain arm from a URDF (read with `urdf-rs`), and a chain arm as a URDF.
//!
//! The path from the URDF's root link to the tool link must hold exactly five revolute
//! (or continuous) joints; fixed joints on it are folded into the next joint's origin (or,
//! after the last, into the tool frame). A revolute joint hanging from the last link, off
//! the path, is the gripper. Each servo follows LeRobot's convention for the STS3215:
//! 4096 ticks a turn, tick 2048 at the URDF's zero, increasing ticks increasing the joint
//! position, the range the URDF's limits.

use std::collections::{HashMap, HashSet};
use std::f64::consts::{PI, TAU};
use std::fmt::Write;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::body::{InertialError, LinkBody};
use super::fk::rpy_matrix;
use super::servo::{MAX_TICK, TurnServo};
use super::structure::StructureError;
use super::{CHAIN_JOINTS, ChainArm, ChainJoint, ToolFrame};

/// The tool link chosen when none is named, if the URDF has it (the SO-101's).
pub const DEFAULT_TOOL_LINK: &str = "gripper_frame_link";
/// Ticks per turn of an imported servo (the Feetech STS3215).
pub const IMPORT_TICKS_PER_TURN: u16 = 4096;
/// An imported servo's speed limit \[ticks/s\]: half a turn a second, under the STS3215's
/// no-load speed.
pub const IMPORT_SPEED_TICKS_PER_S: f64 = 2048.0;

/// Why a URDF cannot be imported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// The text is not a URDF `urdf-rs` reads.
    #[error("{file}: not a URDF: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What the reader said.
        message: String,
    },
    /// The URDF's chain is not one the toolkit supports.
    #[error("{file}: {error}")]
    Chain {
        /// The file.
        file: String,
        /// The joint or link that breaks it, and why.
        error: StructureError,
    },
}

fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(*r).euler_angles();
    [roll, pitch, yaw]
}

/// The import's servo for a joint with URDF limits `[lower, upper]` \[rad\].
fn servo(id: u8, lower: f64, upper: f64) -> TurnServo {
    let per_turn = f64::from(IMPORT_TICKS_PER_TURN);
    let center = IMPORT_TICKS_PER_TURN / 2;
    let tick = |a: f64| f64::from(center) + a * per_turn / TAU;
    let top = f64::from(MAX_TICK);
    // Inside the limits: the lowest tick at or above `lower`, the highest at or below
    // `upper` (both clamped to the register's range).
    // The 1e-6 forgives the rounding of a limit written from a tick (an export's).
    let min = (tick(lower) - 1e-6).ceil().clamp(0.0, top) as u16;
    let max = (tick(upper) + 1e-6).floor().clamp(0.0, top) as u16;
    let (min, max) = if min <= max {
        (min, max)
    } else {
        (0, MAX_TICK)
    };
    TurnServo {
        id,
        ticks_per_turn: IMPORT_TICKS_PER_TURN,
        center,
        min,
        max,
        home: center.clamp(min, max),
        sign: 1,
        angle_at_center: 0.0,
        max_speed_ticks_per_s: IMPORT_SPEED_TICKS_PER_S,
        homing_offset: None,
    }
}

/// A link whose body an import left out, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LeftOut {
    /// The URDF link.
    pub link: String,
    /// Why its inertial gives no box.
    pub reason: InertialError,
}

/// What an import made: the arm, and the links with a mass whose inertial gave no body.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The arm, with a body for each link on the chain (and the gripper's moving link)
    /// whose inertial gives one.
    pub arm: ChainArm,
    /// The links left without a body.
    pub left_out: Vec<LeftOut>,
}

impl Imported {
    /// The description ([`ChainArm::to_toml`]) with a comment for each body left out.
    pub fn to_toml(&self) -> String {
        let mut s = self.arm.to_toml();
        for l in &self.left_out {
            let _ = writeln!(s, "\n# No body for `{}`: {}.", l.link, l.reason);
        }
        s
    }
}

/// Reads a URDF and builds the chain arm from its root link to `tool_link` (by default
/// [`DEFAULT_TOOL_LINK`]). `file` names the source in errors and in the description;
/// `name` is the arm's name (the URDF's robot name when `None`). The links' bodies are
/// their inertia-equivalent boxes ([`LinkBody::from_inertial`]); see
/// [`import_urdf_report`] for the links left without one.
pub fn import_urdf(
    text: &str,
    file: &str,
    tool_link: Option<&str>,
    name: Option<&str>,
) -> Result<ChainArm, ImportError> {
    import_urdf_report(text, file, tool_link, name).map(|i| i.arm)
}

/// [`import_urdf`], with the links whose inertial gave no body.
pub fn import_urdf_report(
    text: &str,
    file: &str,
    tool_link: Option<&str>,
    name: Option<&str>,
) -> Result<Imported, ImportError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ImportError::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let fail = |at: String, reason: String| ImportError::Chain {
        file: file.to_string(),
        error: StructureError { at, reason },
    };
    let by_child: HashMap<&str, &urdf_rs::Joint> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j))
        .collect();
    let links: HashSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !by_child.contains_key(l))
        .collect();
    let [root] = roots[..] else {
        return Err(fail(
            "the links".into(),
            format!(
                "a serial arm has one root link (no joint's child); this URDF has {}: {}",
                roots.len(),
                roots.join(", ")
            ),
        ));
    };
    let tool_name = match tool_link {
        Some(t) => t,
        None if links.contains(DEFAULT_TOOL_LINK) => DEFAULT_TOOL_LINK,
        None => {
            let mut names: Vec<&str> = links.iter().copied().collect();
            names.sort_unstable();
            return Err(fail(
                "the tool link".into(),
                format!(
                    "the URDF has no `{DEFAULT_TOOL_LINK}`; name the tool link with \
                     --tool-link (its links: {})",
                    names.join(", ")
                ),
            ));
        }
    };
    if !links.contains(tool_name) {
        return Err(fail(
            format!("tool link `{tool_name}`"),
            "the URDF has no link of that name".into(),
        ));
    }
    // The path from the tool link up to the root (a cycle is refused).
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut link = tool_name;
    while let Some(j) = by_child.get(link) {
        if path.len() > robot.joints.len() {
            return Err(fail(
                format!("joint `{}`", j.name),
                "the joints form a loop".into(),
            ));
        }
        path.push(j);
        link = j.parent.link.as_str();
    }
    path.reverse();
    for j in &path {
        if !movable(j) && j.joint_type != urdf_rs::JointType::Fixed {
            return Err(fail(
                format!("joint `{}`", j.name),
                format!(
                    "a {:?} joint on the way to the tool; the arms supported have revolute \
                     joints only",
                    j.joint_type
                )
                .to_lowercase(),
            ));
        }
    }
    let count = path.iter().filter(|j| movable(j)).count();
    if count != CHAIN_JOINTS {
        let names: Vec<&str> = path
            .iter()
            .filter(|j| movable(j))
            .map(|j| j.name.as_str())
            .collect();
        let at = match path.iter().filter(|j| movable(j)).nth(CHAIN_JOINTS) {
            Some(extra) => format!("joint `{}`", extra.name),
            None => format!("tool link `{tool_name}`"),
        };
        return Err(fail(
            at,
            format!(
                "the path from `{root}` to `{tool_name}` has {count} revolute joints ({}); \
                 a 5-DOF arm has {CHAIN_JOINTS}",
                names.join(", ")
            ),
        ));
    }
    // Fold fixed joints into the next movable joint's origin (or the tool frame).
    let mut pending: Option<(Matrix3<f64>, Vector3<f64>)> = None;
    let fold =
        |pending: &mut Option<(Matrix3<f64>, Vector3<f64>)>, xyz: [f64; 3], rpy: [f64; 3]| {
            match pending.take() {
                None => (xyz, rpy),
                Some((r, t)) => {
                    let p = t + r * Vector3::from(xyz);
                    (p.into(), rpy_of(&(r * rpy_matrix(rpy))))
                }
            }
        };
    let mut joints = Vec::with_capacity(CHAIN_JOINTS);
    let mut parent = root.to_string();
    for j in path.iter().copied().chain(gripper_candidate(&robot, &path)) {
        check_numbers(j).map_err(|reason| fail(format!("joint `{}`", j.name), reason))?;
    }
    let link_of: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    // Each link's body, in the frame of the arm link it is fixed to (its host).
    let mut bodies = Vec::new();
    let mut left_out = Vec::new();
    let mut body = |link: &str, host: &str, to_host: Option<(Matrix3<f64>, Vector3<f64>)>| {
        let Some(l) = link_of.get(link) else {
            return;
        };
        match body_of(l, host, to_host) {
            Ok(Some(b)) => bodies.push(b),
            Ok(None) => {}
            Err(e) => left_out.push(LeftOut {
                link: link.to_string(),
                reason: e,
            }),
        }
    };
    body(root, root, None);
    for j in &path {
        let (xyz, rpy) = (*j.origin.xyz, *j.origin.rpy);
        if movable(j) {
            let (xyz, rpy) = fold(&mut pending, xyz, rpy);
            let (lower, upper) = match j.joint_type {
                urdf_rs::JointType::Continuous => (-PI, PI),
                _ => (j.limit.lower, j.limit.upper),
            };
            let axis = Vector3::from(*j.axis.xyz);
            joints.push(ChainJoint {
                name: j.name.clone(),
                parent: parent.clone(),
                child: j.child.link.clone(),
                xyz,
                rpy,
                axis: axis.normalize().into(),
                servo: servo(joints.len() as u8 + 1, lower, upper),
            });
            parent = j.child.link.clone();
            body(&parent, &parent, None);
        } else {
            let (r0, t0) = pending.unwrap_or((Matrix3::identity(), Vector3::zeros()));
            pending = Some((r0 * rpy_matrix(rpy), t0 + r0 * Vector3::from(xyz)));
            body(&j.child.link, &parent, pending);
        }
    }
    if let Some(g) = gripper_candidate(&robot, &path) {
        body(&g.child.link, &g.child.link, None);
    }
    let (tool_xyz, tool_rpy) = fold(&mut pending, [0.0; 3], [0.0; 3]);
    let gripper = gripper_candidate(&robot, &path).map(|j| ChainJoint {
        name: j.name.clone(),
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        xyz: *j.origin.xyz,
        rpy: *j.origin.rpy,
        axis: Vector3::from(*j.axis.xyz).normalize().into(),
        servo: servo(CHAIN_JOINTS as u8 + 1, j.limit.lower, j.limit.upper),
    });
    let Ok(joints) = <[ChainJoint; CHAIN_JOINTS]>::try_from(joints) else {
        unreachable!("five movable joints were counted above")
    };
    let tool = ToolFrame {
        link: tool_name.to_string(),
        xyz: tool_xyz,
        rpy: tool_rpy,
    };
    let name = name.map_or_else(|| robot.name.clone(), str::to_string);
    let source = std::path::Path::new(file)
        .file_name()
        .map(|f| f.to_string_lossy().into_owned());
    let arm = ChainArm::new(name, source, root.to_string(), joints, tool, gripper)
        .and_then(|arm| arm.with_bodies(bodies))
        .map_err(|error| ImportError::Chain {
            file: file.to_string(),
            error,
        })?;
    // What is written must read back (fixed joints folded together could reach beyond
    // a description's bounds).
    ChainArm::from_toml_str(&arm.to_toml(), file).map_err(|e| {
        fail(
            e.key
                .map_or_else(|| "the description".to_string(), |k| format!("`{k}`")),
            e.kind.to_string(),
        )
    })?;
    Ok(Imported { arm, left_out })
}

/// The inertia-equivalent box of a URDF link ([`LinkBody::from_inertial`]), carried into
/// the frame of its host link by `to_host` (a link on fixed joints from the host); `None`
/// for a link with no mass.
fn body_of(
    link: &urdf_rs::Link,
    host: &str,
    to_host: Option<(Matrix3<f64>, Vector3<f64>)>,
) -> Result<Option<LinkBody>, InertialError> {
    let i = &link.inertial;
    let t = &i.inertia;
    let Some(mut b) = LinkBody::from_inertial(
        host,
        i.mass.value,
        *i.origin.xyz,
        *i.origin.rpy,
        [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz],
    )?
    else {
        return Ok(None);
    };
    if let Some((r, p)) = to_host {
        b.xyz = (p + r * Vector3::from(b.xyz)).into();
        b.rpy = rpy_of(&(r * b.rotation()));
    }
    if b.xyz.iter().any(|x| x.abs() > 1.0) {
        return Err(InertialError::Number(format!(
            "its centre of mass {:?} m is not within ±1 m of its link's origin",
            b.xyz
        )));
    }
    Ok(Some(b))
}

/// Whether a joint can move (revolute or continuous).
fn movable(j: &urdf_rs::Joint) -> bool {
    matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
    )
}

/// The gripper: the first movable joint off `path` hanging from its last link.
fn gripper_candidate<'a>(
    robot: &'a urdf_rs::Robot,
    path: &[&urdf_rs::Joint],
) -> Option<&'a urdf_rs::Joint> {
    let last = path.iter().rev().find(|j| movable(j))?.child.link.as_str();
    robot
        .joints
        .iter()
        .find(|j| movable(j) && !path.iter().any(|p| p.name == j.name) && j.parent.link == last)
}

/// The numbers of a joint, bounded as a description bounds them: offsets within ±1 m,
/// angles within ±7 rad, a non-zero axis, and finite limits in order (for a revolute
/// joint).
fn check_numbers(j: &urdf_rs::Joint) -> Result<(), String> {
    let finite = |v: &[f64; 3], max: f64| v.iter().all(|x| x.is_finite() && x.abs() <= max);
    if !finite(&j.origin.xyz, 1.0) {
        return Err(format!(
            "its origin xyz {:?} must be finite numbers within ±1 m",
            *j.origin.xyz
        ));
    }
    if !finite(&j.origin.rpy, 7.0) {
        return Err(format!(
            "its origin rpy {:?} must be finite angles within ±7 rad",
            *j.origin.rpy
        ));
    }
    if movable(j) {
        let axis = Vector3::from(*j.axis.xyz);
        if !finite(&j.axis.xyz, 1e3) || axis.norm() <= 1e-9 {
            return Err(format!(
                "its axis {:?} must be a finite, non-zero direction",
                *j.axis.xyz
            ));
        }
    }
    if j.joint_type == urdf_rs::JointType::Revolute {
        let (lo, hi) = (j.limit.lower, j.limit.upper);
        if !(lo.is_finite() && hi.is_finite() && lo <= hi && hi - lo <= TAU + 1e-9) {
            return Err(format!(
                "its limits [{lo:?}, {hi:?}] must be finite, lower ≤ upper, within a turn"
            ));
        }
    }
    Ok(())
}

impl ChainArm {
    /// The arm as a URDF: its links with their bodies (each box as the visual and the
    /// collision geometry, the boxes' inertia as the link's inertial), the five joints
    /// with the servos' limits, the tool link on a fixed joint, and the gripper.
    /// [`import_urdf`] of it gives this arm's joints back, and its bodies where a link has
    /// one box (several become their inertia-equivalent box).
    pub fn to_urdf(&self) -> String {
        let mut s = String::new();
        let esc = |t: &str| {
            t.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;")
        };
        let v = |x: &[f64; 3]| format!("{:?} {:?} {:?}", x[0], x[1], x[2]);
        let _ = writeln!(s, "<?xml version=\"1.0\"?>");
        let _ = writeln!(
            s,
            "<!-- {} as pioneer-arm describes it (its links' bodies as boxes) -->",
            esc(&self.name).replace("--", "- -")
        );
        let _ = writeln!(s, "<robot name=\"{}\">", esc(&self.name));
        let mut links = vec![self.base_link.as_str()];
        links.extend(self.joints.iter().map(|j| j.child.as_str()));
        let last = &self.joints[CHAIN_JOINTS - 1].child;
        // The tool is the last link itself, or a link fixed to it.
        let tool_is_last = self.tool.link == *last;
        if !tool_is_last {
            links.push(self.tool.link.as_str());
        }
        if let Some(g) = &self.gripper {
            links.push(g.child.as_str());
        }
        for l in links {
            let bodies: Vec<&LinkBody> = self.bodies().iter().filter(|b| b.link == l).collect();
            if bodies.is_empty() {
                let _ = writeln!(s, "  <link name=\"{}\"/>", esc(l));
                continue;
            }
            let _ = writeln!(s, "  <link name=\"{}\">", esc(l));
            // One inertial for the link: its boxes' mass, centre of mass and tensor about
            // it (the parallel-axis theorem for each box).
            let mass: f64 = bodies.iter().map(|b| b.mass_kg).sum();
            let com = bodies
                .iter()
                .map(|b| Vector3::from(b.xyz) * b.mass_kg)
                .sum::<Vector3<f64>>()
                / mass;
            let tensor = bodies
                .iter()
                .map(|b| {
                    let d = Vector3::from(b.xyz) - com;
                    b.inertia()
                        + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass_kg
                })
                .sum::<Matrix3<f64>>();
            let _ = writeln!(s, "    <inertial>");
            let _ = writeln!(
                s,
                "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
                v(&com.into())
            );
            let _ = writeln!(s, "      <mass value=\"{mass:?}\"/>");
            let _ = writeln!(
                s,
                "      <inertia ixx=\"{:?}\" ixy=\"{:?}\" ixz=\"{:?}\" iyy=\"{:?}\" iyz=\"{:?}\" izz=\"{:?}\"/>",
                tensor[(0, 0)],
                tensor[(0, 1)],
                tensor[(0, 2)],
                tensor[(1, 1)],
                tensor[(1, 2)],
                tensor[(2, 2)]
            );
            let _ = writeln!(s, "    </inertial>");
            for b in bodies {
                for tag in ["visual", "collision"] {
                    let _ = writeln!(s, "    <{tag}>");
                    let _ = writeln!(
                        s,
                        "      <origin xyz=\"{}\" rpy=\"{}\"/>",
                        v(&b.xyz),
                        v(&b.rpy)
                    );
                    let _ = writeln!(
                        s,
                        "      <geometry><box size=\"{}\"/></geometry>",
                        v(&b.size)
                    );
                    let _ = writeln!(s, "    </{tag}>");
                }
            }
            let _ = writeln!(s, "  </link>");
        }
        let joint = |s: &mut String, j: &ChainJoint| {
            let (lo, hi) = j.servo.limits();
            let _ = writeln!(s, "  <joint name=\"{}\" type=\"revolute\">", esc(&j.name));
            let _ = writeln!(
                s,
                "    <origin xyz=\"{}\" rpy=\"{}\"/>",
                v(&j.xyz),
                v(&j.rpy)
            );
            let _ = writeln!(s, "    <parent link=\"{}\"/>", esc(&j.parent));
            let _ = writeln!(s, "    <child link=\"{}\"/>", esc(&j.child));
            let _ = writeln!(s, "    <axis xyz=\"{}\"/>", v(&j.axis));
            let speed = j.servo.max_speed_ticks_per_s * j.servo.rad_per_tick();
            let _ = writeln!(
                s,
                "    <limit lower=\"{lo:?}\" upper=\"{hi:?}\" effort=\"10\" velocity=\"{speed:?}\"/>"
            );
            let _ = writeln!(s, "  </joint>");
        };
        for j in &self.joints {
            joint(&mut s, j);
        }
        if !tool_is_last {
            let _ = writeln!(
                s,
                "  <joint name=\"{}_joint\" type=\"fixed\">",
                esc(&self.tool.link)
            );
            let _ = writeln!(
                s,
                "    <origin xyz=\"{}\" rpy=\"{}\"/>",
                v(&self.tool.xyz),
                v(&self.tool.rpy)
            );
            let _ = writeln!(s, "    <parent link=\"{}\"/>", esc(last));
            let _ = writeln!(s, "    <child link=\"{}\"/>", esc(&self.tool.link));
            let _ = writeln!(s, "  </joint>");
        }
        if let Some(g) = &self.gripper {
            joint(&mut s, g);
        }
        let _ = writeln!(s, "</robot>");
        s
    }
}
