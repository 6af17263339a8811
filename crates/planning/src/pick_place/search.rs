//! The shortest order of the objects ([`super::Order::Auto`]): a dynamic programme over the
//! sets of objects moved, with the stack's precedence ([`must_precede`]).
//!
//! A partial plan moves the objects of a set `S` in some order. What its continuation
//! does depends only on the planner's state at its end (the configuration, where every
//! block stands and the state of the program check: [`Planner::key`]), not on how it got
//! there, and durations add up. So the partial plans form a graph: a node per set and
//! state, an edge per object added (planned as the final program is), and the orders are
//! its paths. The search builds it set size by set size, each node extended once by every
//! object the stack allows next, and takes the fastest path (on a tie, the first in
//! lexicographic order of the file's indices).
//!
//! Sweeping the moves for clearances is most of the cost of planning, and it rarely
//! refuses a move the planner made. So an edge's moves are swept only when it lies on the
//! fastest path: a move's sweep depends only on the state it starts from and the moves
//! appended (its rules are final once the gripper moves after it), so each edge is
//! checked once, and one that fails is removed and the fastest path taken again.
//!
//! With at most [`MAX_EXACT`] objects every node is kept: the result is the shortest
//! feasible order of all those the stack allows, exactly as planning each of them on its
//! own would find. With more, each set size keeps only the nodes with the fastest paths,
//! as many as keep the partial plans within [`PARTIAL_PLAN_BUDGET`] (at least one): the
//! result is then a heuristic, and says so.

use arm::Arm;
use collision::{Block, Environment};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;

use super::order::must_precede;
use super::plan::{Memo, Planner, blocks};
use super::task::Task;

/// The most objects the search keeps every partial plan for (exact).
pub const MAX_EXACT: usize = 8;
/// Beyond [`MAX_EXACT`] objects, about the most partial plans the search plans: each set
/// size keeps ⌊budget / n²⌋ nodes (at least one) of n objects.
pub const PARTIAL_PLAN_BUDGET: usize = 4000;
/// The most objects the search takes (the sets are bit masks).
pub const MAX_OBJECTS: usize = 63;
/// The most objects the orders are counted for (the count is over 2ⁿ sets).
const MAX_COUNTED: usize = 20;

/// How the order was found.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderSearch {
    /// Whether the order is proved the shortest of all the stack allows (every partial
    /// plan kept); otherwise a heuristic (the fastest [`OrderSearch::kept`] kept per set
    /// size).
    pub exact: bool,
    /// The nodes kept per set size when the search is a heuristic.
    pub kept: Option<usize>,
    /// The orders the stack allows (`None` beyond 20 objects, where they are not
    /// counted).
    pub orders_allowed: Option<u128>,
    /// The orders proved infeasible or no shorter than the one chosen (`None` where the
    /// orders are not counted). When the search is exact, that is every allowed order
    /// but the one chosen.
    pub orders_ruled_out: Option<u128>,
    /// The partial plans planned (an object added to a kept one).
    pub partial_plans: usize,
    /// Of those, the ones the planner could not plan.
    pub infeasible: usize,
    /// Of those, the ones that reached a state reached before (merged).
    pub merged: usize,
    /// The edges whose moves were swept for clearances, and of those the ones that broke
    /// a rule.
    pub checked: usize,
    /// See [`OrderSearch::checked`].
    pub failed_checks: usize,
}

impl OrderSearch {
    /// The search in words, after the order: what it proves and what it cost.
    pub fn describe(&self) -> String {
        let allowed = self.orders_allowed.map_or_else(
            || "the orders (not counted beyond 20 objects)".to_string(),
            |a| format!("{a} orders"),
        );
        let cost = format!(
            "{} partial plans, {} merged, {} swept for clearances",
            self.partial_plans, self.merged, self.checked
        );
        match (self.exact, self.orders_ruled_out) {
            (true, _) if self.orders_allowed == Some(1) => {
                format!("the only order the stack allows ({cost})")
            }
            (true, Some(1)) => format!(
                "the shortest of {allowed} the stack allows, proved: the other is infeasible or no shorter ({cost})"
            ),
            (true, Some(r)) => format!(
                "the shortest of {allowed} the stack allows, proved: the other {r} are infeasible or no shorter ({cost})"
            ),
            (true, None) => format!("the shortest of {allowed} the stack allows, proved ({cost})"),
            (false, r) => format!(
                "a heuristic beyond {MAX_EXACT} objects (the {} fastest partial plans kept per object added): {} of {allowed} the stack allows proved infeasible or no shorter ({cost})",
                self.kept.unwrap_or(1),
                r.map_or_else(|| "some".to_string(), |r| r.to_string())
            ),
        }
    }

