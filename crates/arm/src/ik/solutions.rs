//! The result types of inverse kinematics: branches, their validity, and the status.

use std::fmt;

use crate::joint::{JOINT_COUNT, Joint, JointAngles};

/// Which way the base faces the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Yaw {
    /// The arm's heading points toward the target (q1 = azimuth).
    Front,
    /// The arm's heading points away and it reaches back over (q1 = azimuth + π).
    Back,
}

/// Which side of the shoulder–wrist line the elbow lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// Elbow above the line from the shoulder to the wrist pitch joint.
    Up,
    /// Elbow below it.
    Down,
}

/// The two wrist solutions of the 5-D problem: (q4, q5) and (q4 + π, −q5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Wrist {
    /// |q4| ≤ 90° (always, for the pitch problem, where q4 = 0).
    Normal,
    /// |q4| > 90°: the wrist rolled over.
    Flipped,
}

/// One solution branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Branch {
    /// Yaw front/back.
    pub yaw: Yaw,
    /// Elbow up/down.
    pub elbow: Elbow,
    /// Wrist normal/flipped.
    pub wrist: Wrist,
}

impl fmt::Display for Branch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let yaw = match self.yaw {
            Yaw::Front => "front",
            Yaw::Back => "back",
        };
        let elbow = match self.elbow {
            Elbow::Up => "elbow-up",
            Elbow::Down => "elbow-down",
        };
        let wrist = match self.wrist {
            Wrist::Normal => "",
            Wrist::Flipped => "/wrist-flipped",
        };
        write!(f, "{yaw}/{elbow}{wrist}")
    }
}

/// How far one joint angle lies outside its limits.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LimitViolation {
    /// The joint.
    pub joint: Joint,
    /// Distance outside the nearer limit \[rad\], > 0.
    pub by_rad: f64,
}

/// One closed-form solution.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct IkSolution {
    /// Which branch this is.
    pub branch: Branch,
    /// Model angles \[rad\]; each wrapped by 2π into its joint's limits where possible.
    pub q: JointAngles,
    /// The worst joint-limit violation, `None` when the solution is valid.
    pub violation: Option<LimitViolation>,
    /// The approach axis lies along the forearm: q4 is arbitrary (set to its value
    /// closest to 0 inside its limits).
    pub wrist_singular: bool,
    /// The wrist pitch joint (approach problem) or tool point (pitch problem) lies on
    /// the yaw axis: q1 is arbitrary (set to 0 or π).
    pub yaw_singular: bool,
}

impl IkSolution {
    /// Whether every joint lies inside its limits.
    pub fn is_valid(&self) -> bool {
        self.violation.is_none()
    }
}

/// Whether the wrist point can be reached by the two-link chain at all.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Reach {
    /// At least one yaw branch reaches it.
    Reachable,
    /// Farther than the stretched arm by `beyond_m` \[m\] (best over the yaw branches).
    TooFar {
        /// Distance beyond the reach \[m\].
        beyond_m: f64,
    },
    /// Nearer to the shoulder than the folded arm allows, by `inside_m` \[m\].
    TooNear {
        /// Distance inside the minimum reach \[m\].
        inside_m: f64,
    },
}

/// The outcome of an IK call, as a status with numbers (never an error string).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum IkStatus {
    /// At least one branch lies inside all joint limits.
    Solved,
    /// Geometry solutions exist, but every one breaks a joint limit; this one breaks it
    /// least.
    LimitBlocked {
        /// The branch that breaks its limits least.
        branch: Branch,
        /// Its worst violation (the least over all branches).
        least: LimitViolation,
    },
    /// No branch exists: the target is outside the arm's reach.
    OutOfReach {
        /// By how much.
        reach: Reach,
    },
}

