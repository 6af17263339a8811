//! `run`, `emulate` and `calibrate` with `--protocol feetech` for the SO-101, as a user
//! meets them: Ctrl-C holds the arm and exits 1, a pause holds the program clock without
//! a jump, the servos' registers become the description, and a calibration plan's poses
//! are read back into its measurements file.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use std::time::{Duration, Instant};

use arm::chain::ChainArm;
use executor::emulator::feetech::{BusRecord, FeetechConfig, FeetechEmulator};
use executor::feetech::registers as reg;

use common::{HANG_GUARD, finish, root, run, scratch, signal, spawn, stderr};

const SO101: &str = "programs/arms/so101.toml";

fn so101() -> ChainArm {
    let text = std::fs::read_to_string(root().join(SO101)).unwrap();
    ChainArm::from_toml_str(&text, "so101.toml").unwrap()
}

/// The SYNC_WRITEs to Goal_Position: (time, the six goals).
fn goal_packets(record: &BusRecord) -> Vec<(f64, Vec<u16>)> {
    record
        .packets
        .iter()
        .filter(|p| p.instruction == 0x83 && p.params.first() == Some(&reg::GOAL_POSITION))
        .map(|p| {
            let goals = p.params[2..]
                .chunks(3)
                .map(|c| u16::from_le_bytes([c[1], c[2]]))
                .collect();
            (p.time_s, goals)
        })
        .collect()
}

fn wait_for_goals(emu: &FeetechEmulator, n: usize) {
    let until = Instant::now() + HANG_GUARD;
    while goal_packets(&emu.record()).len() < n {
        assert!(Instant::now() < until, "the bus never saw {n} goal writes");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn ctrl_c_mid_run_holds_the_arm_and_exits_1() {
    let dir = scratch("cli_feetech", "ctrl-c");
    let log = dir.join("log.csv");
    let emu = FeetechEmulator::start(FeetechConfig::new(so101())).unwrap();
    let child = spawn(&[
        "--arm",
        SO101,
        "run",
        "programs/so101-weld.csv",
        "--protocol",
        "feetech",
        "--port",
        emu.path(),
        "-o",
        log.to_str().unwrap(),
    ]);
    // Well into the program (the weld's first keyframes move every joint).
    wait_for_goals(&emu, 150);
    signal(&child, "INT");
    let (status, out, err) = finish(child, "run");
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("stopped: interrupted"), "{out}");
    assert!(
        out.contains("stop: sent read present positions (6 of 6 servos), SYNC_WRITE goal = present, goals read back (6 of 6 servos hold their present position)"),
        "{out}"
    );
    assert!(out.contains("resume with: --resume-from"), "{out}");
    // Held, torque on, and still there half a second later.
    let record = emu.record();
    let hold = goal_packets(&record).pop().unwrap().1;
    assert_eq!(emu.torque(), [true; 6]);
    let before = emu.presents();
    std::thread::sleep(Duration::from_millis(500));
    let after = emu.presents();
    for j in 0..6 {
        assert!(
            before[j].abs_diff(after[j]) <= 12,
            "servo {j}: {before:?} → {after:?}"
        );
        assert!(
            hold[j].abs_diff(after[j]) <= 40,
            "servo {j}: held at {} but at {}",
            hold[j],
            after[j]
        );
    }
    assert!(record.event_time("fell").is_none());
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("wall_s,program_s,event,keyframe,label,cmd_shoulder_pan,"));
    assert!(
        text.contains(",fault,,") || text.contains(",fault,"),
        "{text}"
    );
    assert!(text.contains("interrupted"));
}

#[test]
fn sigstop_and_sigcont_hold_the_program_clock_without_a_jump() {
    let dir = scratch("cli_feetech", "stop-cont");
    let log = dir.join("log.csv");
    let arm = so101();
    let emu = FeetechEmulator::start(FeetechConfig::new(arm.clone())).unwrap();
    let child = spawn(&[
        "--arm",
        SO101,
        "run",
        "programs/so101-weld.csv",
        "--protocol",
        "feetech",
        "--port",
        emu.path(),
        "-o",
        log.to_str().unwrap(),
    ]);
    wait_for_goals(&emu, 150);
    signal(&child, "STOP");
    std::thread::sleep(Duration::from_millis(1500));
    let before = goal_packets(&emu.record()).len();
    signal(&child, "CONT");
    wait_for_goals(&emu, before + 100);
    signal(&child, "TERM");
    let (status, out, err) = finish(child, "run");
    assert_eq!(status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("the stream was held up "), "{out}\n{err}");
    // No goal steps farther than the servo's speed allows over a cycle, the pause
    // included (the program clock was held).
    let speeds = program::ProgramArm::servo_columns(&arm).map(|c| c.max_speed_ticks_per_s);
    let packets = goal_packets(&emu.stop());
    let streamed = &packets[1..packets.len() - 1];
    for w in streamed.windows(2) {
        for (j, speed) in speeds.iter().enumerate() {
            let d = f64::from(w[0].1[j].abs_diff(w[1].1[j]));
            // One cycle is 20 ms; a busy machine may stretch it, never past a hold.
            assert!(
                d <= speed * 0.1 + 1.0,
                "servo {j}: {d} ticks between goals at {:.3} s and {:.3} s",
                w[0].0,
                w[1].0
            );
        }
    }
}

