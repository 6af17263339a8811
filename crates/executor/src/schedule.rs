//! From a program to timed bytes on the wire.
//!
//! ARCOS: the arm servers step a joint one tick per SPEED ms. For each segment and each
//! moving joint the executor picks a delay d so that the joint arrives at the keyframe's
//! time: T/Δ ms per tick is rarely whole, so the move is split in two rates, k ticks at d
//! and Δ − k at d + 1 with k·d + (Δ − k)(d + 1) = T (a second SPEED is sent when the
//! joint reaches the split). T is shortened by the time the joint's own POS takes to
//! arrive over the line, so the latency of a burst of commands does not make it late.
//! Delays stay within 1..127 ms per tick; moves slower than 127 ms per tick are sent one
//! POS per tick, each timed to land on the program's line. A one-tick step (no joint
//! moving more than one tick, as a weld path's rows) is sent 120 ms before its keyframe,
//! so that its joints land together on the keyframe's time.
//!
//! SSC: no speed control; the commanded positions ([`program::commanded_at`]) are streamed,
//! each servo's command sent only when its integer position changes, at the rate the line
//! carries and at the middle of every move (where a one-tick step switches).

use arm::SERVO_COUNT;
use program::Program;

use crate::arcos::Command;
use crate::link::transmit_time_s;
use crate::ssc;

/// Bytes of one ARCOS command with an integer argument.
const ARCOS_COMMAND_BYTES: usize = 9;
/// Servo delay for moves slower than 127 ms per tick, which go one POS per tick \[ms\].
const SLOW_STEP_MS: u8 = 10;
/// A one-tick step (no joint moving more than a tick) slower than this is sent this long
/// before its keyframe, each joint with its own delay, so that its joints land together
/// \[ms\]: more than a burst of five SPEED and POS pairs takes at 9600 baud (94 ms), less
/// than the longest delay (127 ms).
const STEP_LEAD_MS: f64 = 120.0;

/// One burst of bytes to send at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// When the first byte should leave, from the program's start \[s\].
    pub at_s: f64,
    /// The keyframe the burst moves toward (index into the program).
    pub keyframe: usize,
    /// ARCOS commands of the burst (empty for SSC).
    pub commands: Vec<Command>,
    /// SSC (servo, position) pairs of the burst (empty for ARCOS).
    pub ssc: Vec<(u8, u8)>,
    /// The bytes.
    pub bytes: Vec<u8>,
}

/// Every burst of a program, in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The bursts.
    pub steps: Vec<Step>,
    /// The line speed it was made for \[baud\].
    pub baud: u32,
    /// The program's duration \[s\].
    pub duration_s: f64,
    /// Every ARCOS move of a joint at a SPEED (empty for SSC), for [`Schedule::strain`].
    pub moves: Vec<Move>,
    /// The keyframes (SSC) whose one-tick step found no room on the line at its middle:
    /// its servos are sent with the next instant, moving two ticks at once.
    pub unsent_steps: Vec<usize>,
}

/// One joint's move toward a keyframe at a SPEED, as the schedule plans it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// The keyframe it moves toward.
    pub keyframe: usize,
    /// The servo index 0–5.
    pub joint: usize,
    /// Ticks to go.
    pub delta: u32,
    /// The time it has once its POS has arrived over the line \[ms\].
    pub available_ms: f64,
}

impl Schedule {
    /// Total bytes.
    pub fn bytes(&self) -> usize {
        self.steps.iter().map(|s| s.bytes.len()).sum()
    }

    /// Fraction of the line's capacity over the program's duration that the bytes use.
    pub fn line_utilisation(&self) -> f64 {
        if self.duration_s <= 0.0 {
            return 0.0;
        }
        transmit_time_s(self.bytes(), self.baud) / self.duration_s
    }

    /// What [`Schedule::unsent_steps`] means, for the terminal; `None` when every step is
    /// sent.
    pub fn unsent_words(&self) -> Option<String> {
        let first = self.unsent_steps.first()?;
        Some(format!(
            "warning: at {} baud {} one-tick step(s) find no room on the line at their middle (the first toward keyframe {first}): their servos go with the next burst, two ticks at once (a faster --baud sends every step)",
            self.baud,
            self.unsent_steps.len()
        ))
    }

