//! End-to-end checks of the Feetech STS3215 bus emulator through the real pseudo-terminal,
//! with `rustypot` as an independent client and with hand-made bytes.

use std::io::{Read, Write};
use std::thread::sleep;
use std::time::{Duration, Instant};

use arm::chain::ChainArm;
use executor::emulator::feetech::{
    BusFaults, FeetechConfig, FeetechEmulator, PITCH_COLUMNS, bus_event,
};
use executor::feetech::registers as reg;
use program::ProgramArm;
use rand::{RngCore, SeedableRng};
use rustypot::{CommunicationErrorKind, DynamixelProtocolHandler};
use serialport::SerialPort;

const IDS: [u8; 6] = [1, 2, 3, 4, 5, 6];

fn so101() -> ChainArm {
    let text = std::fs::read_to_string("../../programs/arms/so101.toml").expect("so101.toml");
    ChainArm::from_toml_str(&text, "so101.toml").expect("the SO-101 description")
}

fn start(config: FeetechConfig) -> FeetechEmulator {
    FeetechEmulator::start(config).expect("the emulator starts")
}

fn open(emu: &FeetechEmulator) -> Box<dyn SerialPort> {
    serialport::new(emu.path(), 1_000_000)
        .timeout(Duration::from_millis(50))
        .open()
        .expect("the pty opens")
}

/// An instruction packet, its checksum computed here.
fn packet(id: u8, instruction: u8, params: &[u8]) -> Vec<u8> {
    let mut p = vec![0xFF, 0xFF, id, params.len() as u8 + 2, instruction];
    p.extend_from_slice(params);
    let sum = p[2..].iter().fold(0u8, |a, &b| a.wrapping_add(b));
    p.push(!sum);
    p
}

/// Writes `bytes` and collects what comes back within `wait`.
fn exchange(port: &mut dyn SerialPort, bytes: &[u8], want: usize, wait: Duration) -> Vec<u8> {
    port.write_all(bytes).expect("write");
    let deadline = Instant::now() + wait;
    let mut out = Vec::new();
    let mut buf = [0u8; 256];
    while out.len() < want && Instant::now() < deadline {
        if let Ok(n) = port.read(&mut buf) {
            out.extend_from_slice(&buf[..n]);
        }
    }
    out
}

fn read_u16(dph: &DynamixelProtocolHandler, port: &mut dyn SerialPort, id: u8, addr: u8) -> u16 {
    let b = dph.read(port, id, addr, 2).expect("read");
    u16::from_le_bytes([b[0], b[1]])
}

fn sync_write_u16(
    dph: &DynamixelProtocolHandler,
    port: &mut dyn SerialPort,
    addr: u8,
    values: &[u16; 6],
) {
    let data: Vec<Vec<u8>> = values.iter().map(|v| v.to_le_bytes().to_vec()).collect();
    dph.sync_write(port, &IDS, addr, &data).expect("sync write");
}

fn torque_all(dph: &DynamixelProtocolHandler, port: &mut dyn SerialPort, on: bool) {
    let data = vec![vec![u8::from(on)]; 6];
    dph.sync_write(port, &IDS, reg::TORQUE_ENABLE, &data)
        .expect("sync write");
}

/// The side (±1) of ticks of column `col` that lowers the tool point at `ticks`.
fn sag_side(arm: &ChainArm, ticks: [u16; 6], col: usize) -> f64 {
    let t: [f64; 6] = ticks.map(f64::from);
    let (mut up, mut down) = (t, t);
    up[col] += 1.0;
    down[col] -= 1.0;
    -(arm.tool_point(&up).z - arm.tool_point(&down).z).signum()
}

fn home(arm: &ChainArm) -> [u16; 6] {
    let cols = arm.servo_columns();
    std::array::from_fn(|i| {
        arm.joints
            .get(i)
            .map(|j| j.servo.home)
            .or(arm.gripper.as_ref().map(|g| g.servo.home))
            .unwrap_or_else(|| panic!("column {} has no servo", cols[i].name))
    })
}

