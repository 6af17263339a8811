//! A chain arm's solids: each link's box from its description ([`arm::chain::LinkBody`])
//! placed by the chain's forward kinematics, the one body model of a chain arm that the
//! animation draws and the checks use.

use arm::chain::{ChainAngles, ChainArm};
use nalgebra::{Rotation3, UnitQuaternion};

use crate::shape::Shape;

/// A solid of a chain arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodySolid {
    /// Which body: its index in [`ChainArm::bodies`].
    pub body: usize,
    /// Its shape and pose in the base frame.
    pub shape: Shape,
}

/// The solids of `arm` at the angles `q` \[rad\] with the gripper's joint at `jaw` \[rad\],
/// in the order of [`ChainArm::bodies`].
///
/// ```
/// let text = include_str!("../../../programs/arms/so101.toml");
/// let arm = arm::chain::ChainArm::from_toml_str(text, "so101.toml").unwrap();
/// let solids = collision::chain_solids(&arm, &arm.home_angles(), 0.0);
/// assert_eq!(solids.len(), arm.bodies().len());
/// ```
pub fn chain_solids(arm: &ChainArm, q: &ChainAngles, jaw: f64) -> Vec<BodySolid> {
    arm.body_boxes(q, jaw)
        .into_iter()
        .zip(arm.bodies())
        .enumerate()
        .map(|(body, ((r, centre), b))| BodySolid {
            body,
            shape: Shape::Box {
                centre,
                rotation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                    r,
                )),
                half_extents: b.half_extents(),
            },
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane_clearance;

    fn so101() -> ChainArm {
        let text = include_str!("../../../programs/arms/so101.toml");
        ChainArm::from_toml_str(text, "so101.toml").expect("the shipped description")
    }

    /// Each solid is its body's box: the shape's support along ±z gives the lowest and
    /// highest corners the arm computes, and the desk clearance of the solids is the
    /// arm's lowest point where a body is lowest.
    #[test]
    fn the_solids_are_the_descriptions_boxes_where_fk_puts_them() {
        let arm = so101();
        let mut q = arm.home_angles();
        for step in 0..40 {
            let s = f64::from(step) / 40.0;
            q[1] = -1.2 + 2.4 * s;
            q[2] = 1.4 - 2.0 * s;
            q[3] = -1.0 + 2.0 * s;
            q[4] = 3.0 * s;
            let jaw = s;
            let solids = chain_solids(&arm, &q, jaw);
            let boxes = arm.body_boxes(&q, jaw);
            for (solid, (r, c)) in solids.iter().zip(&boxes) {
                let b = &arm.bodies()[solid.body];
                let lowest = c.z
                    - (0..3)
                        .map(|k| r[(2, k)].abs() * b.half_extents()[k])
                        .sum::<f64>();
                let support = solid.shape.support(&-nalgebra::Vector3::z());
                assert!((support.z - lowest).abs() < 1e-12);
                assert!((solid.shape.centre() - c).norm() < 1e-15);
            }
            let (z, part) = arm.lowest_point(&q, jaw);
            if let arm::chain::LowestPart::Body(i) = part {
                let clear = plane_clearance(&solids[i].shape);
                assert!((clear - z).abs() < 1e-9, "{clear} vs {z}");
            }
        }
    }
}
