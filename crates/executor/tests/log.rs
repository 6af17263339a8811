//! The execution log's file: made with its directory, the header first, rows flushed as
//! they come.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use executor::log::{HEADER, Log, Row};

#[test]
fn a_log_makes_its_directory_and_writes_each_row_at_once() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("log-create");
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.join("a/b/execution-log.csv");
    let mut log = Log::create(&path).unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        format!("{HEADER}\n")
    );
    log.push(Row::new(0.5, -1.0, "connect", None, "port, open"));
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text.lines().nth(1),
        Some("0.500,-1.000,connect,,\"port, open\",,,,,,,,,,,,")
    );
    // A directory where the file should be is an error, not a panic.
    assert!(Log::create(&dir.join("a")).is_err());
}
