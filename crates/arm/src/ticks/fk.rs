//! Forward kinematics of integer tick vectors from a table of each joint's (sin, cos) at
//! every tick: what a search over the tick lattice evaluates millions of times.

use nalgebra::Vector3;

use crate::{Arm, JOINT_COUNT};

/// Each joint's (sin, cos) at every tick 0..=255 of `arm`, for FK of tick vectors.
pub struct TickFk<'a> {
    arm: &'a Arm,
    trig: Box<[[(f64, f64); 256]; JOINT_COUNT]>,
}

impl<'a> TickFk<'a> {
    /// The table of `arm`.
    pub fn new(arm: &'a Arm) -> TickFk<'a> {
        let mut trig = Box::new([[(0.0, 0.0); 256]; JOINT_COUNT]);
        for (j, row) in trig.iter_mut().enumerate() {
            for (t, v) in row.iter_mut().enumerate() {
                *v = arm.joints[j].angle(t as f64).sin_cos();
            }
        }
        TickFk { arm, trig }
    }

    /// The arm the table is of.
    pub fn arm(&self) -> &'a Arm {
        self.arm
    }

    /// The point `stick_out_m` along x_T from the tool point (a wire tip) and x_T, in
    /// the base frame, for the ticks of servos 1–5 (as [`Arm::tip_and_wire`] of their
    /// angles, to rounding).
    pub fn tip_and_wire(
        &self,
        ticks: &[u8; JOINT_COUNT],
        stick_out_m: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let t = |j: usize| self.trig[j][usize::from(ticks[j])];
        let ((s2, c2), (s3, c3)) = (t(1), t(2));
        let t23 = (s2 * c3 + c2 * s3, c2 * c3 - s2 * s3);
        let c = self.arm.chain_trig(t(0), (s2, c2), t23, t(3), t(4));
        (c.tool + c.tool_x * stick_out_m, c.tool_x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_gives_the_fk_of_the_angles() {
        let arm = Arm::nominal();
        let fk = TickFk::new(&arm);
        let mut x = 7u32;
        for _ in 0..500 {
            let ticks: [u8; JOINT_COUNT] = std::array::from_fn(|_| {
                x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                (x >> 16) as u8
            });
            let (tip, wire) = fk.tip_and_wire(&ticks, 0.03);
            let (tip2, wire2) = arm.tip_and_wire(&arm.angles_from_ticks(&ticks), 0.03);
            assert!((tip - tip2).norm() < 1e-12, "{ticks:?}");
            assert!((wire - wire2).norm() < 1e-12, "{ticks:?}");
        }
    }
}
