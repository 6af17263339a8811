//! The map file (text, version 2; version 1 still read): documented, versioned, and exact.
//!
//! ```text
//! # pioneer-arm reach map v2
//! # arm: Pioneer Arm (nominal)
//! # arm-hash: fnv1a64:…
//! # resolution-m: 0.005
//! # directions: 500
//! # pitch-step-rad: 0.03490658503988659
//! # mounting-plane: true
//! # box: x0,y0,z0,x1,y1,z1            (one line per box obstacle) [m]
//! # grid: r0,z0,nr,nz                 (centre of the first cell [m], columns, rows)
//! # yaw-limits-rad: lo,hi
//! # evaluations: N
//! ir,iz,index,pitch_min_rad,pitch_max_rad,yaw_min_rad,yaw_max_rad,manipulability,tick_error_m,behind_index,behind_pitch_min_rad,behind_pitch_max_rad,behind_manipulability,behind_tick_error_m
//! ```
//! One row per cell that holds anything (the others are unreachable); empty fields for a missing
//! pitch range. Numbers are written in their shortest exact form, so a map read back is
//! equal to the map written, and the same map gives the same bytes.
//!
//! Version 2 adds the last five columns, for the point behind the yaw axis
//! ([`super::Behind`]); version 1 (first line `# pioneer-arm reach map v1`) has the first
//! nine. Maps are written in version 2; version 1 files are still read, as maps without the
//! half-plane behind the axis ([`Map::behind`] false), and written back as version 1.

use std::fmt::Write;

use std::f64::consts::TAU;

use super::map::{Behind, Cell, Map, MapError, MapSpec};
use super::obstacles::{BoxObstacle, Obstacles};

/// The first line of a map file (version 2).
pub const MAGIC: &str = "# pioneer-arm reach map v2";
/// The first line of a version 1 map file (no columns for the point behind the yaw axis).
const MAGIC_V1: &str = "# pioneer-arm reach map v1";
const HEADER_V1: &str =
    "ir,iz,index,pitch_min_rad,pitch_max_rad,yaw_min_rad,yaw_max_rad,manipulability,tick_error_m";
const HEADER: &str = "ir,iz,index,pitch_min_rad,pitch_max_rad,yaw_min_rad,yaw_max_rad,manipulability,tick_error_m,behind_index,behind_pitch_min_rad,behind_pitch_max_rad,behind_manipulability,behind_tick_error_m";

/// Why a map file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {reason}")]
pub struct MapFileError {
    /// The file.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

fn num(x: f64) -> String {
    format!("{x:?}")
}

impl Map {
    /// The file text; `arm_name` and `arm_hash` identify the arm it was computed for.
    pub fn to_text(&self, arm_name: &str, arm_hash: &str) -> String {
        let mut out = String::new();
        let s = &self.spec;
        let _ = writeln!(out, "{}", if self.behind { MAGIC } else { MAGIC_V1 });
        let _ = writeln!(out, "# arm: {}", arm_name.replace('\n', " "));
        let _ = writeln!(out, "# arm-hash: {arm_hash}");
        let _ = writeln!(out, "# resolution-m: {}", num(s.resolution_m));
        let _ = writeln!(out, "# directions: {}", s.directions);
        let _ = writeln!(out, "# pitch-step-rad: {}", num(s.pitch_step_rad));
        let _ = writeln!(out, "# mounting-plane: {}", s.obstacles.mounting_plane);
        for b in &s.obstacles.boxes {
            let v: Vec<String> = b.min.iter().chain(&b.max).map(|x| num(*x)).collect();
            let _ = writeln!(out, "# box: {}", v.join(","));
        }
        let _ = writeln!(
            out,
            "# grid: {},{},{},{}",
            num(self.r0_m),
            num(self.z0_m),
            self.nr,
            self.nz
        );
        let _ = writeln!(
            out,
            "# yaw-limits-rad: {},{}",
            num(self.yaw_limits.0),
            num(self.yaw_limits.1)
        );
        let _ = writeln!(out, "# evaluations: {}", self.evaluations);
        let _ = writeln!(out, "{}", if self.behind { HEADER } else { HEADER_V1 });
        for iz in 0..self.nz {
            for ir in 0..self.nr {
                let c = &self.cells[iz * self.nr + ir];
                if *c == Cell::default() {
                    continue;
                }
                let pair = |p: Option<(f64, f64)>| {
                    p.map_or((String::new(), String::new()), |(a, b)| (num(a), num(b)))
                };
                let (p0, p1) = pair(c.pitch_range);
                let (y0, y1) = pair(c.yaw_range);
                let _ = write!(
                    out,
                    "{ir},{iz},{},{p0},{p1},{y0},{y1},{},{}",
                    num(c.index),
                    num(c.manipulability),
                    num(c.tick_error_m)
                );
                if self.behind {
                    let b = &c.behind;
                    let (b0, b1) = pair(b.pitch_range);
                    let _ = write!(
                        out,
                        ",{},{b0},{b1},{},{}",
                        num(b.index),
                        num(b.manipulability),
                        num(b.tick_error_m)
                    );
                }
                let _ = writeln!(out);
            }
        }
        out
    }

