//! The weld job file (TOML): the seam, the wire, the torch direction and the motion.
//!
//! ```toml
//! name = "weld-line"
//!
//! [seam]                       # one of: line, polyline, arc, circle
//! kind = "line"
//! from = [0.22, -0.05, 0.0]    # [m], base frame
//! to = [0.22, 0.05, 0.0]
//! # polyline: points = [[x, y, z], ...]
//! # arc:      center, radius, normal (default [0, 0, 1]), from_deg, to_deg
//! # circle:   center, radius, normal, start_deg (default 0); travel counter-clockwise
//!
//! [wire]
//! stick_out_m = 0.03           # grip point (the tool point) → wire tip
//!
//! [torch]                      # the wire direction, grip → tip; either
//! direction = [0.3, 0.2, -1.0] # a fixed vector, or
//! # work_angle_deg = 70        # torch to surface, across the seam (90 = upright)
//! # travel_angle_deg = 10      # tilt along the travel, positive = push
//! # surface_normal = [0, 0, 1]
//! cone_deg = 0                 # allowed deviation from that direction
//!
//! [motion]
//! travel_speed_m_s = 0.005     # 0.0001 .. 0.5
//! approach_m = 0.03            # the tip comes in and leaves along the torch axis
//! joint_speed_fraction = 0.5   # of each servo's maximum, for the moves in the air
//! tolerance_m = 0.0005         # wire tip to seam between keyframes
//! sweep_step_deg = 1.0         # the paper's θ step (stage 1)
//! ```

use nalgebra::{Unit, UnitVector3, Vector3};
use serde::Deserialize;
use toml::Spanned;
use toml_input::{InputError, Source, Vec3};

use super::seam::Seam;

/// How the torch (wire) direction is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TorchSpec {
    /// The same direction at every seam point (grip → tip).
    Fixed(UnitVector3<f64>),
    /// Work and travel angles relative to the seam and the work surface.
    Angles {
        /// Angle between the torch and the surface in the plane across the seam \[rad\];
        /// π/2 is upright; below it the wire points to the right of the travel.
        work_rad: f64,
        /// Tilt along the travel direction \[rad\]; positive pushes (the tip leads).
        travel_rad: f64,
        /// The work surface's normal (pointing away from the work).
        surface_normal: UnitVector3<f64>,
    },
}

impl TorchSpec {
    /// The wire direction (grip → tip) where the seam runs along `tangent`.
    ///
    /// With t the travel direction, n the surface normal made ⊥ t and b = t × n (the
    /// right of the travel): d = sin(travel)·t + cos(travel)·(cos(work)·b − sin(work)·n).
    pub fn direction(&self, tangent: &UnitVector3<f64>) -> UnitVector3<f64> {
        match *self {
            TorchSpec::Fixed(d) => d,
            TorchSpec::Angles {
                work_rad,
                travel_rad,
                surface_normal,
            } => {
                let t = tangent.into_inner();
                let n0 = surface_normal.into_inner();
                let mut n = n0 - t * t.dot(&n0);
                if n.norm() < 1e-9 {
                    // Travel along the normal: any normal ⊥ t serves.
                    n = super::seam::plane_basis(tangent).0;
                }
                let n = n.normalize();
                let b = t.cross(&n);
                let (sw, cw) = work_rad.sin_cos();
                let (st, ct) = travel_rad.sin_cos();
                Unit::new_normalize(t * st + (b * cw - n * sw) * ct)
            }
        }
    }
}

/// A weld job.
#[derive(Debug, Clone, PartialEq)]
pub struct WeldJob {
    /// The job's name.
    pub name: String,
    /// The seam, in the base frame.
    pub seam: Seam,
    /// Grip point → wire tip \[m\].
    pub stick_out_m: f64,
    /// The torch direction.
    pub torch: TorchSpec,
    /// Allowed deviation of the wire from the torch direction \[rad\].
    pub cone_rad: f64,
    /// Wire-tip speed along the seam \[m/s\].
    pub travel_speed_m_s: f64,
    /// Length of the approach and retreat moves along the torch axis \[m\].
    pub approach_m: f64,
    /// Fraction of each servo's maximum speed for moves in the air, in (0, 1].
    pub joint_speed_fraction: f64,
    /// How far the wire tip may leave the seam between keyframes \[m\].
    pub tolerance_m: f64,
    /// The θ step of the paper's sweep \[rad\].
    pub sweep_step_rad: f64,
}