    /// The steps that belong to keyframes from `from` on (for resuming).
    pub fn from_keyframe(&self, from: usize) -> impl Iterator<Item = &Step> {
        self.steps.iter().filter(move |s| s.keyframe > from)
    }

    /// What a run of `program` from keyframe `from` would send (`run --dry-run`): a line
    /// of totals, then per burst its time, its keyframe, what it says and its bytes in
    /// hex, each line ending in a newline.
    pub fn listing(&self, program: &Program, from: usize) -> String {
        let mut text = format!(
            "dry run: {} keyframes, {:.3} s; {} bursts, {} bytes, {:.1} % of the {}-baud line\n",
            program.keyframes.len(),
            program.duration_s(),
            self.steps.len(),
            self.bytes(),
            100.0 * self.line_utilisation(),
            self.baud
        );
        for st in self.from_keyframe(from) {
            text.push_str(&format!(
                "{:9.3} s  → keyframe {:3}  {}\n             {}\n",
                st.at_s,
                st.keyframe,
                st.describe(),
                st.hex()
            ));
        }
        text
    }
}

impl Step {
    /// What the burst says: its ARCOS commands, or `servo S → P` per SSC position,
    /// comma separated.
    pub fn describe(&self) -> String {
        let what: Vec<String> = if self.commands.is_empty() {
            self.ssc
                .iter()
                .map(|(s, p)| format!("servo {s} → {p}"))
                .collect()
        } else {
            self.commands.iter().map(ToString::to_string).collect()
        };
        what.join(", ")
    }