#[test]
fn rustypot_pings_reads_and_drives_the_six_servos() {
    let arm = so101();
    let config = FeetechConfig::new(arm.clone());
    let (backlash, droop) = (config.backlash_ticks, config.droop_ticks);
    let emu = start(config);
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    for id in IDS {
        assert!(dph.ping(port.as_mut(), id).expect("ping"), "servo {id}");
    }
    assert!(!dph.ping(port.as_mut(), 7).expect("ping"));
    let columns = arm.servo_columns();
    for (col, id) in IDS.iter().enumerate() {
        assert_eq!(read_u16(&dph, port.as_mut(), *id, reg::MODEL), 777);
        let min = read_u16(&dph, port.as_mut(), *id, reg::MIN_POSITION_LIMIT);
        let max = read_u16(&dph, port.as_mut(), *id, reg::MAX_POSITION_LIMIT);
        assert_eq!(
            (u32::from(min), u32::from(max)),
            (columns[col].min, columns[col].max)
        );
        assert_eq!(columns[col].number, *id);
    }
    for id in IDS {
        dph.write(port.as_mut(), id, reg::TORQUE_ENABLE, &[1])
            .expect("torque on");
    }
    // The pitch joints move to lower ticks: against gravity near home (checked below).
    let goals: [u16; 6] = [2348, 1800, 1850, 1900, 1848, 2300];
    sync_write_u16(&dph, port.as_mut(), reg::GOAL_POSITION, &goals);
    sleep(Duration::from_millis(400));
    for (col, id) in IDS.iter().enumerate() {
        let present = read_u16(&dph, port.as_mut(), *id, reg::PRESENT_POSITION);
        let off = f64::from(present) - f64::from(goals[col]);
        if PITCH_COLUMNS.contains(&col) {
            assert!(
                off.abs() <= backlash / 2.0 + droop + 1.0,
                "servo {id}: {off}"
            );
            let sag = sag_side(&arm, goals, col);
            assert_eq!(sag, 1.0, "servo {id} moved against gravity");
            assert!(
                off * sag > 0.0,
                "servo {id} reads {off} off, sag side {sag}"
            );
        } else {
            assert!(off.abs() <= backlash / 2.0 + 1.0, "servo {id}: {off}");
        }
        let moving = dph.read(port.as_mut(), *id, reg::MOVING, 1).expect("read");
        assert_eq!(moving, [0], "servo {id} has arrived");
    }
    assert_eq!(emu.goals(), goals);
    assert_eq!(emu.torque(), [true; 6]);
    let record = emu.stop();
    let sent: Vec<(u8, u16)> = record
        .goal_writes()
        .iter()
        .map(|&(_, i, g)| (i, g))
        .collect();
    assert_eq!(sent, IDS.iter().copied().zip(goals).collect::<Vec<_>>());
    let torque: Vec<(u8, u8)> = record
        .torque_writes()
        .iter()
        .map(|&(_, i, v)| (i, v))
        .collect();
    assert_eq!(torque, IDS.map(|i| (i, 1)).to_vec());
    assert!(record.event_time(bus_event::TORQUE_ON).is_some());
    assert!(record.event_time(bus_event::STOPPED).is_some());
}

#[test]
fn worked_bytes_of_a_ping_and_a_read() {
    let emu = start(FeetechConfig::new(so101()));
    let mut port = open(&emu);
    let wait = Duration::from_millis(200);
    let reply = exchange(
        port.as_mut(),
        &[0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB],
        6,
        wait,
    );
    assert_eq!(reply, [0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC]);
    // READ Present_Position (56 = 0x38), 2 bytes, of servo 1:
    // checksum !(0x01 + 0x04 + 0x02 + 0x38 + 0x02) = !0x41 = 0xBE.
    let read = [0xFF, 0xFF, 0x01, 0x04, 0x02, 0x38, 0x02, 0xBE];
    assert_eq!(packet(1, 0x02, &[0x38, 0x02]), read);
    let reply = exchange(port.as_mut(), &read, 8, wait);
    // 2048 = 0x0800 at home; checksum !(0x01 + 0x04 + 0x00 + 0x00 + 0x08) = !0x0D = 0xF2.
    assert_eq!(reply, [0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x08, 0xF2]);
    // A read past the end of the table: error 0x08 and no params.
    let reply = exchange(port.as_mut(), &packet(1, 0x02, &[80, 10]), 6, wait);
    assert_eq!(reply, [0xFF, 0xFF, 0x01, 0x02, 0x08, 0xF4]);
    let record = emu.stop();
    assert_eq!(record.packets.len(), 3);
    assert_eq!(record.packets[1].params, [0x38, 0x02]);
}