    /// Reads a map file; returns the map and the arm hash it names.
    pub fn from_text(text: &str, file: &str) -> Result<(Map, String), MapFileError> {
        let err = |line: usize, reason: String| MapFileError {
            file: file.to_string(),
            line,
            reason,
        };
        let mut lines = text.lines().enumerate();
        let behind = match lines.next() {
            Some((_, l)) if l.trim_end() == MAGIC => true,
            Some((_, l)) if l.trim_end() == MAGIC_V1 => false,
            _ => {
                return Err(err(
                    1,
                    format!("not a map file: the first line must be {MAGIC:?} (or {MAGIC_V1:?})"),
                ));
            }
        };
        let (header, fields) = if behind { (HEADER, 14) } else { (HEADER_V1, 9) };
        let mut meta = std::collections::BTreeMap::new();
        let mut boxes = Vec::new();
        let mut header_seen = false;
        let mut rows = Vec::new();
        for (i, l) in lines {
            let n = i + 1;
            if let Some(m) = l.strip_prefix('#') {
                let (k, v) = m
                    .split_once(':')
                    .ok_or_else(|| err(n, "a metadata line must read `# key: value`".into()))?;
                let (k, v) = (k.trim(), v.trim());
                if k == "box" {
                    let v: Result<Vec<f64>, _> =
                        v.split(',').map(|x| x.trim().parse::<f64>()).collect();
                    match v {
                        Ok(v)
                            if v.len() == 6
                                && v.iter().all(|x| x.is_finite())
                                && (0..3).all(|i| v[i] < v[i + 3]) =>
                        {
                            boxes.push(BoxObstacle {
                                min: [v[0], v[1], v[2]],
                                max: [v[3], v[4], v[5]],
                            })
                        }
                        _ => {
                            return Err(err(
                                n,
                                "a box needs six finite numbers x0,y0,z0,x1,y1,z1 with x0 < x1, y0 < y1, z0 < z1".into(),
                            ));
                        }
                    }
                } else if let Some((first, _)) = meta.insert(k.to_string(), (n, v.to_string())) {
                    return Err(err(
                        n,
                        format!("the metadata `{k}` is given twice (first on line {first})"),
                    ));
                }
            } else if !header_seen {
                if l.trim_end() != header {
                    return Err(err(n, format!("the header must be {header:?}")));
                }
                header_seen = true;
            } else if !l.trim().is_empty() {
                rows.push((n, l));
            }
        }
        let get = |k: &str| {
            meta.get(k)
                .map(|(_, v)| v.as_str())
                .ok_or_else(|| err(1, format!("the metadata `{k}` is missing")))
        };
        let parse_f = |k: &str| -> Result<f64, MapFileError> {
            let v = get(k)?;
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(meta[k].0, format!("`{k}`: {v:?} is not a finite number")))
        };
        // A finite number of a field, or an error naming it.
        let finite = |line: usize, what: &str, s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(line, format!("{what}: {s:?} is not a finite number")))
        };
        let grid: Vec<&str> = get("grid")?.split(',').map(str::trim).collect();
        let gl = meta["grid"].0;
        if grid.len() != 4 {
            return Err(err(gl, "`grid` needs r0,z0,nr,nz".into()));
        }
        let r0 = finite(gl, "`grid` r0", grid[0])?;
        let z0 = finite(gl, "`grid` z0", grid[1])?;
        let nr = grid[2]
            .parse::<usize>()
            .map_err(|_| err(gl, "bad nr".into()))?;
        let nz = grid[3]
            .parse::<usize>()
            .map_err(|_| err(gl, "bad nz".into()))?;
        if nr == 0 || nz == 0 || nr as f64 * nz as f64 > super::map::MAX_CELLS {
            return Err(err(
                gl,
                format!("a grid of {nr} × {nz} cells is not plausible"),
            ));
        }
        let yaw: Vec<&str> = get("yaw-limits-rad")?.split(',').map(str::trim).collect();
        let yl = meta["yaw-limits-rad"].0;
        let yaw_limits = match yaw.as_slice() {
            [a, b] => (
                finite(yl, "`yaw-limits-rad` lo", a)?,
                finite(yl, "`yaw-limits-rad` hi", b)?,
            ),
            _ => return Err(err(yl, "`yaw-limits-rad` needs lo,hi".into())),
        };
        if !(yaw_limits.0 < yaw_limits.1 && yaw_limits.0 >= -TAU && yaw_limits.1 <= TAU) {
            return Err(err(
                yl,
                format!(
                    "`yaw-limits-rad` must be lo < hi within ±2π, got {},{}",
                    yaw_limits.0, yaw_limits.1
                ),
            ));
        }
        let mounting_plane = match get("mounting-plane")? {
            "true" => true,
            "false" => false,
            other => {
                return Err(err(
                    meta["mounting-plane"].0,
                    format!("`mounting-plane` must be true or false, got {other:?}"),
                ));
            }
        };
        let spec = MapSpec {
            resolution_m: parse_f("resolution-m")?,
            directions: get("directions")?
                .parse()
                .map_err(|_| err(meta["directions"].0, "bad directions".into()))?,
            pitch_step_rad: parse_f("pitch-step-rad")?,
            obstacles: Obstacles {
                mounting_plane,
                boxes,
            },
        };
        if let Err(e) = spec.check() {
            let key = match e {
                MapError::NoDirections(_) => "directions",
                MapError::BadPitchStep(_) => "pitch-step-rad",
                _ => "resolution-m",
            };
            return Err(err(meta[key].0, e.to_string()));
        }
        let evaluations = get("evaluations")?
            .parse()
            .map_err(|_| err(meta["evaluations"].0, "bad evaluations".into()))?;
        let mut cells = vec![Cell::default(); nr * nz];
        let mut row_of = vec![0usize; nr * nz];
        for (n, l) in rows {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != fields {
                return Err(err(
                    n,
                    format!("expected {fields} fields, found {}", f.len()),
                ));
            }
            let idx = |s: &str, what: &str| {
                s.trim()
                    .parse::<usize>()
                    .map_err(|_| err(n, format!("{what}: {s:?} is not a cell index")))
            };
            let (ir, iz) = (idx(f[0], "ir")?, idx(f[1], "iz")?);
            if ir >= nr || iz >= nz {
                return Err(err(
                    n,
                    format!("cell ({ir}, {iz}) is outside the {nr} × {nz} grid"),
                ));
            }
            if row_of[iz * nr + ir] != 0 {
                return Err(err(
                    n,
                    format!(
                        "cell ({ir}, {iz}) is given twice (first on line {})",
                        row_of[iz * nr + ir]
                    ),
                ));
            }
            row_of[iz * nr + ir] = n;
            let x = |s: &str, what: &str| finite(n, what, s);
            let opt = |a: &str, b: &str, what: &str| -> Result<Option<(f64, f64)>, MapFileError> {
                if a.trim().is_empty() && b.trim().is_empty() {
                    return Ok(None);
                }
                let (lo, hi) = (x(a, what)?, x(b, what)?);
                if lo > hi {
                    return Err(err(n, format!("{what}: {lo} > {hi}")));
                }
                Ok(Some((lo, hi)))
            };
            // The index, manipulability and tick error in fields `at`, checked.
            let numbers = |at: [usize; 3], what: &str| -> Result<(f64, f64, f64), MapFileError> {
                let index = x(f[at[0]], &format!("{what}index"))?;
                if !(0.0..=1.0).contains(&index) {
                    return Err(err(n, format!("{what}index {index} is outside [0, 1]")));
                }
                let manipulability = x(f[at[1]], &format!("{what}manipulability"))?;
                let tick_error_m = x(f[at[2]], &format!("{what}tick_error_m"))?;
                if manipulability < 0.0 || tick_error_m < 0.0 {
                    return Err(err(
                        n,
                        format!("{what}manipulability and {what}tick_error_m must not be negative"),
                    ));
                }
                Ok((index, manipulability, tick_error_m))
            };
            let (index, manipulability, tick_error_m) = numbers([2, 7, 8], "")?;
            let pitch_range = opt(f[3], f[4], "pitch range")?;
            let yaw_range = opt(f[5], f[6], "yaw range")?;
            let behind_cell = if behind {
                let (index, manipulability, tick_error_m) = numbers([9, 12, 13], "behind_")?;
                Behind {
                    index,
                    pitch_range: opt(f[10], f[11], "behind pitch range")?,
                    manipulability,
                    tick_error_m,
                }
            } else {
                Behind::default()
            };
            cells[iz * nr + ir] = Cell {
                index,
                pitch_range,
                yaw_range,
                manipulability,
                tick_error_m,
                behind: behind_cell,
            };
        }
        let hash = get("arm-hash")?.to_string();
        Ok((
            Map {
                spec,
                r0_m: r0,
                z0_m: z0,
                nr,
                nz,
                cells,
                yaw_limits,
                evaluations,
                behind,
            },
            hash,
        ))
    }
}