    /// The burst's bytes in hex, space separated (`FA FB 06`).
    pub fn hex(&self) -> String {
        self.bytes
            .iter()
            .map(|b| format!("{b:02X}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The two-rate plan of one joint's move: `k` ticks at `d` ms, the rest at `d + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rates {
    pub d: u8,
    pub k: u32,
}

/// Delays for `delta` ticks in `t_ms` milliseconds, clamped to 1..127 ms per tick.
pub(crate) fn rates(delta: u32, t_ms: f64) -> Rates {
    if delta == 0 {
        return Rates { d: 127, k: 0 };
    }
    let per = t_ms / f64::from(delta);
    if per >= 127.0 {
        return Rates { d: 127, k: delta };
    }
    if per < 1.0 {
        return Rates { d: 1, k: delta };
    }
    // k·d + (Δ − k)(d + 1) = T  ⇒  k = Δ(d + 1) − T, rounded to whole ticks.
    let d = per.floor();
    let k = (f64::from(delta) * (d + 1.0) - t_ms)
        .round()
        .clamp(0.0, f64::from(delta));
    if k == 0.0 {
        // No tick at d: every tick at d + 1.
        return Rates {
            d: (d + 1.0).min(127.0) as u8,
            k: delta,
        };
    }
    Rates {
        d: d as u8,
        k: k as u32,
    }
}

/// The ARCOS schedule of `program` at `baud`.
pub fn arcos(program: &Program, baud: u32) -> Schedule {
    let k = &program.keyframes;
    let mut steps: Vec<Step> = Vec::new();
    let mut speed_sent = [0u8; SERVO_COUNT];
    let mut moves = Vec::new();
    for i in 1..k.len() {
        let (a, b) = (&k[i - 1], &k[i]);
        let (mut t0, mut t_ms) = (a.time_s, (b.time_s - a.time_s) * 1000.0);
        if program::is_step(&a.ticks, &b.ticks) && t_ms > STEP_LEAD_MS {
            // A one-tick step: its joints are sent STEP_LEAD_MS before the keyframe, each
            // with the delay that lands it on the keyframe's time, all together.
            t0 = b.time_s - STEP_LEAD_MS / 1000.0;
            t_ms = STEP_LEAD_MS;
        }
        let mut burst = Vec::new();
        let mut later: Vec<(f64, Vec<Command>)> = Vec::new();
        for (j, sent) in speed_sent.iter_mut().enumerate() {
            let (from, to) = (a.ticks[j], b.ticks[j]);
            if from == to {
                continue;
            }
            let joint = j as u8 + 1;
            let delta = u32::from(from.abs_diff(to));
            // The joint starts when its POS has arrived: after the commands before it and
            // its own SPEED, if that changes (decided with the SPEED counted, then checked).
            let latency = |own: usize| {
                transmit_time_s((burst.len() + own) * ARCOS_COMMAND_BYTES, baud) * 1000.0
            };
            let with_speed = rates(delta, (t_ms - latency(2)).max(1.0));
            // Without its SPEED the joint starts a command earlier, so it has more time, and
            // that time may ask for another delay: then the SPEED is sent after all, even
            // when it repeats the delay the joint has, so that the joint starts when counted.
            let without = rates(delta, (t_ms - latency(1)).max(1.0));
            let repeat_speed = with_speed.d == *sent && without.d != *sent;
            let latency_ms = if with_speed.d == *sent && !repeat_speed {
                latency(1)
            } else {
                latency(2)
            };
            let available_ms = (t_ms - latency_ms).max(1.0);
            if available_ms / f64::from(delta) > 127.0 {
                // Slower than the servers can step: one POS per tick, each sent so that
                // the tick lands on the program's line (the servers step SLOW_STEP_MS
                // after a POS arrives).
                if *sent != SLOW_STEP_MS {
                    burst.push(Command::ArmSpeed {
                        joint,
                        ms_per_tick: SLOW_STEP_MS,
                    });
                    *sent = SLOW_STEP_MS;
                }
                let per_ms = t_ms / f64::from(delta);
                let up = to > from;
                for n in 1..=delta {
                    let tick = if up {
                        u32::from(from) + n
                    } else {
                        u32::from(from) - n
                    };
                    let due_ms = f64::from(n) * per_ms
                        - f64::from(SLOW_STEP_MS)
                        - transmit_time_s(ARCOS_COMMAND_BYTES, baud) * 1000.0;
                    let c = Command::ArmPos {
                        joint,
                        position: tick as u8,
                    };
                    if due_ms <= latency_ms {
                        burst.push(c);
                    } else {
                        later.push((t0 + due_ms / 1000.0, vec![c]));
                    }
                }
                continue;
            }
            moves.push(Move {
                keyframe: i,
                joint: j,
                delta,
                available_ms: t_ms - latency_ms,
            });
            let r = rates(delta, available_ms);
            let split = r.k > 0 && r.k < delta && r.d < 127;
            if *sent != r.d || repeat_speed {
                burst.push(Command::ArmSpeed {
                    joint,
                    ms_per_tick: r.d,
                });
                *sent = r.d;
            }
            burst.push(Command::ArmPos {
                joint,
                position: to,
            });
            if split {
                // After k ticks, slow the joint by a millisecond a tick (sent early by its
                // own line time). A late SPEED costs only a fraction of a millisecond per
                // tick it is late, never a pause.
                let reach_ms = latency_ms + f64::from(r.k) * f64::from(r.d);
                let send_ms = reach_ms - transmit_time_s(ARCOS_COMMAND_BYTES, baud) * 1000.0;
                later.push((
                    t0 + send_ms.max(latency_ms) / 1000.0,
                    vec![Command::ArmSpeed {
                        joint,
                        ms_per_tick: r.d + 1,
                    }],
                ));
                *sent = r.d + 1;
            }
        }
        if !burst.is_empty() {
            steps.push(arcos_step(t0, i, burst));
        }
        for (at, commands) in later {
            steps.push(arcos_step(at, i, commands));
        }
    }
    steps.sort_by(|x, y| x.at_s.total_cmp(&y.at_s));
    // One-tick POS of several slow joints due together go as one burst centred on their
    // time, so that none is more than half the burst early or late.
    let cmd_s = transmit_time_s(ARCOS_COMMAND_BYTES, baud);
    let mut merged: Vec<Step> = Vec::with_capacity(steps.len());
    for st in steps {
        let single_pos =
            |x: &Step| x.commands.len() == 1 && matches!(x.commands[0], Command::ArmPos { .. });
        match merged.last_mut() {
            Some(last)
                if single_pos(&st)
                    && last
                        .commands
                        .iter()
                        .all(|c| matches!(c, Command::ArmPos { .. }))
                    && last.keyframe == st.keyframe
                    && (st.at_s - last.at_s).abs() < 0.002 + cmd_s * last.commands.len() as f64 =>
            {
                let n = last.commands.len() as f64;
                // Undo the previous centring, add the command, centre again.
                let due = last.at_s + (n - 1.0) / 2.0 * cmd_s;
                last.commands.extend(st.commands);
                last.bytes.extend(st.bytes);
                last.at_s = due - n / 2.0 * cmd_s;
            }
            _ => merged.push(st),
        }
    }
    let mut steps = merged;
    // The line carries one byte at a time: a segment's burst must leave at its time, so a
    // mid-segment SPEED that would still be on the line then goes earlier instead (a
    // SPEED a few ms early costs a fraction of a ms; a burst a command late costs 9 ms).
    // Only mid-segment SPEED changes move; bursts and one-tick POS keep their times.
    let pinned = |st: &Step| {
        st.commands
            .iter()
            .any(|c| matches!(c, Command::ArmPos { .. }))
    };
    let mut next_start = f64::INFINITY;
    for st in steps.iter_mut().rev() {
        let busy = transmit_time_s(st.bytes.len(), baud);
        if !pinned(st) && st.at_s + busy > next_start {
            st.at_s = next_start - busy;
        }
        next_start = st.at_s;
    }
    steps.sort_by(|x, y| x.at_s.total_cmp(&y.at_s));
    Schedule {
        steps,
        baud,
        duration_s: program.duration_s(),
        moves,
        unsent_steps: Vec::new(),
    }
}

fn arcos_step(at_s: f64, keyframe: usize, commands: Vec<Command>) -> Step {
    let bytes = commands.iter().flat_map(Command::encode).collect();
    Step {
        at_s,
        keyframe,
        commands,
        ssc: Vec::new(),
        bytes,
    }
}

/// The instants an SSC schedule sends at: (time, the move, the fraction of it), each with
/// the line time of its burst.
#[derive(Default)]
struct Instants(std::collections::BTreeMap<u64, ((f64, usize, f64), f64)>);

impl Instants {
    /// Keeps `sample` if the line is free for it (the burst before it done, and its own,
    /// `busy` long, done before the next); whether it was kept.
    fn offer(&mut self, sample: (f64, usize, f64), busy: f64) -> bool {
        let t = sample.0;
        let key = t.max(0.0).to_bits();
        let before = self
            .0
            .range(..key)
            .next_back()
            .is_none_or(|(_, (p, b))| p.0 + b <= t);
        let after = self
            .0
            .range(key..)
            .next()
            .is_none_or(|(_, (n, _))| t + busy <= n.0 && n.0 != t);
        if before && after {
            self.0.insert(key, (sample, busy));
        }
        before && after
    }

    fn into_samples(self) -> Vec<(f64, usize, f64)> {
        self.0.into_values().map(|(s, _)| s).collect()
    }
}

/// The SSC schedule of `program` at `baud`: the commanded positions
/// ([`program::commanded_at`]: linear, a half tick rounding toward the target) sampled
/// at the middle of every move (where the servos of a one-tick step switch together),
/// at every keyframe, and every `1/rate_hz` s between them (at most what the line carries
/// with all six servos moving), each instant kept only where the line is free for its
/// burst (the middles first, then the keyframes, then the rest); each servo sent only
/// when its position changes, the servos of one instant in one burst.
pub fn ssc(program: &Program, baud: u32, rate_hz: f64) -> Schedule {
    let k = &program.keyframes;
    let full_update_s = transmit_time_s(3 * SERVO_COUNT, baud);
    let dt = (1.0 / rate_hz.max(1e-3)).max(full_update_s);
    let end = program.duration_s();
    // Each instant with the move it falls in and the fraction of that move (exactly ½ at
    // a middle, where a float from the times could fall a hair short).
    let at = |t: f64| -> (f64, usize, f64) {
        let i = k.partition_point(|f| f.time_s <= t);
        let s = if i == 0 || i >= k.len() {
            0.0
        } else {
            (t - k[i - 1].time_s) / (k[i].time_s - k[i - 1].time_s)
        };
        (t, i, s)
    };
    // The instants sent, chosen in three rounds, each instant leaving the line time of
    // its burst before the next: the middle of every move (its burst the servos it
    // changes), then every keyframe (where a move ends), then the samples every dt.
    let burst_s = |servos: usize| transmit_time_s(3 * servos, baud);
    let changed = |i: usize| {
        (0..SERVO_COUNT)
            .filter(|&j| k[i - 1].ticks[j] != k[i].ticks[j])
            .count()
    };
    let mut chosen = Instants::default();
    let mut unsent_steps = Vec::new();
    for i in 1..k.len() {
        let t = 0.5 * (k[i - 1].time_s + k[i].time_s);
        let sent = chosen.offer((t, i, 0.5), burst_s(changed(i)));
        if !sent && changed(i) > 0 && program::is_step(&k[i - 1].ticks, &k[i].ticks) {
            unsent_steps.push(i);
        }
    }
    // A keyframe's instant ends the move into it (its burst belongs to that keyframe);
    // the first keyframe's starts the first move.
    for (i, f) in k.iter().enumerate() {
        let sample = if i == 0 {
            at(f.time_s)
        } else {
            (f.time_s, i, 1.0)
        };
        chosen.offer(sample, full_update_s);
    }
    let mut n = 0u64;
    loop {
        let t = (n as f64 * dt).min(end);
        chosen.offer(at(t), full_update_s);
        if t >= end {
            break;
        }
        n += 1;
    }
    let times = chosen.into_samples();
    let mut steps = Vec::new();
    let mut last: [Option<u8>; SERVO_COUNT] = [None; SERVO_COUNT];
    for (t, i, s) in times {
        let ticks = match k.len() {
            0 => break,
            _ if i == 0 => k[0].ticks,
            len if i >= len => k[len - 1].ticks,
            _ => program::commanded_at(&k[i - 1].ticks, &k[i].ticks, s),
        };
        let keyframe = i.min(k.len().saturating_sub(1));
        let mut pairs = Vec::new();
        for (j, &v) in ticks.iter().enumerate() {
            let p = v.min(254);
            if last[j] != Some(p) {
                pairs.push((j as u8, p));
                last[j] = Some(p);
            }
        }
        if !pairs.is_empty() {
            let bytes = pairs
                .iter()
                .flat_map(|&(s, p)| ssc::position(s, p))
                .collect();
            steps.push(Step {
                at_s: t,
                keyframe,
                commands: Vec::new(),
                ssc: pairs,
                bytes,
            });
        }
    }
    Schedule {
        steps,
        baud,
        duration_s: end,
        moves: Vec::new(),
        unsent_steps,
    }
}

/// How far a schedule strains the line and the servos.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strain {
    /// The latest any burst with a POS leaves after its time because the line is still
    /// busy with the bursts before it \[s\].
    pub line_late_s: f64,
    /// Where it is: the keyframe the burst moves toward, and its time \[s\].
    pub line_late_at: Option<(usize, f64)>,
    /// The latest a joint reaches a keyframe because its servo cannot make the move in
    /// the time the line leaves it (ticks to go at the servo's maximum speed, less the
    /// time after its POS arrives) \[s\]; the schedule asks the arm servers for the
    /// quicker speed, and the servo lags behind.
    pub servo_late_s: f64,
    /// Where it is: (keyframe, servo index, ticks to go, ms the line leaves).
    pub servo_late_at: Option<(usize, usize, u32, f64)>,
    /// The fraction of the line's capacity used over the program.
    pub utilisation: f64,
}

/// A burst with a POS may leave this late because the line is still busy \[s\]: the
/// keyframe timing target of the schedule.
pub const LINE_LATE_LIMIT_S: f64 = 0.020;

/// A joint may reach its keyframe this late because its servo cannot make the move in
/// the time the line leaves it \[s\]: the line time of a full six-joint burst (a SPEED and a
/// POS each, 108 bytes) at the default 9600 baud, which a program moving every joint at
/// its servo's maximum meets on the default line.
pub fn servo_late_limit_s() -> f64 {
    transmit_time_s(
        2 * SERVO_COUNT * ARCOS_COMMAND_BYTES,
        crate::link::DEFAULT_BAUD,
    )
}

impl Strain {
    /// Whether the schedule keeps the line on time and every joint within its servo.
    pub fn fits(&self) -> bool {
        // (A nanosecond of slack: the default line's full burst is the limit itself.)
        self.line_late_s <= LINE_LATE_LIMIT_S && self.servo_late_s <= servo_late_limit_s() + 1e-9
    }
}

impl std::fmt::Display for Strain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the line {:.0} % used", 100.0 * self.utilisation)?;
        if let Some((k, t)) = self.line_late_at
            && self.line_late_s > LINE_LATE_LIMIT_S
        {
            write!(
                f,
                ", the burst toward keyframe {k} (due at {t:.3} s) leaving {:.0} ms late (at most {:.0} ms)",
                self.line_late_s * 1e3,
                LINE_LATE_LIMIT_S * 1e3
            )?;
        }
        if let Some((k, j, delta, ms)) = self.servo_late_at
            && self.servo_late_s > servo_late_limit_s() + 1e-9
        {
            write!(
                f,
                ", {} reaching keyframe {k} {:.0} ms late: {delta} ticks in the {:.0} ms the line leaves are beyond its servo (at most {:.0} ms late)",
                arm::Servo::ALL[j].name(),
                self.servo_late_s * 1e3,
                ms.max(0.0),
                servo_late_limit_s() * 1e3
            )?;
        }
        Ok(())
    }
}