/// The largest seam coordinate or radius accepted \[m\] (the arm reaches half a metre).
pub const MAX_COORDINATE_M: f64 = 10.0;
/// Default travel speed \[m/s\].
pub const DEFAULT_TRAVEL_SPEED_M_S: f64 = 0.005;
/// Default approach and retreat length \[m\].
pub const DEFAULT_APPROACH_M: f64 = 0.03;
/// Default fraction of the servos' maximum speed in the air.
pub const DEFAULT_JOINT_SPEED_FRACTION: f64 = 0.5;
/// Default seam tolerance \[m\].
pub const DEFAULT_TOLERANCE_M: f64 = 0.0005;
/// Default sweep step \[deg\].
pub const DEFAULT_SWEEP_STEP_DEG: f64 = 1.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJob {
    name: Spanned<String>,
    seam: Spanned<RawSeam>,
    wire: RawWire,
    torch: Spanned<RawTorch>,
    #[serde(default)]
    motion: RawMotion,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSeam {
    kind: Spanned<String>,
    from: Option<Spanned<Vec3>>,
    to: Option<Spanned<Vec3>>,
    points: Option<Spanned<Vec<Vec3>>>,
    center: Option<Spanned<Vec3>>,
    radius: Option<Spanned<f64>>,
    normal: Option<Spanned<Vec3>>,
    from_deg: Option<Spanned<f64>>,
    to_deg: Option<Spanned<f64>>,
    start_deg: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWire {
    stick_out_m: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTorch {
    direction: Option<Spanned<Vec3>>,
    work_angle_deg: Option<Spanned<f64>>,
    travel_angle_deg: Option<Spanned<f64>>,
    surface_normal: Option<Spanned<Vec3>>,
    cone_deg: Option<Spanned<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMotion {
    travel_speed_m_s: Option<Spanned<f64>>,
    approach_m: Option<Spanned<f64>>,
    joint_speed_fraction: Option<Spanned<f64>>,
    tolerance_m: Option<Spanned<f64>>,
    sweep_step_deg: Option<Spanned<f64>>,
}

/// Checks over a source file, each fault located at its key.
struct Checker<'a> {
    src: Source<'a>,
}

impl Checker<'_> {
    fn point(&self, key: &str, v: &Spanned<Vec3>) -> Result<Vector3<f64>, InputError> {
        let p = &v.get_ref().0;
        if p.iter()
            .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE_M)
        {
            Ok(Vector3::from(*p))
        } else {
            Err(self.src.error_at(
                key,
                v,
                format!("coordinates must be finite and within ±{MAX_COORDINATE_M} m"),
            ))
        }
    }

    fn direction(&self, key: &str, v: &Spanned<Vec3>) -> Result<UnitVector3<f64>, InputError> {
        let d = self.point(key, v)?;
        if d.norm() < 1e-9 {
            return Err(self.src.error_at(key, v, "must not be the zero vector"));
        }
        Ok(Unit::new_normalize(d))
    }

    fn required<'v, T>(
        &self,
        key: &str,
        v: &'v Option<Spanned<T>>,
        at: &Spanned<RawSeam>,
        kind: &str,
    ) -> Result<&'v Spanned<T>, InputError> {
        v.as_ref().ok_or_else(|| {
            self.src
                .error_at(key, at, format!("a {kind} seam needs `{key}`"))
        })
    }

    fn seam(&self, raw: &Spanned<RawSeam>) -> Result<Seam, InputError> {
        let r = raw.get_ref();
        let kind = r.kind.get_ref().as_str();
        let allowed: &[&str] = match kind {
            "line" => &["from", "to"],
            "polyline" => &["points"],
            "arc" => &["center", "radius", "normal", "from_deg", "to_deg"],
            "circle" => &["center", "radius", "normal", "start_deg"],
            other => {
                return Err(self.src.error_at(
                    "seam.kind",
                    &r.kind,
                    format!("must be line, polyline, arc or circle, got {other:?}"),
                ));
            }
        };
        let present = [
            ("from", r.from.is_some()),
            ("to", r.to.is_some()),
            ("points", r.points.is_some()),
            ("center", r.center.is_some()),
            ("radius", r.radius.is_some()),
            ("normal", r.normal.is_some()),
            ("from_deg", r.from_deg.is_some()),
            ("to_deg", r.to_deg.is_some()),
            ("start_deg", r.start_deg.is_some()),
        ];
        if let Some((k, _)) = present.iter().find(|(k, p)| *p && !allowed.contains(k)) {
            return Err(self.src.error_at(
                &format!("seam.{k}"),
                raw,
                format!(
                    "`{k}` does not belong to a {kind} seam (it takes {})",
                    allowed.join(", ")
                ),
            ));
        }
        let degenerate = |what: &str| self.src.error_at("seam", raw, what.to_string());
        match kind {
            "line" | "polyline" => {
                let points = if kind == "line" {
                    let from = self.required("from", &r.from, raw, kind)?;
                    let to = self.required("to", &r.to, raw, kind)?;
                    vec![self.point("seam.from", from)?, self.point("seam.to", to)?]
                } else {
                    let pts = self.required("points", &r.points, raw, kind)?;
                    let mut out = Vec::new();
                    for Vec3(p) in pts.get_ref() {
                        if !p
                            .iter()
                            .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE_M)
                        {
                            return Err(self.src.error_at(
                                "seam.points",
                                pts,
                                format!(
                                    "coordinates must be finite and within ±{MAX_COORDINATE_M} m"
                                ),
                            ));
                        }
                        out.push(Vector3::from(*p));
                    }
                    out
                };
                Seam::polyline(points).ok_or_else(|| {
                    degenerate("needs at least two points, each distinct from the one before")
                })
            }
            _ => {
                let center = self.point(
                    "seam.center",
                    self.required("center", &r.center, raw, kind)?,
                )?;
                let radius = self.src.number(
                    "seam.radius",
                    self.required("radius", &r.radius, raw, kind)?,
                    |x| x > 0.0 && x <= MAX_COORDINATE_M,
                    &format!("positive and at most {MAX_COORDINATE_M} m"),
                )?;
                let normal = match &r.normal {
                    Some(n) => self.direction("seam.normal", n)?,
                    None => Vector3::z_axis(),
                };
                let seam = if kind == "arc" {
                    let any = |x: f64| x.abs() <= 3600.0;
                    let from = self.src.number(
                        "seam.from_deg",
                        self.required("from_deg", &r.from_deg, raw, kind)?,
                        any,
                        "an angle within ±3600°",
                    )?;
                    let to = self.src.number(
                        "seam.to_deg",
                        self.required("to_deg", &r.to_deg, raw, kind)?,
                        any,
                        "an angle within ±3600°",
                    )?;
                    Seam::arc(center, radius, &normal, from.to_radians(), to.to_radians())
                } else {
                    let start = self.src.optional_number(
                        "seam.start_deg",
                        &r.start_deg,
                        0.0,
                        |x| x.abs() <= 3600.0,
                        "an angle within ±3600°",
                    )?;
                    Seam::circle(center, radius, &normal, start.to_radians())
                };
                seam.ok_or_else(|| degenerate("the arc has no length (from_deg = to_deg)"))
            }
        }
    }

    fn torch(&self, raw: &Spanned<RawTorch>) -> Result<(TorchSpec, f64), InputError> {
        let t = raw.get_ref();
        let cone = self.src.optional_number(
            "torch.cone_deg",
            &t.cone_deg,
            0.0,
            |x| (0.0..=45.0).contains(&x),
            "in [0, 45]°",
        )?;
        let angles = t.work_angle_deg.is_some() || t.travel_angle_deg.is_some();
        let spec = match (&t.direction, angles) {
            (Some(d), false) => {
                if t.surface_normal.is_some() {
                    return Err(self.src.error_at(
                        "torch.surface_normal",
                        raw,
                        "belongs to work and travel angles, not to a fixed direction",
                    ));
                }
                TorchSpec::Fixed(self.direction("torch.direction", d)?)
            }
            (Some(_), true) => {
                return Err(self.src.error_at(
                    "torch",
                    raw,
                    "give either `direction` or work and travel angles, not both",
                ));
            }
            (None, true) => {
                let work = self.src.optional_number(
                    "torch.work_angle_deg",
                    &t.work_angle_deg,
                    90.0,
                    |x| x > 0.0 && x < 180.0,
                    "in (0, 180)°",
                )?;
                let travel = self.src.optional_number(
                    "torch.travel_angle_deg",
                    &t.travel_angle_deg,
                    0.0,
                    |x| x.abs() < 90.0,
                    "in (−90, 90)°",
                )?;
                let normal = match &t.surface_normal {
                    Some(n) => self.direction("torch.surface_normal", n)?,
                    None => Vector3::z_axis(),
                };
                TorchSpec::Angles {
                    work_rad: work.to_radians(),
                    travel_rad: travel.to_radians(),
                    surface_normal: normal,
                }
            }
            (None, false) => {
                return Err(self.src.error_at(
                    "torch",
                    raw,
                    "needs `direction` or `work_angle_deg`/`travel_angle_deg`",
                ));
            }
        };
        Ok((spec, cone.to_radians()))
    }
}

