//! Checking a [`FeetechConfig`], and the servo of each column.

use std::io;

use arm::chain::{CHAIN_JOINTS, ChainArm, TurnServo};

use super::FeetechConfig;
use super::frame::BROADCAST;
use crate::feetech::registers::{BAUDS, homing_offset_to_raw};

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// The servo of each column (the gripper's is column 5).
pub(super) fn column_servos(arm: &ChainArm) -> [Option<&TurnServo>; 6] {
    std::array::from_fn(|i| match arm.joints.get(i) {
        Some(j) => Some(&j.servo),
        None if i == CHAIN_JOINTS => arm.gripper.as_ref().map(|g| &g.servo),
        None => None,
    })
}

/// Checks the configuration; the messages say what a value means.
pub(super) fn validate(config: &FeetechConfig) -> io::Result<()> {
    if !BAUDS.contains(&config.baud) {
        let allowed: Vec<String> = BAUDS.iter().map(u32::to_string).collect();
        return Err(invalid(format!(
            "the line speed must be one an STS3215 can take ({} baud), got {}",
            allowed.join(", "),
            config.baud
        )));
    }
    let speed = config.servo_speed_ticks_per_s;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(invalid(format!(
            "the servos' top speed must be a finite number of ticks/s > 0, got {speed:?}"
        )));
    }
    for (what, v) in [
        ("the servos' backlash", config.backlash_ticks),
        ("the pitch joints' droop", config.droop_ticks),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(format!(
                "{what} must be a finite number of ticks ≥ 0, got {v:?}"
            )));
        }
    }
    let servos = column_servos(&config.arm);
    let mut ids: Vec<u8> = Vec::new();
    for (i, s) in servos.iter().enumerate() {
        let Some(s) = s else { continue };
        if s.id >= BROADCAST || ids.contains(&s.id) {
            return Err(invalid(format!(
                "every servo needs its own bus ID below 254, got {} twice or out of range",
                s.id
            )));
        }
        ids.push(s.id);
        let offset = config.homing_offsets[i];
        if homing_offset_to_raw(offset).is_none() {
            return Err(invalid(format!(
                "servo {}'s homing offset must lie in −2047…2047 ticks, got {offset}",
                s.id
            )));
        }
        if let Some(start) = config.start_ticks
            && start[i] > 4095
        {
            return Err(invalid(format!(
                "servo {}'s starting position must lie in 0…4095 ticks, got {}",
                s.id, start[i]
            )));
        }
    }
    let f = &config.faults;
    for (what, rate) in [
        ("the probability of dropping a byte", f.drop_rate),
        ("the probability of corrupting a byte", f.corrupt_rate),
    ] {
        if !(0.0..=1.0).contains(&rate) {
            return Err(invalid(format!("{what} must lie in [0, 1], got {rate:?}")));
        }
    }
    let times = [
        (
            "the time after which a servo falls silent",
            f.silent.map(|s| s.1),
        ),
        ("the time after which a servo stalls", f.stall.map(|s| s.1)),
        (
            "the time after which the line hangs up",
            f.disconnect_after_s,
        ),
    ];
    for (what, time) in times {
        if let Some(t) = time
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(invalid(format!(
                "{what} must be a finite number of seconds ≥ 0, got {t:?}"
            )));
        }
    }
    let named = [
        ("the servo that falls silent", f.silent.map(|s| s.0)),
        ("the servo that stalls", f.stall.map(|s| s.0)),
        (
            "the servo that answers with a wrong ID",
            f.wrong_id.map(|s| s.0),
        ),
    ];
    for (what, id) in named {
        if let Some(id) = id
            && !ids.contains(&id)
        {
            return Err(invalid(format!(
                "{what} must be one of the arm's bus IDs {ids:?}, got {id}"
            )));
        }
    }
    if let Some((id, answers_as)) = f.wrong_id
        && id == answers_as
    {
        return Err(invalid(format!(
            "the wrong ID servo {id} answers with must differ from its own, got {answers_as}"
        )));
    }
    Ok(())
}