#[test]
fn a_servo_moves_at_its_goal_velocity() {
    let emu = start(FeetechConfig::new(so101()));
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    dph.write(port.as_mut(), 1, reg::TORQUE_ENABLE, &[1])
        .expect("torque");
    dph.write(port.as_mut(), 1, reg::GOAL_VELOCITY, &1000u16.to_le_bytes())
        .expect("velocity");
    dph.write(port.as_mut(), 1, reg::GOAL_POSITION, &3048u16.to_le_bytes())
        .expect("goal");
    sleep(Duration::from_millis(1300));
    assert_eq!(read_u16(&dph, port.as_mut(), 1, 58), 0);
    let record = emu.stop();
    let trace: Vec<(f64, u16)> = record
        .trace
        .iter()
        .map(|s| (s.time_s, s.present[0]))
        .collect();
    let first = trace
        .iter()
        .position(|&(_, p)| p != 2048)
        .expect("it moved");
    let last = trace
        .iter()
        .rposition(|w| w.1 != trace[trace.len() - 1].1)
        .expect("it stopped");
    let duration = trace[last + 1].0 - trace[first - 1].0;
    assert!(
        (duration - 1.0).abs() < 0.15,
        "the 1000-tick move took {duration} s"
    );
    for w in trace.windows(2) {
        let dt = w[1].0 - w[0].0;
        let dp = f64::from(w[1].1) - f64::from(w[0].1);
        // Samples are exactly 5 ms apart in model time; a tick of rounding is allowed.
        assert!((dt - 0.005).abs() < 1e-9, "{dt}");
        assert!(dp.abs() <= 1000.0 * dt + 1.0, "{dp} ticks in {dt} s");
    }
    let end = trace[trace.len() - 1].1;
    assert!((3040..=3048).contains(&end), "ended at {end}");
}

#[test]
fn homing_offset_shifts_the_reading() {
    let mut config = FeetechConfig::new(so101());
    config.homing_offsets[0] = 100;
    let emu = start(config);
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    assert_eq!(read_u16(&dph, port.as_mut(), 1, reg::HOMING_OFFSET), 100);
    let with = read_u16(&dph, port.as_mut(), 1, reg::PRESENT_POSITION);
    assert_eq!(with, 2048, "it starts at home in present units");
    // Lock is 1: the EEPROM write is refused with error 0x08.
    let wait = Duration::from_millis(200);
    let reply = exchange(
        port.as_mut(),
        &packet(1, 0x03, &[reg::HOMING_OFFSET, 0, 0]),
        6,
        wait,
    );
    assert_eq!(reply.get(4), Some(&0x08), "{reply:02x?}");
    assert_eq!(read_u16(&dph, port.as_mut(), 1, reg::HOMING_OFFSET), 100);
    dph.write(port.as_mut(), 1, reg::LOCK, &[0])
        .expect("unlock");
    dph.write(port.as_mut(), 1, reg::HOMING_OFFSET, &[0, 0])
        .expect("offset 0");
    let without = read_u16(&dph, port.as_mut(), 1, reg::PRESENT_POSITION);
    assert_eq!(
        without,
        with + 100,
        "the same actual position, 100 higher without the offset"
    );
    let raw = reg::homing_offset_to_raw(-5).expect("holds −5");
    dph.write(port.as_mut(), 1, reg::HOMING_OFFSET, &raw.to_le_bytes())
        .expect("offset −5");
    assert_eq!(
        read_u16(&dph, port.as_mut(), 1, reg::PRESENT_POSITION),
        without + 5
    );
    assert_eq!(emu.presents()[0], without + 5);
    let record = emu.stop();
    assert!(record.event_time(bus_event::LOCKED).is_some());
}

#[test]
fn a_bad_checksum_gets_no_reply() {
    let emu = start(FeetechConfig::new(so101()));
    let mut port = open(&emu);
    let reply = exchange(
        port.as_mut(),
        &[0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFA],
        6,
        Duration::from_millis(100),
    );
    assert!(reply.is_empty(), "{reply:02x?}");
    assert!(
        DynamixelProtocolHandler::v1()
            .ping(port.as_mut(), 1)
            .expect("ping")
    );
    let record = emu.stop();
    assert!(record.event_time(bus_event::BAD_CHECKSUM).is_some());
    assert_eq!(record.packets.len(), 1, "only the good ping is a packet");
}

#[test]
fn a_silent_servo_stops_answering() {
    let mut config = FeetechConfig::new(so101());
    config.faults.silent = Some((3, 0.2));
    let emu = start(config);
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    for id in IDS {
        assert!(dph.ping(port.as_mut(), id).expect("ping"), "servo {id}");
    }
    sleep(Duration::from_millis(250));
    for id in IDS {
        assert_eq!(
            dph.ping(port.as_mut(), id).expect("ping"),
            id != 3,
            "servo {id}"
        );
    }
    let record = emu.stop();
    assert!(record.event_time(bus_event::FAULT_SILENT).is_some());
}