impl Schedule {
    /// How far this schedule strains the line (each burst sent when the line is free,
    /// in order) and `arm`'s servos (each move against its servo's maximum speed).
    pub fn strain(&self, arm: &arm::Arm) -> Strain {
        let mut free_at = f64::NEG_INFINITY;
        let (mut line_late_s, mut line_late_at) = (0.0f64, None);
        for st in &self.steps {
            let start = st.at_s.max(free_at);
            // A late POS delays its joint; a late mid-segment SPEED costs a fraction of a
            // ms per tick it is late (it only takes the line from the POS after it).
            let moves = st
                .commands
                .iter()
                .any(|c| matches!(c, Command::ArmPos { .. }));
            if moves && start - st.at_s > line_late_s {
                line_late_s = start - st.at_s;
                line_late_at = Some((st.keyframe, st.at_s));
            }
            free_at = start + transmit_time_s(st.bytes.len(), self.baud);
        }
        let servos = arm.servos();
        let (mut servo_late_s, mut servo_late_at) = (0.0f64, None);
        for m in &self.moves {
            let need_s = f64::from(m.delta) / servos[m.joint].max_speed_ticks_per_s;
            let late = need_s - m.available_ms / 1000.0;
            if late > servo_late_s {
                servo_late_s = late;
                servo_late_at = Some((m.keyframe, m.joint, m.delta, m.available_ms));
            }
        }
        Strain {
            line_late_s,
            line_late_at,
            servo_late_s,
            servo_late_at,
            utilisation: self.line_utilisation(),
        }
    }
}

