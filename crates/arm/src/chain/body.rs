//! The links' bodies: one box per link, fixed in the link's frame, the solids the
//! collision checks and the animation use for a chain arm.
//!
//! A URDF's collision geometry is usually meshes, which the toolkit does not carry; every
//! link's `<inertial>` is numbers. So an imported link's box is its **inertia-equivalent
//! box**: the solid box of uniform density with the link's mass, centre of mass and
//! inertia tensor. Along the principal axes, with principal moments I₁, I₂, I₃ about the
//! centre of mass, a box of edges a₁, a₂, a₃ has I₁ = m(a₂² + a₃²)/12 and so on, so
//!
//! a_i² = 6 (I_j + I_k − I_i) / m = 6 (tr I − 2 I_i) / m.
//!
//! A hollow part (a printed shell around a servo) has more inertia for its mass than a
//! solid one of the same size, so its box comes out somewhat larger than the part: on the
//! safe side for a clearance check. A description may also give any box by hand.

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};

use super::fk::rpy_matrix;

/// The lightest link that has a body \[kg\]: a URDF gives frames with no part (the SO-101's
/// `gripper_frame_link`) a mass of 1e-9 kg and no inertia.
pub const MIN_BODY_MASS_KG: f64 = 1e-6;
/// The thinnest edge of a body \[m\]: an inertia that makes an edge thinner (a flat
/// plate, to rounding) gets this.
pub const MIN_BODY_EDGE_M: f64 = 1e-3;
/// The longest edge of a body \[m\].
pub const MAX_BODY_EDGE_M: f64 = 1.0;
/// The heaviest body \[kg\].
pub const MAX_BODY_MASS_KG: f64 = 100.0;
/// The lowest density an inertia-equivalent box may have \[kg/m³\]: the SO-101's and
/// SO-100's parts (printed shells with a servo) come out at 260–1140 kg/m³. A box
/// lighter than this is the sign of a placeholder inertia (the SO-100's base: 1 kg and
/// 0.01 kg·m² about every axis, a 245 mm cube of 68 kg/m³), not of a part.
pub const MIN_BODY_DENSITY_KG_M3: f64 = 150.0;

/// A link's body: a box fixed in the link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkBody {
    /// The link it belongs to (the base link, a joint's child, the tool link or the
    /// gripper's moving link).
    pub link: String,
    /// The link's mass \[kg\] (the box's inertia is the link's when it came from a URDF).
    pub mass_kg: f64,
    /// The box's centre in the link frame \[m\] (the centre of mass).
    pub xyz: [f64; 3],
    /// The box's orientation in the link frame (roll, pitch, yaw \[rad\]): its edges run
    /// along the rotated x, y, z axes.
    pub rpy: [f64; 3],
    /// The box's edge lengths along its x, y, z \[m\].
    pub size: [f64; 3],
}

/// Why a link's inertial gives no box.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InertialError {
    /// A number is NaN or infinite, or out of the description's bounds.
    #[error("{0}")]
    Number(String),
    /// The box is lighter than [`MIN_BODY_DENSITY_KG_M3`]: a placeholder inertia.
    #[error(
        "its URDF inertia ({mass_kg} kg) makes a box of {} × {} × {} mm and {density:.0} kg/m³, \
         lighter than any part ({MIN_BODY_DENSITY_KG_M3} kg/m³): a placeholder, left out",
        (size[0] * 1e3).round(), (size[1] * 1e3).round(), (size[2] * 1e3).round()
    )]
    Placeholder {
        /// The mass \[kg\].
        mass_kg: f64,
        /// The box's edges \[m\].
        size: [f64; 3],
        /// Its density \[kg/m³\].
        density: f64,
    },
    /// The tensor is not the inertia of any solid: a principal moment exceeds the sum of
    /// the other two (the triangle inequality), or the tensor is not positive.
    #[error(
        "its inertia is not a solid's: the principal moments {moments:?} kg·m² break \
         I_i ≤ I_j + I_k"
    )]
    NotASolid {
        /// The principal moments.
        moments: [f64; 3],
    },
}