    /// The search as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "exact": self.exact,
            "kept_per_object_added": self.kept,
            "orders_allowed": self.orders_allowed.and_then(|v| u64::try_from(v).ok()),
            "orders_ruled_out": self.orders_ruled_out.and_then(|v| u64::try_from(v).ok()),
            "partial_plans": self.partial_plans,
            "infeasible": self.infeasible,
            "merged": self.merged,
            "checked": self.checked,
            "failed_checks": self.failed_checks,
            "words": self.describe(),
        })
    }
}

/// The chosen order and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// Indices into the task's objects, in the order moved.
    pub order: Vec<usize>,
    /// The program's duration in that order \[ms\].
    pub time_ms: u64,
    /// How it was found.
    pub report: OrderSearch,
}

/// A path's duration \[ms\] and its order: compared as a pair, the faster first and, on a
/// tie, the first in lexicographic order.
type Path = (u64, Vec<usize>);

/// A node: a set of objects moved and the planner's state, as the first path to it left
/// it.
struct Node<'a> {
    set: u64,
    planner: Planner<'a>,
    /// The orders that reach it.
    orders: u128,
    /// The fastest path to it so far.
    best: Path,
}

/// An object added to a node (`object` is `None` for the move home, to the end).
struct Edge {
    from: usize,
    to: Option<usize>,
    object: Option<usize>,
    /// The duration it adds \[ms\].
    time_ms: u64,
    /// Whether its moves keep every clearance rule, once swept.
    checked: Option<bool>,
}

/// For each object, the set of those that must be moved before it.
fn predecessors(task: &Task) -> Vec<u64> {
    let o = &task.objects;
    (0..o.len())
        .map(|j| {
            (0..o.len())
                .filter(|&i| i != j && must_precede(&o[i], &o[j]))
                .fold(0u64, |m, i| m | 1 << i)
        })
        .collect()
}

/// The number of orders completing each set (indexed by its bit mask): `completions[s]`
/// orders of the objects not in `s` respect the precedence once `s` is moved.
fn completions(preds: &[u64]) -> Vec<u128> {
    let n = preds.len();
    let full = (1u64 << n) - 1;
    let mut c = vec![0u128; 1 << n];
    c[full as usize] = 1;
    for s in (0..full).rev() {
        c[s as usize] = (0..n)
            .filter(|&j| s & 1 << j == 0 && preds[j] & !s == 0)
            .map(|j| c[(s | 1 << j) as usize])
            .fold(0u128, u128::saturating_add);
    }
    c
}