#[test]
fn calibrate_reads_the_servos_limits_and_rest_pose_into_the_description() {
    let dir = scratch("cli_feetech", "calibrate");
    let out_path = dir.join("mine.toml");
    let mut narrow = so101();
    narrow.joints[0].servo.min = 1000;
    narrow.joints[0].servo.max = 3000;
    let mut config = FeetechConfig::new(narrow);
    config.homing_offsets = [100, -5, 0, 0, 0, 0];
    config.start_ticks = Some([1500, 2100, 2000, 1990, 2500, 2048]);
    let emu = FeetechEmulator::start(config).unwrap();
    let o = run(&[
        "--arm",
        SO101,
        "calibrate",
        "--port",
        emu.path(),
        "--protocol",
        "feetech",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let presents = emu.presents();
    let text = std::fs::read_to_string(&out_path).unwrap();
    let mine = ChainArm::from_toml_str(&text, "mine.toml").unwrap();
    assert_eq!(mine.joints[0].servo.min, 1000);
    assert_eq!(mine.joints[0].servo.max, 3000);
    for (j, joint) in mine.joints.iter().enumerate() {
        assert_eq!(joint.servo.home, presents[j], "joint {j}");
    }
    assert_eq!(mine.gripper.as_ref().unwrap().servo.home, presents[5]);
    assert_eq!(mine.joints[0].servo.homing_offset, Some(100));
    assert_eq!(mine.joints[1].servo.homing_offset, Some(-5));
    assert_eq!(mine.joints[2].servo.homing_offset, Some(0));
    assert!(text.contains("homing_offset = 100"), "{text}");
    // Without -o, --json gives the servos' registers and the description's text.
    let o = run(&[
        "--arm",
        SO101,
        "--json",
        "calibrate",
        "--port",
        emu.path(),
        "--protocol",
        "feetech",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["servos"][0]["homing_offset"], 100);
    assert_eq!(doc["servos"][0]["min"], 1000);
    assert_eq!(doc["description_toml"].as_str().unwrap(), text);
    // Nothing was written to the servos: a calibration only reads.
    let record = emu.stop();
    assert!(
        record
            .packets
            .iter()
            .all(|p| p.instruction == 0x01 || p.instruction == 0x02),
        "{:?}",
        record
            .packets
            .iter()
            .map(|p| p.instruction)
            .collect::<Vec<_>>()
    );
}

#[test]
fn a_calibration_plan_is_read_back_into_its_measurements_file() {
    let dir = scratch("cli_feetech", "read-back");
    let poses = dir.join("poses.csv");
    let template = dir.join("measurements.csv");
    let o = run(&[
        "--arm",
        SO101,
        "calibrate",
        "--plan",
        "3",
        "--dwell",
        "0.5",
        "-o",
        poses.to_str().unwrap(),
        "--template",
        template.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let planned = std::fs::read_to_string(&template).unwrap();
    let emu = FeetechEmulator::start(FeetechConfig::new(so101())).unwrap();
    let log = dir.join("log.csv");
    let o = run(&[
        "--arm",
        SO101,
        "run",
        poses.to_str().unwrap(),
        "--protocol",
        "feetech",
        "--port",
        emu.path(),
        "-o",
        log.to_str().unwrap(),
        "--read-back",
        template.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", stderr(&o));
    assert!(
        out.contains("read back the servos' ticks at all 3 poses"),
        "{out}"
    );
    // The chart of the run beside its log.
    let chart = dir.join("log-following.png");
    assert!(out.contains(&format!("wrote {}", chart.display())), "{out}");
    assert!(std::fs::metadata(&chart).unwrap().len() > 10_000);
    assert!(std::fs::read(&chart).unwrap().starts_with(b"\x89PNG"));
    let filled = std::fs::read_to_string(dir.join("measurements-read-back.csv")).unwrap();
    // The template stays as it was.
    assert_eq!(std::fs::read_to_string(&template).unwrap(), planned);
    // Each row now carries what the servos reported when its dwell ended: the log's
    // `reached` row of its "done" keyframe.
    let log_text = std::fs::read_to_string(&log).unwrap();
    let mut rows = 0;
    for line in filled.lines().filter(|l| l.starts_with("measure ")) {
        let f: Vec<&str> = line.split(',').collect();
        let done = log_text
            .lines()
            .find(|l| l.contains(",reached,") && l.contains(&format!("{} done,", f[0])))
            .unwrap();
        let reported: Vec<&str> = done.split(',').skip(11).take(5).collect();
        assert_eq!(&f[1..6], &reported[..], "{line}");
        rows += 1;
        // The planned row, for comparison: the reading differs by droop and backlash.
        let plan_row = planned.lines().find(|l| l.starts_with(f[0])).unwrap();
        assert_eq!(plan_row.split(',').count(), f.len());
    }
    assert_eq!(rows, 3);
    // The filled file is what calibrate --fit reads (x, y, z still to be measured).
    assert!(
        filled.contains("label,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,x,y,z")
    );
}

#[test]
fn the_pioneer_and_the_chain_refuse_each_others_protocols() {
    let o = run(&[
        "run",
        "programs/stacking.csv",
        "--protocol",
        "feetech",
        "--port",
        "/dev/null",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not on a Feetech bus"),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "--arm",
        SO101,
        "run",
        "programs/so101-weld.csv",
        "--port",
        "/dev/null",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--protocol feetech"), "{}", stderr(&o));
    let o = run(&[
        "--arm",
        SO101,
        "run",
        "programs/so101-weld.csv",
        "--protocol",
        "feetech",
        "--baud",
        "9600",
        "--port",
        "/dev/null",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("1000000"), "{}", stderr(&o));
}

#[test]
fn a_dry_run_lists_the_stream_without_a_port() {
    let o = run(&[
        "--arm",
        SO101,
        "run",
        "programs/so101-weld.csv",
        "--protocol",
        "feetech",
        "--dry-run",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("Feetech bus at 1000000 baud, 50 Hz"), "{out}");
    assert!(out.contains("shoulder_pan (1)"), "{out}");
    let rows = out.lines().filter(|l| l.contains(" s  ")).count();
    assert_eq!(rows, 17, "{out}");
}