impl LinkBody {
    /// The inertia-equivalent box of a link from its URDF `<inertial>`: `mass` \[kg\],
    /// the inertial frame's origin `xyz` \[m\] and `rpy` \[rad\] in the link frame, and
    /// the tensor `[ixx, ixy, ixz, iyy, iyz, izz]` \[kg·m²\] about the centre of mass in
    /// that frame. `None` for a frame with no part (a mass under [`MIN_BODY_MASS_KG`]).
    ///
    /// ```
    /// use arm::chain::LinkBody;
    /// // A 2 kg box of 0.3 × 0.2 × 0.1 m: Ixx = m(b² + c²)/12, ...
    /// let (m, a, b, c) = (2.0, 0.3, 0.2, 0.1);
    /// let i = |p: f64, q: f64| m * (p * p + q * q) / 12.0;
    /// let inertia = [i(b, c), 0.0, 0.0, i(a, c), 0.0, i(a, b)];
    /// let body = LinkBody::from_inertial("l", m, [0.0; 3], [0.0; 3], inertia).unwrap().unwrap();
    /// let mut size = body.size;
    /// size.sort_by(f64::total_cmp);
    /// for (got, want) in size.iter().zip([c, b, a]) {
    ///     assert!((got - want).abs() < 1e-12);
    /// }
    /// ```
    pub fn from_inertial(
        link: &str,
        mass: f64,
        xyz: [f64; 3],
        rpy: [f64; 3],
        inertia: [f64; 6],
    ) -> Result<Option<LinkBody>, InertialError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&[mass]) && finite(&xyz) && finite(&rpy) && finite(&inertia)) {
            return Err(InertialError::Number(format!(
                "its inertial has a number that is not finite (mass {mass:?}, xyz {xyz:?}, \
                 rpy {rpy:?}, inertia {inertia:?})"
            )));
        }
        if mass < MIN_BODY_MASS_KG {
            return Ok(None);
        }
        if mass > MAX_BODY_MASS_KG {
            return Err(InertialError::Number(format!(
                "its mass {mass:?} kg is over {MAX_BODY_MASS_KG} kg"
            )));
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = inertia;
        let local = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        // The tensor in the link frame, then its principal axes.
        let r = rpy_matrix(rpy);
        let tensor = r * local * r.transpose();
        let eigen = SymmetricEigen::new(tensor);
        // The smallest moment first: the longest edge is the box's x.
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
        let moments: [f64; 3] = order.map(|i| eigen.eigenvalues[i]);
        let trace: f64 = moments.iter().sum();
        // Rounding in the URDF's six digits: a deficit under a thousandth of the trace is
        // a flat plate, not an impossible body.
        let slack = 1e-3 * trace.abs();
        if moments[0] < -slack || moments.iter().any(|&i| trace - 2.0 * i < -slack) {
            return Err(InertialError::NotASolid { moments });
        }
        let size = moments.map(|i| {
            (6.0 * (trace - 2.0 * i).max(0.0) / mass)
                .sqrt()
                .max(MIN_BODY_EDGE_M)
        });
        let density = mass / size.iter().product::<f64>();
        if density < MIN_BODY_DENSITY_KG_M3 {
            return Err(InertialError::Placeholder {
                mass_kg: mass,
                size,
                density,
            });
        }
        if let Some(e) = size.iter().find(|&&e| e > MAX_BODY_EDGE_M) {
            return Err(InertialError::Number(format!(
                "its inertia makes a box edge of {e:.3} m, over {MAX_BODY_EDGE_M} m"
            )));
        }
        // The axes: each pointing to its larger positive component, right-handed.
        let mut axes = order.map(|i| eigen.eigenvectors.column(i).into_owned());
        for a in &mut axes[..2] {
            let k = a.iamax();
            if a[k] < 0.0 {
                *a = -*a;
            }
        }
        axes[2] = axes[0].cross(&axes[1]);
        let rotation = Matrix3::from_columns(&axes);
        let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(rotation).euler_angles();
        Ok(Some(LinkBody {
            link: link.to_string(),
            mass_kg: mass,
            xyz,
            rpy: [roll, pitch, yaw],
            size,
        }))
    }

    /// The box's rotation in the link frame.
    pub fn rotation(&self) -> Matrix3<f64> {
        rpy_matrix(self.rpy)
    }

    /// Half the edge lengths \[m\].
    pub fn half_extents(&self) -> Vector3<f64> {
        Vector3::from(self.size) / 2.0
    }

    /// The box's inertia tensor about its centre in the link frame \[kg·m²\] (uniform
    /// density): what a URDF export writes as the link's `<inertial>`.
    pub fn inertia(&self) -> Matrix3<f64> {
        let [a, b, c] = self.size.map(|e| e * e);
        let m = self.mass_kg / 12.0;
        let principal =
            Matrix3::from_diagonal(&Vector3::new(m * (b + c), m * (a + c), m * (a + b)));
        let r = self.rotation();
        r * principal * r.transpose()
    }

    /// The eight corners of the box in the link frame \[m\].
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        let (r, c, h) = (
            self.rotation(),
            Vector3::from(self.xyz),
            self.half_extents(),
        );
        std::array::from_fn(|i| {
            let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
            c + r * Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tensor_of(b: &LinkBody) -> [f64; 6] {
        let t = b.inertia();
        [
            t[(0, 0)],
            t[(0, 1)],
            t[(0, 2)],
            t[(1, 1)],
            t[(1, 2)],
            t[(2, 2)],
        ]
    }

    /// A turned, off-centre box gives its inertia back, and that inertia the same box
    /// (as a set of points: the same eight corners).
    #[test]
    fn a_box_round_trips_through_its_inertia() {
        let truth = LinkBody {
            link: "l".into(),
            mass_kg: 0.1,
            xyz: [0.01, -0.02, 0.03],
            rpy: [0.3, -0.7, 1.9],
            size: [0.12, 0.04, 0.025],
        };
        let back = LinkBody::from_inertial("l", 0.1, truth.xyz, [0.0; 3], tensor_of(&truth))
            .expect("finite numbers")
            .expect("a mass");
        let mut want: Vec<[f64; 3]> = truth.corners().map(Into::into).to_vec();
        let mut got: Vec<[f64; 3]> = back.corners().map(Into::into).to_vec();
        let key = |p: &[f64; 3]| {
            (p[0] * 1e6).round() as i64 * 1_000_000_000_000
                + (p[1] * 1e6).round() as i64 * 1_000_000
                + (p[2] * 1e6).round() as i64
        };
        want.sort_by_key(key);
        got.sort_by_key(key);
        for (a, b) in want.iter().zip(&got) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-9, "{a:?} vs {b:?}");
            }
        }
        let t = back.inertia();
        assert!((t - truth.inertia()).norm() < 1e-15);
    }

    /// The inertial's own frame (its rpy) turns the box with it.
    #[test]
    fn the_inertial_frame_turns_the_box() {
        let (m, a, b, c) = (1.0, 0.3, 0.2, 0.1);
        let i = |p: f64, q: f64| m * (p * p + q * q) / 12.0;
        let inertia = [i(b, c), 0.0, 0.0, i(a, c), 0.0, i(a, b)];
        // Turned a quarter about z: the 0.3 m edge runs along the link's y.
        let body = LinkBody::from_inertial(
            "l",
            m,
            [0.0; 3],
            [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            inertia,
        )
        .expect("a box")
        .expect("a box");
        let x = body.rotation() * Vector3::x() * body.size[0];
        assert!((body.size[0] - a).abs() < 1e-12);
        assert!((x.y.abs() - a).abs() < 1e-9 && x.x.abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn massless_frames_have_no_body_and_impossible_tensors_are_refused() {
        assert_eq!(
            LinkBody::from_inertial("f", 1e-9, [0.0; 3], [0.0; 3], [0.0; 6]),
            Ok(None)
        );
        // Izz above Ixx + Iyy: no solid has it.
        let bad = LinkBody::from_inertial(
            "l",
            1.0,
            [0.0; 3],
            [0.0; 3],
            [1e-4, 0.0, 0.0, 1e-4, 0.0, 5e-4],
        );
        assert!(
            matches!(bad, Err(InertialError::NotASolid { .. })),
            "{bad:?}"
        );
        for n in [f64::NAN, f64::INFINITY] {
            let e = LinkBody::from_inertial(
                "l",
                n,
                [0.0; 3],
                [0.0; 3],
                [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4],
            );
            assert!(matches!(e, Err(InertialError::Number(_))), "{e:?}");
        }
        // A 100 kg bar of 1.2 × 0.3 × 0.3 m: an edge over a metre.
        let e = LinkBody::from_inertial(
            "l",
            100.0,
            [0.0; 3],
            [0.0; 3],
            [1.5, 0.0, 0.0, 12.75, 0.0, 12.75],
        );
        assert!(matches!(e, Err(InertialError::Number(_))), "{e:?}");
        // The SO-100's base: 1 kg, 0.01 kg·m² about each axis.
        let e = LinkBody::from_inertial(
            "base",
            1.0,
            [0.0; 3],
            [0.0; 3],
            [0.01, 0.0, 0.0, 0.01, 0.0, 0.01],
        );
        match e {
            Err(InertialError::Placeholder { density, size, .. }) => {
                assert!((density - 68.04).abs() < 0.01, "{density}");
                assert!((size[0] - 0.06f64.sqrt()).abs() < 1e-12, "{size:?}");
            }
            other => panic!("{other:?}"),
        }
    }
}
