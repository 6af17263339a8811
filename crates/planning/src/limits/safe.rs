//! Safe limits from a scene: the box of servo limits, inside the current ones, with the
//! greatest reachable volume found by cutting, such that no configuration in it puts a
//! solid of the arm (or a carried block) into a scene box, proved by branch and bound
//! ([`collision::box_violation`]), and every kept program's keyframes stay inside it.
//!
//! The search: while the proof finds a configuration in the box that strikes a scene box
//! (or a part of the box it cannot clear within its budget, which counts the same: never a
//! false "safe"), one bound moves just past it. Of the bounds that can (not past a kept
//! keyframe, nor making an invalid description), the one whose curve
//! ([`super::curves`]) keeps the most volume moves. The mounting plane is left out: the
//! planners check it.

use arm::{Arm, JOINT_COUNT, Joint, SERVO_COUNT, Ticks};
use collision::{Block, Environment, World, box_violation};
use nalgebra::Isometry3;

use super::change::{Bound, LimitChange, with_limits};
use super::curves::curves;
use super::reach::LimitMap;
use crate::workspace::{MapError, MapSpec};

/// The most configurations one proof measures before it counts what is left as a strike.
pub const PROOF_BUDGET: usize = 2_000_000;
/// How far past a striking configuration a cut moves a bound, where the kept keyframes
/// allow \[ticks\]: a box whose face touches a strike cannot be proved clear.
pub const CUT_GAP_TICKS: u8 = 2;
/// The most cuts a search makes.
const MAX_CUTS: usize = 2000;

/// A program whose keyframes must stay inside the limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Keep {
    /// Its name in messages (the file it came from).
    pub name: String,
    /// Its keyframes: label (or `keyframe N`) and ticks of servos 1–6.
    pub keyframes: Vec<(String, Ticks)>,
}

/// What the search keeps clear, and how hard it tries.
#[derive(Debug, Clone, PartialEq)]
pub struct SafeSpec {
    /// The scene's boxes (its mounting plane is ignored).
    pub scene: Environment,
    /// The edge of a block the gripper may carry, centred on the tool point \[m\].
    pub carried_m: Option<f64>,
    /// How far the solids keep from every scene box \[m\] (0: no contact).
    pub margin_m: f64,
    /// The proof's budget in configurations.
    pub budget: usize,
    /// What the cuts keep the most of.
    pub objective: Objective,
}

/// What the search keeps the most of when it chooses a cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objective {
    /// The reachable volume (ties: the mean index).
    #[default]
    Volume,
    /// The volume weighted by the reachability index (volume × mean index): a cut that
    /// keeps volume but loses the approach directions (a wrist pinned) costs what it loses.
    Weighted,
}

/// What holds a bound where it is.
#[derive(Debug, Clone, PartialEq)]
pub enum Binding {
    /// Moved by the search: past a configuration that puts `body` into `scene_box`.
    Scene {
        /// The scene box.
        scene_box: String,
        /// The solid (or the carried block).
        body: String,
        /// Whether the strike was found at a configuration (otherwise the proof could not
        /// clear that part of the box within its budget).
        proven: bool,
    },
    /// Not moved, though the search wanted to move it past a strike: a kept keyframe lies
    /// beyond that strike.
    Keep {
        /// The kept program.
        keep: String,
        /// Its keyframe.
        keyframe: String,
        /// The keyframe's tick on the bound's servo.
        tick: u8,
        /// The strike's position on that servo \[fractional ticks\].
        strike: f64,
    },
    /// Not moved: the description's own limit.
    Unchanged,
}

/// One bound of the safe limits.
#[derive(Debug, Clone, PartialEq)]
pub struct SafeBound {
    /// The joint.
    pub joint: Joint,
    /// The servo's bound.
    pub bound: Bound,
    /// The tick before.
    pub from: u8,
    /// The safe tick.
    pub tick: u8,
    /// Why it is there.
    pub binding: Binding,
}