/// `program` with every keyframe time multiplied by `factor` (the same moves, slower).
pub fn slowed(program: &Program, factor: f64) -> Program {
    let mut p = program.clone();
    for k in &mut p.keyframes {
        k.time_s *= factor;
    }
    p
}

/// The slowest a program is run to fit a slow line: ten times its own duration.
pub const MAX_SLOWING: f64 = 10.0;

/// An ARCOS schedule that fits the line and the servos, and how much the program was
/// slowed for it.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The factor the keyframe times were multiplied by (1 when the program fits as
    /// written).
    pub factor: f64,
    /// The program as it runs (`program` itself when the factor is 1).
    pub program: Program,
    /// Its schedule.
    pub schedule: Schedule,
    /// The strain of the program as written, at this baud.
    pub as_written: Strain,
}

impl Fitted {
    /// What the slowing means, for the terminal; `None` when the program runs as written.
    pub fn describe(&self, baud: u32) -> Option<String> {
        (self.factor > 1.0).then(|| {
            format!(
                "at {baud} baud the program runs {:.2}× slower than written, {:.3} s instead of {:.3} s: as written, {} (a faster --baud runs it as written)",
                self.factor,
                self.program.duration_s(),
                self.program.duration_s() / self.factor,
                self.as_written
            )
        })
    }
}