impl fmt::Display for IkStatus {
    /// One sentence: `solved`, or why there is no valid solution, with the numbers.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkStatus::Solved => write!(f, "solved"),
            IkStatus::OutOfReach {
                reach: Reach::TooFar { beyond_m },
            } => write!(
                f,
                "out of reach: the wrist pitch joint would be {beyond_m:.4} m beyond the \
                 stretched arm"
            ),
            IkStatus::OutOfReach {
                reach: Reach::TooNear { inside_m },
            } => write!(
                f,
                "out of reach: the wrist pitch joint would be {inside_m:.4} m too close to the \
                 shoulder"
            ),
            IkStatus::OutOfReach {
                reach: Reach::Reachable,
            } => write!(f, "out of reach"),
            IkStatus::LimitBlocked { branch, least } => write!(
                f,
                "blocked by joint limits: every branch breaks one; the least is {branch}, \
                 {} by {:.3} deg",
                least.joint,
                least.by_rad.to_degrees()
            ),
        }
    }
}

/// All solution branches of one IK call (at most eight, no allocation).
#[derive(Debug, Clone, Copy)]
pub struct IkSolutions {
    items: [IkSolution; 8],
    len: usize,
    reach: Reach,
}

impl Default for IkSolutions {
    fn default() -> IkSolutions {
        IkSolutions::new()
    }
}

impl IkSolutions {
    /// An empty set, to be filled by [`Arm::ik_pitch_into`](crate::Arm::ik_pitch_into)
    /// or [`Arm::ik_approach_into`](crate::Arm::ik_approach_into) (reusable across calls).
    pub fn new() -> IkSolutions {
        const EMPTY: IkSolution = IkSolution {
            branch: Branch {
                yaw: Yaw::Front,
                elbow: Elbow::Up,
                wrist: Wrist::Normal,
            },
            q: [0.0; JOINT_COUNT],
            violation: None,
            wrist_singular: false,
            yaw_singular: false,
        };
        IkSolutions {
            items: [EMPTY; 8],
            len: 0,
            reach: Reach::Reachable,
        }
    }

    /// Forgets every branch (keeps the storage).
    pub fn clear(&mut self) {
        self.len = 0;
        self.reach = Reach::Reachable;
    }

    pub(crate) fn push(&mut self, s: IkSolution) {
        if let Some(slot) = self.items.get_mut(self.len) {
            *slot = s;
            self.len += 1;
        }
    }

    pub(crate) fn set_reach(&mut self, reach: Reach) {
        self.reach = reach;
    }

    /// Every branch, valid or not.
    pub fn iter(&self) -> impl Iterator<Item = &IkSolution> {
        self.items[..self.len].iter()
    }

    /// Number of branches found.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no branch exists.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The branches inside all joint limits.
    pub fn valid(&self) -> impl Iterator<Item = &IkSolution> {
        self.iter().filter(|s| s.is_valid())
    }

    /// The valid solution nearest to `q_ref` (sum of squared angle differences).
    pub fn nearest_valid(&self, q_ref: &JointAngles) -> Option<&IkSolution> {
        let dist = |s: &&IkSolution| -> f64 {
            (0..JOINT_COUNT).map(|i| (s.q[i] - q_ref[i]).powi(2)).sum()
        };
        self.valid().min_by(|a, b| dist(a).total_cmp(&dist(b)))
    }

    /// The reach of the wrist point, when no branch exists.
    pub fn reach(&self) -> Reach {
        self.reach
    }

    /// The overall status, with numbers.
    pub fn status(&self) -> IkStatus {
        if self.is_empty() {
            return IkStatus::OutOfReach { reach: self.reach };
        }
        if self.valid().next().is_some() {
            return IkStatus::Solved;
        }
        let least = self
            .iter()
            .filter_map(|s| s.violation.map(|v| (s.branch, v)))
            .min_by(|a, b| a.1.by_rad.total_cmp(&b.1.by_rad));
        match least {
            Some((branch, least)) => IkStatus::LimitBlocked { branch, least },
            None => IkStatus::Solved,
        }
    }
}
