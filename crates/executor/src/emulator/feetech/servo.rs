//! One emulated STS3215: its control table and its motor.
//!
//! Positions here are *actual* ticks (what the encoder counts before the homing offset is
//! taken off) as `f64`, so that motion advances exactly in time; the control table holds
//! the client's view (present units, little-endian, sign-magnitude where the servo uses
//! it). [`Servo::refresh`] copies the motion state into the read-only registers before a
//! read.

use std::ops::RangeInclusive;

use super::FALL_TICKS_PER_S;

use crate::feetech::registers::{
    self as reg, STS3215_MODEL, homing_offset_from_raw, homing_offset_to_raw,
};

/// Bytes of control table per servo (addresses 0–85).
pub(super) const TABLE_LEN: usize = 86;
/// The first RAM address: everything below is EEPROM, written only while `LOCK` is 0.
const EEPROM_END: usize = reg::TORQUE_ENABLE as usize;
/// The read-only registers: writes to them are ignored.
const READ_ONLY: [RangeInclusive<usize>; 2] = [3..=4, 56..=70];
/// Status error bit: overload (the servo is stalled).
pub(super) const ERR_OVERLOAD: u8 = 0x20;
/// Status error bit: the instruction could not be carried out (a locked EEPROM write, a
/// read or write outside the table, a malformed instruction).
pub(super) const ERR_INSTRUCTION: u8 = 0x08;
/// Present_Speed (58), 2 bytes, sign-magnitude with the sign in bit 15 \[ticks/s\].
const PRESENT_SPEED: usize = 58;
/// Present_Voltage (62) \[0.1 V\].
const PRESENT_VOLTAGE: usize = 62;
/// Present_Temperature (63) \[°C\].
const PRESENT_TEMPERATURE: usize = 63;
/// Status (65): bit 5 while overloaded.
const STATUS: usize = 65;
/// The bit of Present_Load that holds its direction.
const LOAD_DIRECTION_BIT: u16 = 1 << 10;

/// What a write did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum WriteOutcome {
    /// Written (read-only bytes skipped); `Some(on)` when the torque switched.
    Done(Option<bool>),
    /// It touches EEPROM while `LOCK` is 1: nothing written.
    Locked,
    /// No data, or past the end of the table: nothing written.
    Invalid,
}

/// One servo's state.
#[derive(Debug, Clone)]
pub(super) struct Servo {
    /// The bus ID it was configured with (faults name servos by it).
    pub(super) config_id: u8,
    /// Whether it is a pitch joint (it carries the arm's weight: droop, falls).
    pub(super) pitch: bool,
    /// The configured homing offset: the description's ticks are `actual − this`.
    calib_offset: f64,
    table: [u8; TABLE_LEN],
    /// The motor's position \[actual ticks\].
    motor: f64,
    /// The output shaft, what the encoder reads \[actual ticks\].
    output: f64,
    half_backlash: f64,
    max_speed: f64,
    /// The motor's speed over the last step \[ticks/s, signed\].
    speed: f64,
    /// It has carried its load (torque has been on since power-up).
    pub(super) loaded: bool,
    /// With torque off, it has come to rest after a fall (its limit, or hanging).
    pub(super) resting: bool,
    /// Its FELL event is recorded.
    pub(super) fell: bool,
    /// The stall fault holds it.
    pub(super) stalled: bool,
}

/// The values a servo starts with.
#[derive(Debug, Clone, Copy)]
pub(super) struct ServoSetup {
    pub(super) id: u8,
    pub(super) pitch: bool,
    pub(super) min: u16,
    pub(super) max: u16,
    pub(super) homing_offset: i16,
    pub(super) start: u16,
    pub(super) baud_index: u8,
    pub(super) max_speed: f64,
    pub(super) backlash: f64,
}

fn put_u16(table: &mut [u8; TABLE_LEN], addr: usize, v: u16) {
    let [lo, hi] = v.to_le_bytes();
    if let Some(b) = table.get_mut(addr) {
        *b = lo;
    }
    if let Some(b) = table.get_mut(addr + 1) {
        *b = hi;
    }
}

fn get_u16(table: &[u8; TABLE_LEN], addr: usize) -> u16 {
    let lo = table.get(addr).copied().unwrap_or(0);
    let hi = table.get(addr + 1).copied().unwrap_or(0);
    u16::from_le_bytes([lo, hi])
}

/// A magnitude with its sign in `bit` (Present_Speed, Present_Load).
fn sign_magnitude(value: f64, max: u16, bit: u16) -> u16 {
    // Clamped into 0..=max first, so the cast is exact.
    let m = value.abs().round().clamp(0.0, f64::from(max)) as u16;
    if value < 0.0 && m > 0 { m | bit } else { m }
}