/// The shortest feasible order of `task`'s objects among `env` (see the module
/// documentation), or `None` when no order can be planned or the task has more than
/// [`MAX_OBJECTS`].
pub fn shortest(task: &Task, arm: &Arm, env: &Environment) -> Option<Found> {
    let n = task.objects.len();
    if n > MAX_OBJECTS {
        return None;
    }
    let width = (PARTIAL_PLAN_BUDGET / (n * n).max(1)).max(1);
    let blocks: Vec<Block> = blocks(task);
    let preds = predecessors(task);
    let preds = &preds;
    let counts = (n <= MAX_COUNTED).then(|| completions(preds));
    let rest = |set: u64| counts.as_ref().map_or(0, |c| c[set as usize]);
    let mut report = OrderSearch {
        exact: true,
        kept: None,
        orders_allowed: counts.as_ref().map(|c| c[0]),
        orders_ruled_out: None,
        partial_plans: 0,
        infeasible: 0,
        merged: 0,
        checked: 0,
        failed_checks: 0,
    };
    // The orders accounted for: infeasible, or reaching the end.
    let mut accounted: u128 = 0;
    let start = Planner::start(task, arm, env, &blocks)
        .ok()?
        .with_memo(Arc::new(Memo::default()));
    let mut nodes = vec![Node {
        set: 0,
        planner: start,
        orders: 1,
        best: (0, Vec::new()),
    }];
    let mut edges: Vec<Edge> = Vec::new();
    let mut layer: Vec<usize> = vec![0];
    for _ in 0..n {
        let steps: Vec<(usize, usize)> = layer
            .iter()
            .flat_map(|&k| {
                let set = nodes[k].set;
                (0..n)
                    .filter(move |&j| set & 1 << j == 0 && preds[j] & !set == 0)
                    .map(move |j| (k, j))
            })
            .collect();
        report.partial_plans += steps.len();
        let planned: Vec<Option<Planner<'_>>> = steps
            .par_iter()
            .map(|&(k, j)| {
                let mut p = nodes[k].planner.clone();
                p.object(j).ok().map(|_| p)
            })
            .collect();
        let mut index: HashMap<(u64, Vec<u64>), usize> = HashMap::new();
        let mut next = Vec::new();
        for (&(from, j), p) in steps.iter().zip(planned) {
            let set = nodes[from].set | 1 << j;
            let Some(p) = p else {
                report.infeasible += 1;
                accounted = accounted.saturating_add(nodes[from].orders.saturating_mul(rest(set)));
                continue;
            };
            let time_ms = p.time_ms() - nodes[from].planner.time_ms();
            let (t0, order0) = &nodes[from].best;
            let mut order = order0.clone();
            order.push(j);
            let best = (t0 + time_ms, order);
            let orders = nodes[from].orders;
            let key = (set, p.key());
            let to = match index.get(&key) {
                Some(&to) => {
                    report.merged += 1;
                    let node = &mut nodes[to];
                    node.orders = node.orders.saturating_add(orders);
                    if best < node.best {
                        node.best = best;
                    }
                    to
                }
                None => {
                    nodes.push(Node {
                        set,
                        planner: p,
                        orders,
                        best,
                    });
                    let to = nodes.len() - 1;
                    index.insert(key, to);
                    next.push(to);
                    to
                }
            };
            edges.push(Edge {
                from,
                to: Some(to),
                object: Some(j),
                time_ms,
                checked: None,
            });
        }
        next.sort_by(|&a, &b| nodes[a].best.cmp(&nodes[b].best));
        if n > MAX_EXACT && next.len() > width {
            report.exact = false;
            report.kept = Some(width);
            for &k in &next[width..] {
                // Cut off: no edge leaves it.
                nodes[k].orders = 0;
            }
            next.truncate(width);
        }
        layer = next;
    }
    // The moves home.
    let homes: Vec<Option<u64>> = layer
        .par_iter()
        .map(|&k| {
            let mut p = nodes[k].planner.clone();
            p.home()
                .ok()
                .map(|_| p.time_ms() - nodes[k].planner.time_ms())
        })
        .collect();
    for (&k, t) in layer.iter().zip(homes) {
        accounted = accounted.saturating_add(nodes[k].orders);
        match t {
            Some(time_ms) => edges.push(Edge {
                from: k,
                to: None,
                object: None,
                time_ms,
                checked: None,
            }),
            None => report.infeasible += 1,
        }
    }
    let order = fastest_checked(&nodes, &mut edges, &mut report)?;
    if counts.is_some() {
        report.orders_ruled_out = Some(accounted.saturating_sub(1));
    }
    Some(Found {
        time_ms: order.0,
        order: order.1,
        report,
    })
}

/// The fastest path through the graph whose every edge keeps the clearance rules: each
/// edge on the fastest path is swept (once), and one that fails is removed.
fn fastest_checked(
    nodes: &[Node<'_>],
    edges: &mut [Edge],
    report: &mut OrderSearch,
) -> Option<Path> {
    loop {
        // Edges come parent before child: one pass settles every node.
        let mut best: Vec<Option<(Path, Option<usize>)>> = vec![None; nodes.len()];
        best[0] = Some(((0, Vec::new()), None));
        let mut end: Option<(Path, usize)> = None;
        for (e, edge) in edges.iter().enumerate() {
            if edge.checked == Some(false) {
                continue;
            }
            let Some(((t, order), _)) = &best[edge.from] else {
                continue;
            };
            let mut order = order.clone();
            order.extend(edge.object);
            let cand = (t + edge.time_ms, order);
            match edge.to {
                Some(to) => {
                    if best[to].as_ref().is_none_or(|(b, _)| cand < *b) {
                        best[to] = Some((cand, Some(e)));
                    }
                }
                None => {
                    if end.as_ref().is_none_or(|(b, _)| cand < *b) {
                        end = Some((cand, e));
                    }
                }
            }
        }
        let (found, last) = end?;
        // The path, first edge first.
        let mut path = vec![last];
        let mut at = edges[last].from;
        while let Some((_, Some(e))) = &best[at] {
            path.push(*e);
            at = edges[*e].from;
        }
        path.reverse();
        let mut clear = true;
        for e in path {
            if edges[e].checked.is_none() {
                let mut p = nodes[edges[e].from].planner.clone();
                let moves = match edges[e].object {
                    Some(j) => p.object(j),
                    None => p.home(),
                };
                let ok = moves.is_ok_and(|m| p.measure(m).is_ok());
                report.checked += 1;
                if !ok {
                    report.failed_checks += 1;
                }
                edges[e].checked = Some(ok);
            }
            if edges[e].checked == Some(false) {
                clear = false;
                break;
            }
        }
        if clear {
            return Some(found);
        }
    }
}