/// The safe limits and their proof.
#[derive(Debug, Clone)]
pub struct SafeLimits {
    /// The description with the safe limits.
    pub arm: Arm,
    /// The ten bounds, in joint order, min first.
    pub bounds: Vec<SafeBound>,
    /// The reach under the current limits.
    pub before: LimitMap,
    /// The reach under the safe limits.
    pub after: LimitMap,
    /// The scene's box names, for the record.
    pub scene: Vec<String>,
    /// Their axis-aligned extents `(min, max)` in the base frame \[m\].
    pub scene_boxes: Vec<([f64; 3], [f64; 3])>,
    /// The kept programs' names.
    pub kept: Vec<String>,
    /// The edge of the carried block the proof covered \[m\].
    pub carried_m: Option<f64>,
    /// The cuts made.
    pub cuts: usize,
    /// Configurations the proofs measured.
    pub measured: usize,
}

/// Why there are no safe limits.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SafeError {
    /// A kept keyframe itself puts a solid into a scene box.
    #[error("{keep}: keyframe {keyframe} puts {body} into scene box `{scene_box}`")]
    Conflict {
        /// The kept program.
        keep: String,
        /// Its keyframe.
        keyframe: String,
        /// The solid.
        body: String,
        /// The scene box.
        scene_box: String,
    },
    /// The kept keyframes span ticks that hold a striking configuration: no box of limits
    /// holds them and excludes it.
    #[error(
        "the kept keyframes span servo positions {ticks:?}, where {body} {how} scene box `{scene_box}`: no limits can hold the keyframes and keep clear of it ({extremes})"
    )]
    Span {
        /// The configuration \[fractional ticks of servos 1–6\].
        ticks: Vec<f64>,
        /// The solid.
        body: String,
        /// "strikes" or "may strike" (not proven within the budget).
        how: &'static str,
        /// The scene box.
        scene_box: String,
        /// The keyframes that set the span, in words.
        extremes: String,
    },
    /// A kept keyframe lies outside the current limits.
    #[error("{keep}: keyframe {keyframe} is outside the current limits ({joint} tick {tick})")]
    Outside {
        /// The kept program.
        keep: String,
        /// Its keyframe.
        keyframe: String,
        /// The joint.
        joint: &'static str,
        /// Its tick.
        tick: u8,
    },
    /// No bound can move past a striking configuration.
    #[error(
        "no limit can move past the servo positions {ticks:?}, where {body} {how} scene box `{scene_box}`"
    )]
    Stuck {
        /// The configuration \[fractional ticks of servos 1–6\].
        ticks: Vec<f64>,
        /// The solid.
        body: String,
        /// "strikes" or "may strike".
        how: &'static str,
        /// The scene box.
        scene_box: String,
    },
    /// The grid cannot be computed.
    #[error(transparent)]
    Map(#[from] MapError),
}

/// An objective's name in progress messages.
fn name(o: Objective) -> &'static str {
    match o {
        Objective::Volume => "volume",
        Objective::Weighted => "weighted",
    }
}

/// The other objective.
fn other(o: Objective) -> Objective {
    match o {
        Objective::Volume => Objective::Weighted,
        Objective::Weighted => Objective::Volume,
    }
}

/// The world the proof checks: the scene's boxes, no plane, the carried block.
fn world<'a>(scene: &'a Environment, blocks: &'a [Block], spec: &SafeSpec) -> World<'a> {
    let mut w = World::new(scene, blocks).with_margin(spec.margin_m);
    if !blocks.is_empty() {
        w.held = Some((0, Isometry3::identity()));
        w.gripping = Some(0);
    }
    w
}

/// The box of servo positions of `arm`'s limits (the gripper over its range).
fn limits_box(arm: &Arm) -> ([f64; SERVO_COUNT], [f64; SERVO_COUNT]) {
    let mut lo = [0.0; SERVO_COUNT];
    let mut hi = [0.0; SERVO_COUNT];
    for i in 0..JOINT_COUNT {
        lo[i] = f64::from(arm.joints[i].servo.min);
        hi[i] = f64::from(arm.joints[i].servo.max);
    }
    lo[JOINT_COUNT] = f64::from(arm.gripper.servo.min);
    hi[JOINT_COUNT] = f64::from(arm.gripper.servo.max);
    (lo, hi)
}

/// A kept keyframe: its program and its label.
#[derive(Debug, Clone, PartialEq)]
struct KeptAt {
    keep: String,
    keyframe: String,
}