impl Servo {
    /// A servo as after power-up: torque off, goal = present = `start`, the limits and the
    /// homing offset set, `LOCK` 1.
    pub(super) fn new(s: ServoSetup) -> Servo {
        let mut table = [0u8; TABLE_LEN];
        table[0] = 3; // firmware main version
        table[1] = 9; // firmware sub version
        put_u16(&mut table, usize::from(reg::MODEL), STS3215_MODEL);
        table[usize::from(reg::ID)] = s.id;
        table[6] = s.baud_index;
        table[7] = 0; // Return_Delay_Time
        table[8] = 1; // Response_Status_Level: answer every instruction
        put_u16(&mut table, usize::from(reg::MIN_POSITION_LIMIT), s.min);
        put_u16(&mut table, usize::from(reg::MAX_POSITION_LIMIT), s.max);
        table[13] = 70; // Max_Temperature_Limit
        table[14] = 140; // Max_Voltage_Limit
        table[15] = 40; // Min_Voltage_Limit
        put_u16(&mut table, 16, 1000); // Max_Torque_Limit
        table[21] = 32; // P_Coefficient
        table[22] = 32; // D_Coefficient
        put_u16(
            &mut table,
            usize::from(reg::HOMING_OFFSET),
            homing_offset_to_raw(s.homing_offset).unwrap_or(0),
        );
        put_u16(&mut table, usize::from(reg::GOAL_POSITION), s.start);
        put_u16(&mut table, 48, 1000); // Torque_Limit
        table[usize::from(reg::LOCK)] = 1;
        table[PRESENT_VOLTAGE] = 120;
        table[PRESENT_TEMPERATURE] = 30;
        let actual = f64::from(s.start) + f64::from(s.homing_offset);
        let mut servo = Servo {
            config_id: s.id,
            pitch: s.pitch,
            calib_offset: f64::from(s.homing_offset),
            table,
            motor: actual,
            output: actual,
            half_backlash: s.backlash / 2.0,
            max_speed: s.max_speed,
            speed: 0.0,
            loaded: false,
            resting: false,
            fell: false,
            stalled: false,
        };
        servo.refresh(0.0, 0.0);
        servo
    }

    /// Its bus ID now (the ID register).
    pub(super) fn id(&self) -> u8 {
        self.table[usize::from(reg::ID)]
    }

    /// Whether its torque is on.
    pub(super) fn torque(&self) -> bool {
        self.table[usize::from(reg::TORQUE_ENABLE)] != 0
    }

    /// The goal register \[present ticks\].
    pub(super) fn goal(&self) -> u16 {
        get_u16(&self.table, usize::from(reg::GOAL_POSITION))
    }

    fn offset(&self) -> f64 {
        f64::from(homing_offset_from_raw(get_u16(
            &self.table,
            usize::from(reg::HOMING_OFFSET),
        )))
    }

    fn limits(&self) -> (u16, u16) {
        (
            get_u16(&self.table, usize::from(reg::MIN_POSITION_LIMIT)),
            get_u16(&self.table, usize::from(reg::MAX_POSITION_LIMIT)),
        )
    }

    /// Where the motor is driving to \[actual ticks\].
    fn target(&self) -> f64 {
        f64::from(self.goal()) + self.offset()
    }

    /// The output shaft in the description's ticks (for the arm's pose).
    pub(super) fn pose_tick(&self) -> f64 {
        self.output - self.calib_offset
    }

    /// What Present_Position reads with this droop \[ticks\].
    pub(super) fn present(&self, droop: f64) -> u16 {
        let p = (self.output + droop - self.offset()).round();
        // rem_euclid keeps it in 0..4096 (NaN and infinities saturate the cast first).
        (p as i64).rem_euclid(4096) as u16
    }

    /// Whether the motor is still on its way (Moving = 1).
    pub(super) fn moving(&self) -> bool {
        self.torque() && (self.target() - self.motor).abs() > 1.0
    }

    /// The status error byte's standing bits.
    pub(super) fn error_bits(&self) -> u8 {
        if self.stalled { ERR_OVERLOAD } else { 0 }
    }

    /// Moves the motor to `to`; the output follows through the backlash (a play of
    /// `2 · half_backlash`).
    fn move_motor(&mut self, to: f64, dt: f64) {
        self.speed = if dt > 0.0 {
            (to - self.motor) / dt
        } else {
            0.0
        };
        self.motor = to;
        let (lo, hi) = (to - self.half_backlash, to + self.half_backlash);
        self.output = self.output.clamp(lo, hi);
    }

    /// With torque on, drives the motor `dt` seconds toward its goal.
    pub(super) fn drive(&mut self, dt: f64) {
        if self.stalled || !self.torque() {
            self.speed = 0.0;
            return;
        }
        let v = f64::from(get_u16(&self.table, usize::from(reg::GOAL_VELOCITY)));
        let speed = if v > 0.0 {
            v.min(self.max_speed)
        } else {
            self.max_speed
        };
        let gap = self.target() - self.motor;
        let step = (speed * dt).min(gap.abs());
        self.move_motor(self.motor + step.copysign(gap), dt);
    }

    /// With torque off, the fall of `dt` seconds toward `sag` (±1), stopped at the limit
    /// on that side. Returns whether it moved.
    pub(super) fn fall(&mut self, dt: f64, sag: f64) -> bool {
        let (min, max) = self.limits();
        let present = self.motor - self.offset();
        let room = if sag > 0.0 {
            f64::from(max) - present
        } else {
            present - f64::from(min)
        };
        let step = (FALL_TICKS_PER_S * dt).min(room.max(0.0));
        if step <= 0.0 {
            self.speed = 0.0;
            return false;
        }
        self.move_motor(self.motor + step.copysign(sag), dt);
        true
    }

