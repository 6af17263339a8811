//! Map files that do not hold what a map can be are refused, each with its line: a
//! non-finite resolution, origin, yaw limit or cell value, a mounting plane that is neither
//! true nor false, a cell or a metadata key given twice, values outside their range. All
//! of these were accepted and changed `reach`'s answer. Also the bounds of a map spec
//! that keep a map's memory bounded for any arm.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::Arm;
use planning::workspace::{Map, MapError, MapSpec, Obstacles};

fn spec(res: f64) -> MapSpec {
    MapSpec {
        resolution_m: res,
        directions: 20,
        pitch_step_rad: 5f64.to_radians(),
        obstacles: Obstacles {
            mounting_plane: true,
            boxes: Vec::new(),
        },
    }
}

fn map_text() -> String {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.03)).unwrap();
    map.to_text(&arm.name, &program::arm_hash(&arm))
}

/// The text with the first line starting with `prefix` replaced by `line`; and that
/// line's 1-based number.
fn with_line(text: &str, prefix: &str, line: &str) -> (String, usize) {
    let mut at = 0;
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if at == 0 && l.starts_with(prefix) {
                at = i + 1;
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(at > 0, "no line starts with {prefix:?}");
    (out.join("\n") + "\n", at)
}

fn refused_at(text: &str, line: usize, words: &str) {
    match Map::from_text(text, "m.txt") {
        Err(e) => {
            assert_eq!(e.line, line, "{e}");
            assert!(e.reason.contains(words), "{e}");
            assert!(e.to_string().starts_with(&format!("m.txt:{line}: ")), "{e}");
        }
        Ok(_) => panic!("accepted a map with {words:?} wrong at line {line}"),
    }
}

#[test]
fn the_written_map_reads_back_equal() {
    let arm = Arm::nominal();
    let map = Map::compute(&arm, &spec(0.03)).unwrap();
    let (back, hash) = Map::from_text(&map_text(), "m.txt").unwrap();
    assert_eq!(back, map);
    assert_eq!(hash, program::arm_hash(&arm));
}

#[test]
fn non_finite_metadata_is_refused() {
    let text = map_text();
    for v in ["inf", "NaN", "-inf", "1e308", "0", "-0.01"] {
        let (t, n) = with_line(&text, "# resolution-m:", &format!("# resolution-m: {v}"));
        refused_at(&t, n, "resolution");
    }
    for v in ["NaN,1.0", "-1.0,inf", "1.0,-1.0", "-10,10"] {
        let (t, n) = with_line(
            &text,
            "# yaw-limits-rad:",
            &format!("# yaw-limits-rad: {v}"),
        );
        refused_at(&t, n, "yaw-limits-rad");
    }
    let grid = text.lines().find(|l| l.starts_with("# grid:")).unwrap();
    let rest: Vec<&str> = grid["# grid:".len()..].split(',').map(str::trim).collect();
    let (t, n) = with_line(
        &text,
        "# grid:",
        &format!("# grid: NaN,{},{},{}", rest[1], rest[2], rest[3]),
    );
    refused_at(&t, n, "r0");
    let (t, n) = with_line(
        &text,
        "# grid:",
        &format!("# grid: {},inf,{},{}", rest[0], rest[2], rest[3]),
    );
    refused_at(&t, n, "z0");
    let (t, n) = with_line(
        &text,
        "# grid:",
        &format!("# grid: {},{},100000,100000", rest[0], rest[1]),
    );
    refused_at(&t, n, "not plausible");
    let (t, n) = with_line(&text, "# mounting-plane:", "# mounting-plane: maybe");
    refused_at(&t, n, "true or false");
    let (t, n) = with_line(&text, "# directions:", "# directions: 0");
    refused_at(&t, n, "directions");
    let (t, n) = with_line(&text, "# mounting-plane:", "# box: 0,0,0,nan,1,1");
    refused_at(&t, n, "box");
}

#[test]
fn a_metadata_key_or_a_cell_given_twice_is_refused() {
    let text = map_text();
    let res = text
        .lines()
        .position(|l| l.starts_with("# resolution-m:"))
        .unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let dup = lines[res];
    lines.insert(res + 1, dup);
    refused_at(&(lines.join("\n") + "\n"), res + 2, "given twice");

    let lines: Vec<&str> = text.lines().collect();
    let first_row = lines.iter().position(|l| l.starts_with("ir,")).unwrap() + 1;
    let mut with_dup = lines.clone();
    with_dup.push(lines[first_row]);
    refused_at(
        &(with_dup.join("\n") + "\n"),
        with_dup.len(),
        &format!("given twice (first on line {})", first_row + 1),
    );
}

#[test]
fn cell_values_that_no_map_holds_are_refused() {
    let text = map_text();
    let lines: Vec<&str> = text.lines().collect();
    let row = lines.iter().position(|l| l.starts_with("ir,")).unwrap() + 1;
    let fields: Vec<&str> = lines[row].split(',').collect();
    let cases: [(usize, &str, &str); 6] = [
        (2, "NaN", "index"),
        (2, "1.5", "outside [0, 1]"),
        (7, "inf", "manipulability"),
        (8, "-0.001", "must not be negative"),
        (3, "NaN", "pitch range"),
        (5, "1e400", "yaw range"),
    ];
    for (field, value, words) in cases {
        let mut f = fields.clone();
        f[field] = value;
        let mut l = lines.clone();
        let joined = f.join(",");
        l[row] = &joined;
        refused_at(&(l.join("\n") + "\n"), row + 1, words);
    }
}

#[test]
fn a_spec_beyond_its_bounds_is_refused_before_any_work() {
    let arm = Arm::nominal();
    assert!(matches!(
        Map::compute(&arm, &spec(1e308)),
        Err(MapError::BadResolution(_))
    ));
    assert!(matches!(
        Map::compute(&arm, &spec(0.2)),
        Err(MapError::BadResolution(_))
    ));
    // An arm described with links of a metre each at 0.5 mm cells: refused for its cells
    // (it would need some 16 million), before any allocation.
    let mut big = arm.clone();
    big.geometry.l_cl1 = 1.0;
    big.geometry.l_cl2 = 0.5;
    big.geometry.l_cl3 = 0.5;
    big.geometry.l_cl4 = 0.5;
    big.geometry.l_pr = 0.5;
    match Map::compute(&big, &spec(0.0005)) {
        Err(e @ MapError::TooManyCells { .. }) => {
            assert!(e.to_string().contains("coarser resolution"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    let s = MapSpec {
        pitch_step_rad: 1e-320,
        ..spec(0.03)
    };
    assert!(matches!(
        Map::compute(&arm, &s),
        Err(MapError::BadPitchStep(_))
    ));
}
