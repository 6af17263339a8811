//! An endless or huge input (`/dev/zero`, `/dev/urandom`) is refused after its size cap,
//! with exit 2, naming the file and the limit, and nothing is written.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

mod common;

use common::{run, scratch, stderr};

#[test]
fn dev_zero_as_any_input_is_refused_at_its_size_cap_and_nothing_is_written() {
    let d = scratch("cli-endless-inputs", "zero");
    let out = d.join("out.csv");
    let o = out.to_str().unwrap();
    let dir = d.join("rep");
    let r = dir.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["pick-place", "/dev/zero", "-o", o], "64 MiB"),
        (
            vec![
                "pick-place",
                "programs/stacking.toml",
                "--scene",
                "/dev/zero",
                "-o",
                o,
            ],
            "64 MiB",
        ),
        (vec!["weld", "/dev/zero", "-o", o], "64 MiB"),
        (vec!["simulate", "/dev/zero", "--out", r], "64 MiB"),
        (vec!["--arm", "/dev/zero", "describe"], "64 MiB"),
        (vec!["calibrate", "--fit", "/dev/zero", "-o", o], "64 MiB"),
        (vec!["run", "/dev/zero", "--dry-run", "-o", o], "64 MiB"),
        (
            vec!["reach", "--map", "/dev/zero", "--point", "0.2,0,0.1"],
            "1024 MiB",
        ),
        (vec!["pick-place", "/dev/urandom", "-o", o], ""),
    ];
    for (args, limit) in cases {
        let start = std::time::Instant::now();
        let p = run(&args);
        let err = stderr(&p);
        assert_eq!(p.status.code(), Some(2), "{args:?}: {err}");
        let named = if args.contains(&"/dev/urandom") {
            "/dev/urandom"
        } else {
            "/dev/zero"
        };
        assert!(err.contains(named), "{args:?}: {err}");
        if !limit.is_empty() {
            assert!(
                err.contains(&format!("file too large (limit {limit})")),
                "{args:?}: {err}"
            );
        }
        assert!(!out.exists() && !dir.exists(), "{args:?} wrote something");
        // Refused at the cap, not after memory runs out (a generous bound for a loaded
        // machine; reading the cap takes well under a second here).
        assert!(start.elapsed().as_secs() < 60, "{args:?}");
    }
}