/// The line speeds the robot's HOSTBAUD offers \[baud\], slowest first.
pub const STANDARD_BAUDS: [u32; 7] = [1200, 2400, 4800, 9600, 19_200, 38_400, 115_200];

/// Why a program cannot run over ARCOS at a baud.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "at {baud} baud the program cannot run within the servos' speeds and the line's capacity: as written, {as_written}; slowed {slowest:.0}× (the most allowed), {at_slowest}{}",
    faster_words(*faster)
)]
pub struct TooSlowALine {
    /// The line speed \[baud\].
    pub baud: u32,
    /// The strain as written.
    pub as_written: Strain,
    /// The most the program is slowed.
    pub slowest: f64,
    /// The strain slowed that much.
    pub at_slowest: Strain,
    /// The slowest of [`STANDARD_BAUDS`] above `baud` that runs the program, and the
    /// factor it slows it by (1: as written).
    pub faster: Option<(u32, f64)>,
}

fn faster_words(faster: Option<(u32, f64)>) -> String {
    match faster {
        Some((baud, f)) if f > 1.0 => {
            format!("; --baud {baud} runs it {f:.2}× slower than written")
        }
        Some((baud, _)) => format!("; --baud {baud} runs it as written"),
        None => String::new(),
    }
}

/// The ARCOS schedule of `program` at `baud`, slowed as little as it must be to keep
/// every burst on time on the line and every joint within its servo's speed: the
/// program as written when it fits, else the first of the factors 1.05, 1.05², … up to
/// [`MAX_SLOWING`] that fits (slowing is not always monotone: slower moves under 127 ms per
/// tick go one POS per tick, which loads the line).
///
/// # Errors
/// No factor up to [`MAX_SLOWING`] fits: the strain as written and at the slowest.
pub fn arcos_fitted(
    program: &Program,
    arm: &arm::Arm,
    baud: u32,
) -> Result<Fitted, Box<TooSlowALine>> {
    fit_at(program, arm, baud).map_err(|failed| {
        let (as_written, slowest, at_slowest) = *failed;
        let faster = STANDARD_BAUDS
            .iter()
            .filter(|&&b| b > baud)
            .find_map(|&b| fit_at(program, arm, b).ok().map(|f| (b, f.factor)));
        Box::new(TooSlowALine {
            baud,
            as_written,
            slowest,
            at_slowest,
            faster,
        })
    })
}

/// [`arcos_fitted`] at one baud; on failure the strain as written, the slowest factor
/// tried and the strain there.
#[allow(clippy::type_complexity)] // a private result, read once by its one caller
fn fit_at(
    program: &Program,
    arm: &arm::Arm,
    baud: u32,
) -> Result<Fitted, Box<(Strain, f64, Strain)>> {
    let schedule = arcos(program, baud);
    let as_written = schedule.strain(arm);
    if as_written.fits() {
        return Ok(Fitted {
            factor: 1.0,
            program: program.clone(),
            schedule,
            as_written,
        });
    }
    let mut factor = 1.0f64;
    let mut last = as_written;
    while factor * 1.05 <= MAX_SLOWING + 1e-9 {
        factor *= 1.05;
        let p = slowed(program, factor);
        let schedule = arcos(&p, baud);
        last = schedule.strain(arm);
        if last.fits() {
            return Ok(Fitted {
                factor,
                program: p,
                schedule,
                as_written,
            });
        }
    }
    Err(Box::new((as_written, factor, last)))
}