impl WeldJob {
    /// Parses and checks a weld job; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<WeldJob, InputError> {
        let c = Checker {
            src: Source::new(text, file),
        };
        let raw: RawJob = c.src.deserialize()?;
        if let Some(why) = toml_input::bad_name(raw.name.get_ref()) {
            return Err(c.src.error_at("name", &raw.name, why));
        }
        let seam = c.seam(&raw.seam)?;
        let stick_out_m = c.src.number(
            "wire.stick_out_m",
            &raw.wire.stick_out_m,
            |x| (0.0..=0.2).contains(&x),
            "in [0, 0.2] m",
        )?;
        let (torch, cone_rad) = c.torch(&raw.torch)?;
        let m = &raw.motion;
        let travel_speed_m_s = c.src.optional_number(
            "motion.travel_speed_m_s",
            &m.travel_speed_m_s,
            DEFAULT_TRAVEL_SPEED_M_S,
            |x| (1e-4..=0.5).contains(&x),
            "in [0.0001, 0.5] m/s",
        )?;
        let approach_m = c.src.optional_number(
            "motion.approach_m",
            &m.approach_m,
            DEFAULT_APPROACH_M,
            |x| (0.0..=0.2).contains(&x),
            "in [0, 0.2] m",
        )?;
        let joint_speed_fraction = c.src.optional_number(
            "motion.joint_speed_fraction",
            &m.joint_speed_fraction,
            DEFAULT_JOINT_SPEED_FRACTION,
            |x| (0.01..=1.0).contains(&x),
            "in [0.01, 1]",
        )?;
        let tolerance_m = c.src.optional_number(
            "motion.tolerance_m",
            &m.tolerance_m,
            DEFAULT_TOLERANCE_M,
            |x| (1e-5..=0.05).contains(&x),
            "in [1e-5, 0.05] m",
        )?;
        let sweep_step_deg = c.src.optional_number(
            "motion.sweep_step_deg",
            &m.sweep_step_deg,
            DEFAULT_SWEEP_STEP_DEG,
            |x| (0.01..=30.0).contains(&x),
            "in [0.01, 30]°",
        )?;
        Ok(WeldJob {
            name: raw.name.into_inner(),
            seam,
            stick_out_m,
            torch,
            cone_rad,
            travel_speed_m_s,
            approach_m,
            joint_speed_fraction,
            tolerance_m,
            sweep_step_rad: sweep_step_deg.to_radians(),
        })
    }

    /// The wire direction at arc length `s` of the seam.
    pub fn torch_at(&self, s: f64) -> UnitVector3<f64> {
        self.torch.direction(&self.seam.tangent(s))
    }
}