impl std::fmt::Display for KeptAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.keep, self.keyframe)
    }
}

/// The kept keyframes' span per joint: `(lo, hi, keyframe at lo, keyframe at hi)`.
type Span = [Option<(u8, u8, KeptAt, KeptAt)>; JOINT_COUNT];

fn span(keeps: &[Keep]) -> Span {
    let mut out: Span = Default::default();
    for k in keeps {
        for (label, t) in &k.keyframes {
            let at = KeptAt {
                keep: k.name.clone(),
                keyframe: label.clone(),
            };
            for (j, slot) in out.iter_mut().enumerate() {
                let v = t[j];
                match slot {
                    None => *slot = Some((v, v, at.clone(), at.clone())),
                    Some((lo, hi, a, b)) => {
                        if v < *lo {
                            *lo = v;
                            *a = at.clone();
                        }
                        if v > *hi {
                            *hi = v;
                            *b = at.clone();
                        }
                    }
                }
            }
        }
    }
    out
}

/// Finds the safe limits of `arm` among `safe.scene` keeping `keeps`, their volume on
/// `spec`'s grid; `tick` once per cell of every curves pass, `status` with what the
/// search is doing (for a progress line).
pub fn safe_limits(
    arm: &Arm,
    spec: &MapSpec,
    safe: &SafeSpec,
    keeps: &[Keep],
    tick: &(dyn Fn() + Sync),
    status: &(dyn Fn(String) + Sync),
) -> Result<SafeLimits, SafeError> {
    spec.check()?;
    let scene = Environment {
        mounting_plane: false,
        fixed: safe.scene.fixed.clone(),
    };
    let blocks: Vec<Block> = safe
        .carried_m
        .map(|size_m| Block {
            name: "carried block".to_string(),
            size_m,
            start: nalgebra::Vector3::zeros(),
        })
        .into_iter()
        .collect();
    let world = world(&scene, &blocks, safe);
    let how = |proven: bool| if proven { "strikes" } else { "may strike" };
    let box_name = |v: &collision::Violation| match world.other(v.other) {
        collision::Other::Fixed(i) => scene.fixed[i].name.clone(),
        o => world.other_name(o),
    };
    // Every kept keyframe inside the limits, and clear itself.
    for k in keeps {
        for (label, t) in &k.keyframes {
            for j in Joint::ALL {
                let s = arm.joints[j.index()].servo;
                let v = t[j.index()];
                if v < s.min || v > s.max {
                    return Err(SafeError::Outside {
                        keep: k.name.clone(),
                        keyframe: label.clone(),
                        joint: j.servo().name(),
                        tick: v,
                    });
                }
            }
            let lo = t.map(f64::from);
            let p = box_violation(arm, &world, &lo, &lo, 1);
            if let Some(v) = p.violation {
                return Err(SafeError::Conflict {
                    keep: k.name.clone(),
                    keyframe: label.clone(),
                    body: world.body_name(v.body),
                    scene_box: box_name(&v),
                });
            }
        }
    }
    let kept = span(keeps);
    let before = LimitMap::compute(arm, spec, tick)?;
    // One greedy search under `objective`: the limits, what binds each bound, the cuts
    // and the configurations measured.
    let search = |objective: Objective| -> Result<(Arm, Vec<Binding>, usize, usize), SafeError> {
        let mut current = arm.clone();
        let mut bindings: Vec<Binding> = vec![Binding::Unchanged; 2 * JOINT_COUNT];
        let mut measured = 0;
        let mut cuts = 0;
        loop {
            status(format!("{}: proof after {cuts} cut(s)", name(objective)));
            let (lo, hi) = limits_box(&current);
            let proof = box_violation(&current, &world, &lo, &hi, safe.budget);
            measured += proof.measured;
            let Some(v) = proof.violation else { break };
            let w = v.ticks.unwrap_or(lo);
            let in_span = (0..JOINT_COUNT).all(|j| {
                kept[j]
                    .as_ref()
                    .is_some_and(|(a, b, ..)| w[j] >= f64::from(*a) && w[j] <= f64::from(*b))
            });
            if in_span {
                let extremes = kept
                    .iter()
                    .zip(Joint::ALL)
                    .filter_map(|(s, j)| {
                        s.as_ref().map(|(a, b, x, y)| {
                            format!("{} {a}..{b} from {x} to {y}", j.servo().name())
                        })
                    })
                    .collect::<Vec<_>>()
                    .join("; ");
                return Err(SafeError::Span {
                    ticks: w.to_vec(),
                    body: world.body_name(v.body),
                    how: how(proof.proven),
                    scene_box: box_name(&v),
                    extremes,
                });
            }
            // The moves that exclude `w`, each the least that does.
            let mut candidates: Vec<LimitChange> = Vec::new();
            for j in Joint::ALL {
                let i = j.index();
                let s = current.joints[i].servo;
                let span_j = kept[i].as_ref();
                // Past the configuration, with a gap where the kept span allows it.
                let gap = f64::from(CUT_GAP_TICKS);
                let (lo_kept, hi_kept) =
                    span_j.map_or((255.0, 0.0), |(a, b, ..)| (f64::from(*a), f64::from(*b)));
                let min = (w[i].floor() + 1.0 + gap)
                    .min(lo_kept.max(w[i].floor() + 1.0))
                    .clamp(0.0, 255.0) as u8;
                let max = (w[i].ceil() - 1.0 - gap)
                    .max(hi_kept.min(w[i].ceil() - 1.0))
                    .clamp(0.0, 255.0) as u8;
                for (bound, t, blocked) in [
                    (
                        Bound::Min,
                        min,
                        span_j
                            .filter(|(a, ..)| f64::from(*a) <= w[i])
                            .map(|(_, _, x, _)| x),
                    ),
                    (
                        Bound::Max,
                        max,
                        span_j
                            .filter(|(_, b, ..)| f64::from(*b) >= w[i])
                            .map(|(_, _, _, y)| y),
                    ),
                ] {
                    let k = 2 * i + usize::from(bound == Bound::Max);
                    if let Some(at) = blocked {
                        if bindings[k] == Binding::Unchanged {
                            let KeptAt { keep, keyframe } = at.clone();
                            let tick = span_j.map_or(
                                0,
                                |(a, b, ..)| {
                                    if bound == Bound::Min { *a } else { *b }
                                },
                            );
                            bindings[k] = Binding::Keep {
                                keep,
                                keyframe,
                                tick,
                                strike: w[i],
                            };
                        }
                        continue;
                    }
                    let moves = match bound {
                        Bound::Min => t > s.min,
                        Bound::Max => t < s.max,
                    };
                    let change = LimitChange {
                        joint: j,
                        bound,
                        tick: t,
                        asked_deg: None,
                    };
                    if moves && with_limits(&current, &[change]).is_ok() {
                        candidates.push(change);
                    }
                }
            }
            if candidates.is_empty() || cuts >= MAX_CUTS {
                return Err(SafeError::Stuck {
                    ticks: w.to_vec(),
                    body: world.body_name(v.body),
                    how: how(proof.proven),
                    scene_box: box_name(&v),
                });
            }
            // The one whose curve keeps the most volume.
            let all = curves(&current, spec, tick)?;
            // Ties (within a millionth): the one keeping the most of the other (mean index,
            // or volume).
            let read = |c: &LimitChange| {
                let curve = &all.curves[2 * c.joint.index() + usize::from(c.bound == Bound::Max)];
                let k = curve.ticks.binary_search(&c.tick).ok();
                k.map_or((0.0, 0.0), |k| {
                    let (v, i) = (curve.volume_m3[k], curve.mean_index[k]);
                    match objective {
                        Objective::Volume => (v, i),
                        Objective::Weighted => (v * i, v),
                    }
                })
            };
            let best = candidates.iter().map(|c| read(c).0).fold(0.0f64, f64::max);
            let keeps_most = candidates
                .iter()
                .filter(|c| read(c).0 >= best * (1.0 - 1e-6))
                .max_by(|a, b| read(a).1.total_cmp(&read(b).1))
                .copied();
            let Some(change) = keeps_most else { break };
            current = with_limits(&current, &[change]).map_err(|_| SafeError::Stuck {
                ticks: w.to_vec(),
                body: world.body_name(v.body),
                how: how(proof.proven),
                scene_box: box_name(&v),
            })?;
            bindings[2 * change.joint.index() + usize::from(change.bound == Bound::Max)] =
                Binding::Scene {
                    scene_box: box_name(&v),
                    body: world.body_name(v.body),
                    proven: proof.proven,
                };
            cuts += 1;
        }
        // The relax pass: a bound an early cut moved may come back once later cuts keep the
        // strike away. Each is loosened toward its old tick as far as the proof allows
        // (bisection: a looser bound only adds configurations), most volume per tick first.
        let all = curves(&current, spec, tick)?;
        let mut order: Vec<usize> = (0..2 * JOINT_COUNT).collect();
        order.sort_by(|&a, &b| {
            let gain = |k: usize| all.curves[k].sensitivity(1).1;
            gain(b).total_cmp(&gain(a))
        });
        for k in order {
            status(format!(
                "{}: loosening {}.{}",
                name(objective),
                Joint::ALL[k / 2].servo().name(),
                if k % 2 == 0 { "min" } else { "max" }
            ));
            let j = Joint::ALL[k / 2];
            let bound = if k % 2 == 0 { Bound::Min } else { Bound::Max };
            let tick_of = |a: &Arm| {
                let s = a.joints[j.index()].servo;
                if bound == Bound::Min { s.min } else { s.max }
            };
            let (safe_tick, old_tick) = (tick_of(&current), tick_of(arm));
            if safe_tick == old_tick {
                continue;
            }
            let mut clear = |t: i32| {
                let change = LimitChange {
                    joint: j,
                    bound,
                    tick: t.clamp(0, 255) as u8,
                    asked_deg: None,
                };
                with_limits(&current, &[change]).ok().is_some_and(|a| {
                    let (lo, hi) = limits_box(&a);
                    // A tenth of the budget: a probe that runs out only stops the loosening.
                    let p = box_violation(&a, &world, &lo, &hi, (safe.budget / 10).max(1));
                    measured += p.measured;
                    p.violation.is_none()
                })
            };
            // `good` is proved clear, `bad` is not.
            let (mut good, mut bad) = (i32::from(safe_tick), i32::from(old_tick));
            if clear(bad) {
                good = bad;
            } else {
                while (bad - good).abs() > 1 {
                    let mid = (good + bad) / 2;
                    if clear(mid) {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
            }
            if good != i32::from(safe_tick) {
                let change = LimitChange {
                    joint: j,
                    bound,
                    tick: good.clamp(0, 255) as u8,
                    asked_deg: None,
                };
                if let Ok(a) = with_limits(&current, &[change]) {
                    current = a;
                    if good == i32::from(old_tick) {
                        bindings[k] = Binding::Unchanged;
                    }
                }
            }
        }
        Ok((current, bindings, cuts, measured))
    };
    // The greedy is myopic: it runs under both objectives, and the result with the more
    // of the one asked for is kept.
    let score = |limits: &Arm| -> Result<f64, SafeError> {
        let s = LimitMap::compute(limits, spec, tick)?.summary();
        Ok(match safe.objective {
            Objective::Volume => s.volume_m3,
            Objective::Weighted => s.volume_m3 * s.mean_index,
        })
    };
    // The two searches run side by side.
    let (first, second) = rayon::join(|| search(safe.objective), || search(other(safe.objective)));
    let (first, second) = (first?, second?);
    let measured = first.3 + second.3;
    let (current, bindings, cuts, _) = if score(&second.0)? > score(&first.0)? {
        second
    } else {
        first
    };
    let after = LimitMap::compute(&current, spec, tick)?;
    let bounds = (0..2 * JOINT_COUNT)
        .map(|k| {
            let j = Joint::ALL[k / 2];
            let bound = if k % 2 == 0 { Bound::Min } else { Bound::Max };
            let pick = |a: &Arm| {
                let s = a.joints[j.index()].servo;
                if bound == Bound::Min { s.min } else { s.max }
            };
            let (from, tick) = (pick(arm), pick(&current));
            SafeBound {
                joint: j,
                bound,
                from,
                tick,
                binding: if from == tick && matches!(bindings[k], Binding::Scene { .. }) {
                    Binding::Unchanged
                } else {
                    bindings[k].clone()
                },
            }
        })
        .collect();
    Ok(SafeLimits {
        arm: current,
        bounds,
        before,
        after,
        scene: scene.fixed.iter().map(|f| f.name.clone()).collect(),
        scene_boxes: scene
            .fixed
            .iter()
            .map(|f| {
                let (lo, hi) = (
                    f.shape.support(&-nalgebra::Vector3::new(1.0, 1.0, 1.0)),
                    f.shape.support(&nalgebra::Vector3::new(1.0, 1.0, 1.0)),
                );
                ([lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z])
            })
            .collect(),
        kept: keeps.iter().map(|k| k.name.clone()).collect(),
        carried_m: safe.carried_m,
        cuts,
        measured,
    })
}

impl Binding {
    /// What holds the bound, in words (the description's comment).
    pub fn describe(&self) -> String {
        match self {
            Binding::Scene {
                scene_box,
                body,
                proven,
            } => format!(
                "past a configuration that {} {body} into scene box `{scene_box}`",
                if *proven {
                    "puts"
                } else {
                    "may put (not cleared within the proof's budget)"
                }
            ),
            Binding::Keep {
                keep,
                keyframe,
                tick,
                strike,
            } => format!(
                "not cut past a strike at tick {strike:.1}: {keep}, keyframe {keyframe}, needs tick {tick}"
            ),
            Binding::Unchanged => "unchanged: the description's own limit".to_string(),
        }
    }

    /// The binding as JSON: `{"kind": "scene"|"keep"|"unchanged", …}`.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Binding::Scene {
                scene_box,
                body,
                proven,
            } => {
                serde_json::json!({"kind": "scene", "scene_box": scene_box, "body": body, "proven": proven})
            }
            Binding::Keep {
                keep,
                keyframe,
                tick,
                strike,
            } => {
                serde_json::json!({"kind": "keep", "keep": keep, "keyframe": keyframe, "tick": tick, "strike_tick": strike})
            }
            Binding::Unchanged => serde_json::json!({"kind": "unchanged"}),
        }
    }
}