#[test]
fn a_stalled_servo_stays_and_reports_overload() {
    let mut config = FeetechConfig::new(so101());
    config.faults.stall = Some((1, 0.0));
    let emu = start(config);
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    torque_all(&dph, port.as_mut(), true);
    dph.write(port.as_mut(), 1, reg::GOAL_POSITION, &2548u16.to_le_bytes())
        .ok();
    sleep(Duration::from_millis(300));
    let reply = exchange(
        port.as_mut(),
        &packet(1, 0x02, &[reg::PRESENT_POSITION, 2]),
        8,
        Duration::from_millis(200),
    );
    assert_eq!(reply.len(), 8, "{reply:02x?}");
    assert_eq!(reply[4], 0x20, "the overload bit");
    assert_eq!(
        u16::from_le_bytes([reply[5], reply[6]]),
        2048,
        "it did not move"
    );
    assert_eq!(emu.presents()[0], 2048);
    assert_eq!(emu.goals()[0], 2548);
    let record = emu.stop();
    assert!(record.event_time(bus_event::FAULT_STALL).is_some());
    assert!(record.trace.iter().all(|s| s.present[0] == 2048));
}

#[test]
fn a_servo_answering_with_a_wrong_id_fails_the_read() {
    let mut config = FeetechConfig::new(so101());
    config.faults.wrong_id = Some((4, 9));
    let emu = start(config);
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    let err = dph
        .read(port.as_mut(), 4, reg::PRESENT_POSITION, 2)
        .expect_err("a wrong ID");
    // rustypot's protocol v1 reports an ID mismatch as a parsing error (v2: IncorrectId).
    let kind = err.downcast_ref::<CommunicationErrorKind>();
    assert!(
        matches!(
            kind,
            Some(CommunicationErrorKind::ParsingError | CommunicationErrorKind::IncorrectId(..))
        ),
        "{err}"
    );
    let reply = exchange(
        port.as_mut(),
        &packet(4, 0x01, &[]),
        6,
        Duration::from_millis(200),
    );
    assert_eq!(reply.get(2), Some(&9), "{reply:02x?}");
    assert!(
        !dph.ping(port.as_mut(), 9).expect("ping"),
        "nobody answers to 9"
    );
    // It still acts on packets to its own ID.
    dph.write(port.as_mut(), 4, reg::TORQUE_ENABLE, &[1]).ok();
    assert!(emu.torque()[3]);
    let record = emu.stop();
    assert!(record.event_time(bus_event::FAULT_WRONG_ID).is_some());
}

#[test]
fn a_disconnect_hangs_up_the_line() {
    let mut config = FeetechConfig::new(so101());
    config.faults.disconnect_after_s = Some(0.1);
    let emu = start(config);
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    assert!(dph.ping(port.as_mut(), 1).expect("ping"));
    sleep(Duration::from_millis(250));
    let _ = port.write_all(&packet(1, 0x01, &[]));
    let mut buf = [0u8; 16];
    match port.read(&mut buf) {
        Ok(0) => {}
        Ok(n) => panic!("read {n} bytes after the hang-up"),
        Err(e) => assert_ne!(e.kind(), std::io::ErrorKind::TimedOut, "{e}"),
    }
    let record = emu.stop();
    assert!(record.event_time(bus_event::FAULT_DISCONNECT).is_some());
}

#[test]
fn cutting_torque_drops_a_loaded_joint_and_holding_keeps_it() {
    let arm = so101();
    let emu = start(FeetechConfig::new(arm.clone()));
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    torque_all(&dph, port.as_mut(), true);
    sleep(Duration::from_millis(50));
    // Holding with goal = the start (home): the readings stay within a tick.
    let held = emu.presents();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(500) {
        let now = emu.presents();
        for col in 0..6 {
            assert!(
                now[col].abs_diff(held[col]) <= 1,
                "column {col}: {held:?} → {now:?}"
            );
        }
        sleep(Duration::from_millis(20));
    }
    // Gravity pulls the shoulder lift toward its sag side: Present_Load says how hard
    // (0.1 % units), bit 10 set toward lower ticks.
    let sag = sag_side(&arm, home(&arm), 1);
    let load = read_u16(&dph, port.as_mut(), 2, reg::PRESENT_LOAD);
    assert!((1..=1000).contains(&(load & 0x3FF)), "load {load}");
    assert_eq!(
        load & 0x400 != 0,
        sag < 0.0,
        "load {load:#x}, sag side {sag}"
    );
    // Cut the shoulder lift's torque: it falls toward its sag side.
    dph.write(port.as_mut(), 2, reg::TORQUE_ENABLE, &[0])
        .expect("torque off");
    sleep(Duration::from_millis(500));
    let fallen = emu.presents();
    let moved = (f64::from(fallen[1]) - f64::from(held[1])) * sag;
    assert!(moved > 200.0, "moved {moved} ticks toward the sag side");
    let record = emu.stop();
    assert!(record.event_time(bus_event::FELL).is_some());
    assert!(record.event_time(bus_event::TORQUE_OFF).is_some());
}