/// Whether the TOML `text` is a weld job rather than a pick-and-place task: it has a
/// `seam` table (what `limits --check` and `limits --keep` go by).
pub fn is_weld_job(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("seam"))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure
    use super::*;

    const LINE: &str = r#"
name = "w"
[seam]
kind = "line"
from = [0.22, -0.05, 0.0]
to = [0.22, 0.05, 0.0]
[wire]
stick_out_m = 0.03
[torch]
direction = [0.3, 0.2, -1.0]
"#;

    #[test]
    fn a_line_job_with_defaults() {
        let j = WeldJob::from_toml_str(LINE, "w.toml").unwrap();
        assert!((j.seam.length() - 0.1).abs() < 1e-15);
        assert_eq!(j.cone_rad, 0.0);
        assert_eq!(j.tolerance_m, DEFAULT_TOLERANCE_M);
        let d = j.torch_at(0.05).into_inner();
        assert!((d - Vector3::new(0.3, 0.2, -1.0).normalize()).norm() < 1e-15);
    }

    #[test]
    fn work_and_travel_angles() {
        let spec = TorchSpec::Angles {
            work_rad: 90f64.to_radians(),
            travel_rad: 0.0,
            surface_normal: Vector3::z_axis(),
        };
        let d = spec.direction(&Vector3::x_axis()).into_inner();
        assert!((d + Vector3::z()).norm() < 1e-15, "upright: straight down");
        let push = TorchSpec::Angles {
            work_rad: 90f64.to_radians(),
            travel_rad: 20f64.to_radians(),
            surface_normal: Vector3::z_axis(),
        };
        let d = push.direction(&Vector3::x_axis()).into_inner();
        assert!(
            (d.x - 20f64.to_radians().sin()).abs() < 1e-15,
            "the tip leads"
        );
        let lean = TorchSpec::Angles {
            work_rad: 60f64.to_radians(),
            travel_rad: 0.0,
            surface_normal: Vector3::z_axis(),
        };
        let d = lean.direction(&Vector3::x_axis()).into_inner();
        // Travelling along +x with z up, the right is −y.
        assert!((d - Vector3::new(0.0, -0.5, -(0.75f64.sqrt()))).norm() < 1e-15);
    }

    fn err(text: &str) -> String {
        WeldJob::from_toml_str(text, "job.toml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn faults_name_the_file_line_and_key() {
        let e = err(&LINE.replace("kind = \"line\"", "kind = \"spline\""));
        assert!(
            e.contains("job.toml") && e.contains("seam.kind") && e.contains("spline"),
            "{e}"
        );
        let e = err(&LINE.replace("stick_out_m = 0.03", "stick_out_m = -0.03"));
        assert!(e.contains("wire.stick_out_m") && e.contains(":8"), "{e}");
        let e = err(&LINE.replace(
            "direction = [0.3, 0.2, -1.0]",
            "direction = [0.0, 0.0, 0.0]",
        ));
        assert!(e.contains("torch.direction") && e.contains("zero"), "{e}");
        let e = err(&LINE.replace("to = [0.22, 0.05, 0.0]", "to = [0.22, -0.05, 0.0]"));
        assert!(e.contains("seam") && e.contains("distinct"), "{e}");
        let e = err(&LINE.replace("to = [0.22, 0.05, 0.0]", "radius = 0.1"));
        assert!(
            e.contains("seam.radius") && e.contains("does not belong"),
            "{e}"
        );
        let e = err(&LINE.replace(
            "direction = [0.3, 0.2, -1.0]",
            "direction = [0.3, 0.2, -1.0]\nwork_angle_deg = 45",
        ));
        assert!(e.contains("not both"), "{e}");
        let e = err(&format!("{LINE}cone_deg = 60\n"));
        assert!(e.contains("torch.cone_deg"), "{e}");
        let e = err(&format!("{LINE}[motion]\ntolerance_m = 0\n"));
        assert!(e.contains("motion.tolerance_m"), "{e}");
        let e = err(&format!("{LINE}[motion]\nspeed = 1\n"));
        assert!(e.contains("speed"), "{e}");
        let e = err(&format!("{LINE}[motion]\ntravel_speed_m_s = 1e-12\n"));
        assert!(
            e.contains("motion.travel_speed_m_s") && e.contains("0.0001"),
            "{e}"
        );
        let e = err(&LINE.replace("from = [0.22, -0.05, 0.0]", "from = [0.22, -1e6, 0.0]"));
        assert!(e.contains("seam.from") && e.contains("10 m"), "{e}");
        for name in ["../up", "/tmp/x", "a\nb", ".."] {
            let e = err(&LINE.replace("name = \"w\"", &format!("name = {name:?}")));
            assert!(
                e.contains("job.toml:2") && e.contains("name"),
                "{name:?}: {e}"
            );
        }
    }

    #[test]
    fn arcs_and_circles() {
        let arc = r#"
name = "a"
[seam]
kind = "arc"
center = [0.25, 0.0, 0.02]
radius = 0.03
from_deg = -90
to_deg = 90
[wire]
stick_out_m = 0.02
[torch]
work_angle_deg = 75
travel_angle_deg = 10
cone_deg = 5
"#;
        let j = WeldJob::from_toml_str(arc, "a.toml").unwrap();
        assert!((j.seam.length() - 0.03 * std::f64::consts::PI).abs() < 1e-15);
        assert!((j.cone_rad - 5f64.to_radians()).abs() < 1e-15);
        let circle = arc
            .replace("kind = \"arc\"", "kind = \"circle\"")
            .replace("from_deg = -90\nto_deg = 90\n", "");
        let j = WeldJob::from_toml_str(&circle, "c.toml").unwrap();
        assert!((j.seam.length() - 0.06 * std::f64::consts::PI).abs() < 1e-15);
        let e = err(&arc.replace("radius = 0.03\n", ""));
        assert!(e.contains("radius"), "{e}");
    }
}