    /// Puts the motor (and output) back where they were before a step.
    pub(super) fn undo(&mut self, motor: f64, output: f64) {
        self.motor = motor;
        self.output = output;
        self.speed = 0.0;
    }

    /// The motor and output positions, to undo a step.
    pub(super) fn state(&self) -> (f64, f64) {
        (self.motor, self.output)
    }

    /// Sets the motor's speed to zero (it did not move this step).
    pub(super) fn hold(&mut self) {
        self.speed = 0.0;
    }

    /// Copies the motion into the read-only registers: `droop` \[ticks\] and `load` (the
    /// signed fraction of the stall torque gravity asks of it, positive toward higher
    /// ticks).
    pub(super) fn refresh(&mut self, droop: f64, load: f64) {
        let present = self.present(droop);
        put_u16(&mut self.table, usize::from(reg::PRESENT_POSITION), present);
        put_u16(
            &mut self.table,
            PRESENT_SPEED,
            sign_magnitude(self.speed, 0x7FFF, 1 << 15),
        );
        let load = if !self.torque() {
            0.0
        } else if self.stalled {
            1000.0_f64.copysign(if load == 0.0 { 1.0 } else { load })
        } else {
            load * 1000.0
        };
        // Bit 10 set: gravity pulls toward lower ticks.
        put_u16(
            &mut self.table,
            usize::from(reg::PRESENT_LOAD),
            sign_magnitude(load, 1000, LOAD_DIRECTION_BIT),
        );
        self.table[STATUS] = self.error_bits();
        self.table[usize::from(reg::MOVING)] = u8::from(self.moving());
    }

    /// `len` bytes of the table from `addr` (`None`: an empty read or past the end).
    pub(super) fn read(&self, addr: u8, len: u8) -> Option<Vec<u8>> {
        let start = usize::from(addr);
        let end = start + usize::from(len);
        if len == 0 {
            return None;
        }
        self.table.get(start..end).map(<[u8]>::to_vec)
    }

    /// Writes `data` from `addr`, as the servo would.
    pub(super) fn write(&mut self, addr: u8, data: &[u8]) -> WriteOutcome {
        let start = usize::from(addr);
        let end = start + data.len();
        if data.is_empty() || end > TABLE_LEN {
            return WriteOutcome::Invalid;
        }
        if start < EEPROM_END && self.table[usize::from(reg::LOCK)] != 0 {
            return WriteOutcome::Locked;
        }
        let was_on = self.torque();
        for (a, &b) in (start..end).zip(data) {
            if READ_ONLY.iter().any(|r| r.contains(&a)) {
                continue;
            }
            if let Some(slot) = self.table.get_mut(a) {
                *slot = b;
            }
        }
        let goal = usize::from(reg::GOAL_POSITION);
        if start <= goal + 1 && end > goal {
            let (min, max) = self.limits();
            let g = self.goal();
            let clipped = if min <= max { g.clamp(min, max) } else { g };
            put_u16(&mut self.table, goal, clipped);
        }
        let on = self.torque();
        if on != was_on {
            self.table[usize::from(reg::TORQUE_ENABLE)] = u8::from(on);
            if on {
                self.loaded = true;
                self.resting = false;
            }
            return WriteOutcome::Done(Some(on));
        }
        WriteOutcome::Done(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> Servo {
        Servo::new(ServoSetup {
            id: 1,
            pitch: false,
            min: 1000,
            max: 3000,
            homing_offset: 0,
            start: 2048,
            baud_index: 0,
            max_speed: 1000.0,
            backlash: 10.0,
        })
    }

    #[test]
    fn backlash_is_a_play() {
        let mut s = servo();
        assert!(s.write(40, &[1]) == WriteOutcome::Done(Some(true)));
        assert!(s.write(42, &2148u16.to_le_bytes()) == WriteOutcome::Done(None));
        s.drive(1.0);
        assert_eq!(s.present(0.0), 2143);
        // Reversing: the output stays until the motor has crossed the play.
        s.write(42, &2140u16.to_le_bytes());
        s.drive(1.0);
        assert_eq!(s.present(0.0), 2143);
        s.write(42, &2100u16.to_le_bytes());
        s.drive(1.0);
        assert_eq!(s.present(0.0), 2105);
    }

    #[test]
    fn goals_are_clipped_and_eeprom_locked() {
        let mut s = servo();
        s.write(42, &4000u16.to_le_bytes());
        assert_eq!(s.goal(), 3000);
        assert_eq!(s.write(9, &[0, 0]), WriteOutcome::Locked);
        assert_eq!(s.write(85, &[0, 0]), WriteOutcome::Invalid);
        s.write(56, &[0, 0]);
        assert_eq!(s.read(56, 2), Some(vec![0x00, 0x08]));
        assert_eq!(s.read(86, 1), None);
        assert_eq!(s.read(0, 0), None);
    }
}
