//! The orders the objects may be moved in: every permutation that respects the stack.
//!
//! Object `a` must come before `b` when `b` is set on top of `a` (its place lies above
//! `a`'s place, their footprints overlapping), when `b` is set where `a` stands at the
//! start (`a` must leave first), or when `a` stands on top of `b` at the start.

use super::task::{Object, Task};

/// The order the objects are moved in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Order {
    /// As the task file lists them.
    #[default]
    File,
    /// The feasible order with the shortest program, among those the stack allows: proved
    /// so up to [`super::MAX_EXACT`] objects, a heuristic beyond (see [`super::shortest`]).
    Auto,
}

/// Whether the cubes of `a` at `pa` and `b` at `pb` overlap in plan view.
fn footprints_overlap(a: &Object, pa: &[f64; 3], b: &Object, pb: &[f64; 3]) -> bool {
    let half = (a.width_m + b.width_m) / 2.0;
    (pa[0] - pb[0]).abs() < half && (pa[1] - pb[1]).abs() < half
}

/// Whether object `a` must be moved before object `b`.
pub fn must_precede(a: &Object, b: &Object) -> bool {
    let half = (a.width_m + b.width_m) / 2.0;
    // b is stacked on a.
    (footprints_overlap(a, &a.place, b, &b.place) && b.place[2] > a.place[2])
        // b is set where a stands.
        || (footprints_overlap(b, &b.place, a, &a.pick) && (b.place[2] - a.pick[2]).abs() < half)
        // a stands on b at the start.
        || (footprints_overlap(a, &a.pick, b, &b.pick) && a.pick[2] > b.pick[2])
}

/// The orders (as indices into `task.objects`) that respect [`must_precede`], in
/// lexicographic order (the file's order first when it is allowed). All of them: up to
/// n! for n objects, so this is for comparisons on small tasks; the planner searches
/// with [`super::shortest`].
pub fn orders(task: &Task) -> Vec<Vec<usize>> {
    let n = task.objects.len();
    let o = &task.objects;
    let mut out = Vec::new();
    let mut perm: Vec<usize> = (0..n).collect();
    loop {
        let ok = (0..n).all(|i| (i + 1..n).all(|j| !must_precede(&o[perm[j]], &o[perm[i]])));
        if ok {
            out.push(perm.clone());
        }
        // The next permutation in lexicographic order.
        let Some(i) = (0..n.saturating_sub(1))
            .rev()
            .find(|&i| perm[i] < perm[i + 1])
        else {
            break;
        };
        let Some(j) = (i + 1..n).rev().find(|&j| perm[j] > perm[i]) else {
            break;
        };
        perm.swap(i, j);
        perm[i + 1..].reverse();
    }
    out
}