#[test]
fn garbage_does_not_break_the_bus() {
    let emu = start(FeetechConfig::new(so101()));
    let mut port = open(&emu);
    let mut rng = rand::rngs::StdRng::seed_from_u64(42);
    let mut garbage = vec![0u8; 10_000];
    rng.fill_bytes(&mut garbage);
    for chunk in garbage.chunks(500) {
        port.write_all(chunk).expect("write");
    }
    // 10 000 bytes take 0.1 s at 1 Mbaud; then a partial packet is abandoned after 5 ms.
    sleep(Duration::from_millis(200));
    port.clear(serialport::ClearBuffer::Input).expect("clear");
    assert!(
        DynamixelProtocolHandler::v1()
            .ping(port.as_mut(), 1)
            .expect("ping")
    );
    let record = emu.stop();
    assert_eq!(
        record
            .events
            .iter()
            .filter(|(_, e)| e.starts_with(bus_event::STOPPED))
            .count(),
        1,
        "the thread ran to the end"
    );
}

#[test]
fn bad_configurations_are_refused_by_name() {
    let message = |config: FeetechConfig| match FeetechEmulator::start(config) {
        Ok(_) => panic!("accepted"),
        Err(e) => {
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
            e.to_string()
        }
    };
    let mut config = FeetechConfig::new(so101());
    config.baud = 9600;
    let e = message(config);
    assert!(
        e.contains("9600") && e.contains("1000000") && e.contains("line speed"),
        "{e}"
    );
    let mut config = FeetechConfig::new(so101());
    config.faults.drop_rate = f64::NAN;
    let e = message(config);
    assert!(e.contains("NaN") && e.contains("dropping a byte"), "{e}");
    let mut config = FeetechConfig::new(so101());
    config.faults.silent = Some((9, 1.0));
    let e = message(config);
    assert!(e.contains("falls silent") && e.contains('9'), "{e}");
    let mut config = FeetechConfig::new(so101());
    config.servo_speed_ticks_per_s = 0.0;
    assert!(message(config).contains("top speed"));
    let mut config = FeetechConfig::new(so101());
    config.faults = BusFaults {
        stall: Some((2, -1.0)),
        ..BusFaults::default()
    };
    assert!(message(config).contains("stalls"));
}

#[test]
fn an_arm_without_a_gripper_has_five_servos() {
    let mut arm = so101();
    arm.gripper = None;
    let emu = start(FeetechConfig::new(arm));
    let mut port = open(&emu);
    let dph = DynamixelProtocolHandler::v1();
    for id in 1..=5 {
        assert!(dph.ping(port.as_mut(), id).expect("ping"), "servo {id}");
    }
    assert!(!dph.ping(port.as_mut(), 6).expect("ping"));
    assert_eq!(emu.presents()[5], 0);
}

#[test]
fn line_faults_drop_and_corrupt_bytes() {
    let dph = DynamixelProtocolHandler::v1();
    let mut config = FeetechConfig::new(so101());
    config.faults.drop_rate = 1.0;
    let emu = start(config);
    let mut port = open(&emu);
    assert!(
        !dph.ping(port.as_mut(), 1).expect("ping"),
        "every byte is lost"
    );
    let record = emu.stop();
    assert!(record.event_time(bus_event::FAULT_DROP).is_some());
    assert!(record.packets.is_empty());

    let mut config = FeetechConfig::new(so101());
    config.faults.corrupt_rate = 1.0;
    config.faults.seed = 7;
    let emu = start(config);
    let mut port = open(&emu);
    assert!(
        !dph.ping(port.as_mut(), 1).expect("ping"),
        "every byte is corrupted"
    );
    let record = emu.stop();
    assert!(record.event_time(bus_event::FAULT_CORRUPT).is_some());
    assert!(record.packets.is_empty());
}