impl SafeBound {
    /// The bound as a change of the original description.
    pub fn change(&self) -> LimitChange {
        LimitChange {
            joint: self.joint,
            bound: self.bound,
            tick: self.tick,
            asked_deg: None,
        }
    }
}

impl SafeLimits {
    /// The description with the safe limits, as TOML: the arm's own text, each servo's
    /// `min` and `max` line commented with what binds it, and a header naming the scene,
    /// the kept programs and the proof.
    pub fn to_toml(&self) -> String {
        let text = self.arm.to_toml();
        let mut out = format!(
            "# Safe limits among the scene's boxes ({}), keeping {}: no configuration inside\n# them puts a solid of the arm{} into a box (proved by branch and bound over the\n# servo positions, {} configurations measured; the mounting plane is left to the planners).\n",
            self.scene.join(", "),
            if self.kept.is_empty() {
                "no program".to_string()
            } else {
                self.kept.join(", ")
            },
            self.carried_m.map_or(String::new(), |m| format!(
                " or a carried {:.0} mm block",
                m * 1e3
            )),
            self.measured
        );
        let mut section = String::new();
        for line in text.lines() {
            let trimmed = line.trim_start();
            if trimmed.starts_with('[') {
                section = trimmed.trim_matches(|c| c == '[' || c == ']').to_string();
            }
            let bound = self.bounds.iter().find(|b| {
                section == format!("servo.{}", b.joint.servo().name())
                    && trimmed.starts_with(&format!("{} = ", b.bound.name()))
            });
            match bound {
                Some(b) => out.push_str(&format!(
                    "{} = {}  # {}{}\n",
                    b.bound.name(),
                    b.tick,
                    if b.tick == b.from {
                        String::new()
                    } else {
                        format!("was {}: ", b.from)
                    },
                    b.binding.describe()
                )),
                None => {
                    out.push_str(line);
                    out.push('\n');
                }
            }
        }
        out
    }
}
