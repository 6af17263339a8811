//! What a program is written for: an arm's six servos as the file sees them (their names,
//! tick ranges and speeds) and the tool point of a servo state.
//!
//! Two arms implement it: the Pioneer's [`arm::Arm`] (RC servos, 8-bit ticks, files of
//! version 1) and a URDF chain, [`arm::chain::ChainArm`] (bus servos, 12-bit ticks,
//! version 2, its joints' names in the header). Every tool that reads, checks, samples or
//! writes a program takes either through [`ProgramArm`].

use std::fmt::{Debug, Display};
use std::hash::Hash;

use arm::chain::{CHAIN_JOINTS, ChainArm, TurnServo};
use arm::{Arm, JOINT_COUNT, SERVO_COUNT, Servo};
use nalgebra::Vector3;

/// A servo position as a program holds it: `u8` for the Pioneer's RC servos, `u16` for
/// bus servos of up to 4096 ticks per turn.
pub trait Tick:
    Copy + Ord + Default + Debug + Display + Hash + Send + Sync + 'static + Into<u32> + TryFrom<u32>
{
    /// The file version that holds ticks of this width.
    const VERSION: u8;
    /// The highest tick a file of this version holds.
    const MAX: u32;

    /// The tick as a number.
    fn to_f64(self) -> f64 {
        f64::from(self.into())
    }
}

impl Tick for u8 {
    const VERSION: u8 = 1;
    const MAX: u32 = 255;
}

impl Tick for u16 {
    const VERSION: u8 = 2;
    const MAX: u32 = 4095;
}

/// One servo column of a program: its name in the header and messages, the ticks it
/// takes and its fastest motion.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoColumn {
    /// The column's name (`base`, `shoulder_pan`, …).
    pub name: String,
    /// The servo's number on the wire (1–6 for the Pioneer, the bus ID of a chain arm's;
    /// 0 for a servo the arm does not have).
    pub number: u8,
    /// The lowest tick allowed.
    pub min: u32,
    /// The highest tick allowed (below `min` for a servo the arm does not have: every
    /// tick is refused).
    pub max: u32,
    /// The fastest motion allowed \[ticks/s\].
    pub max_speed_ticks_per_s: f64,
}

impl ServoColumn {
    /// Whether `tick` is within `[min, max]`.
    pub fn contains(&self, tick: u32) -> bool {
        tick >= self.min && tick <= self.max
    }
}

/// An arm a program can be written for.
pub trait ProgramArm: Sync {
    /// The width of its ticks (and so the file version).
    type Tick: Tick;

    /// The description's name.
    fn arm_name(&self) -> &str;
    /// The description's canonical text (what its hash is of).
    fn canonical_toml(&self) -> String;
    /// Every value of the description, `(dotted key, value)`, without the name.
    fn arm_fields(&self) -> Vec<(String, String)>;
    /// Servos 1–6 as program columns.
    fn servo_columns(&self) -> [ServoColumn; SERVO_COUNT];
    /// The tool point \[m, base frame\] with the servos at `ticks` (fractional).
    fn tool_point(&self, ticks: &[f64; SERVO_COUNT]) -> Vector3<f64>;
    /// Where the vertical axis the arm turns about (the base's yaw, a chain's pan)
    /// crosses z = 0 \[m\]: what a side view measures its distances from.
    fn yaw_axis_xy(&self) -> [f64; 2];
    /// The lowest height of the arm with the servos at `ticks` \[m\] and what is there
    /// (a joint, the tool point or a body), for an arm whose programs are checked against
    /// the desk this way (a chain arm: its skeleton and its links' boxes); `None` for the
    /// Pioneer, whose programs the collision crate checks against its solids and scene.
    fn lowest_point_m(&self, _ticks: &[f64; SERVO_COUNT]) -> Option<(f64, String)> {
        None
    }
}

impl ProgramArm for Arm {
    type Tick = u8;

    fn arm_name(&self) -> &str {
        &self.name
    }

    fn canonical_toml(&self) -> String {
        self.to_toml()
    }

    fn arm_fields(&self) -> Vec<(String, String)> {
        self.fields()
    }

    fn servo_columns(&self) -> [ServoColumn; SERVO_COUNT] {
        let servos = self.servos();
        std::array::from_fn(|i| ServoColumn {
            name: Servo::ALL[i].name().to_string(),
            number: Servo::ALL[i].number(),
            min: u32::from(servos[i].min),
            max: u32::from(servos[i].max),
            max_speed_ticks_per_s: servos[i].max_speed_ticks_per_s,
        })
    }

    fn tool_point(&self, ticks: &[f64; SERVO_COUNT]) -> Vector3<f64> {
        let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| self.joints[i].angle(ticks[i]));
        self.tool_point_and_approach(&q).0
    }

    /// The yaw axis is the base frame's z axis.
    fn yaw_axis_xy(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
}

/// A turn servo as a column.
fn turn_column(name: &str, s: &TurnServo) -> ServoColumn {
    ServoColumn {
        name: name.to_string(),
        number: s.id,
        min: u32::from(s.min),
        max: u32::from(s.max),
        max_speed_ticks_per_s: s.max_speed_ticks_per_s,
    }
}

impl ProgramArm for ChainArm {
    type Tick = u16;

    fn arm_name(&self) -> &str {
        &self.name
    }

    fn canonical_toml(&self) -> String {
        self.to_toml()
    }

    fn arm_fields(&self) -> Vec<(String, String)> {
        self.fields()
    }

    /// The five joints' servos, then the gripper's. A chain without a gripper has an
    /// empty sixth column (`gripper`, min above max): a program for it cannot be valid.
    fn servo_columns(&self) -> [ServoColumn; SERVO_COUNT] {
        std::array::from_fn(|i| match (self.joints.get(i), &self.gripper) {
            (Some(j), _) => turn_column(&j.name, &j.servo),
            (None, Some(g)) => turn_column(&g.name, &g.servo),
            (None, None) => ServoColumn {
                name: "gripper".to_string(),
                number: 0,
                min: 1,
                max: 0,
                max_speed_ticks_per_s: 0.0,
            },
        })
    }

    fn tool_point(&self, ticks: &[f64; SERVO_COUNT]) -> Vector3<f64> {
        let q: [f64; CHAIN_JOINTS] = std::array::from_fn(|i| self.joints[i].servo.angle(ticks[i]));
        self.tool_point_and_approach(&q).0
    }

    fn yaw_axis_xy(&self) -> [f64; 2] {
        self.structure().pan_point_m()
    }

    fn lowest_point_m(&self, ticks: &[f64; SERVO_COUNT]) -> Option<(f64, String)> {
        let q: [f64; CHAIN_JOINTS] = std::array::from_fn(|i| self.joints[i].servo.angle(ticks[i]));
        let (z, part) = self.lowest_point(&q, self.jaw_angle(ticks[CHAIN_JOINTS]));
        Some((z, self.part_name(part)))
    }
}
