//! The force pass, in one summation order that both paths reproduce exactly.
//!
//! For every particle k the load is ONE running sum, started at +0.0, of its contributions in
//! ascending pair order (first the pairs where k is j — they all precede k's own pairs, since
//! j > i — then k's own pairs), followed by its wall contacts in wall-list order.
//!
//! The serial path scatters pair reactions into the j slots (so when k's turn comes its slot
//! holds the running sum of its as-j pairs) and continues the sum in a register over k's own
//! pairs and walls. The parallel path writes one result per pair, then gathers per particle in
//! the same order. Adding +0.0 for a pair out of contact is an identity (a sum started at +0.0
//! is never −0.0), so both paths give the same bits for any thread count.

use crate::contact::{pair_force, pair_force_masked, wall_force, ContactLaw};
use crate::domain::Domain;
use crate::neighbors::NeighborList;
use crate::particles::{Body, Load};
use glam::DVec2;
use rayon::prelude::*;

/// Per-pair result of the parallel path: force on i, torques on i and on j.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairResult {
    pub force: DVec2,
    pub torque_i: f64,
    pub torque_j: f64,
}

/// Largest overlap seen in a force pass (max is exact and order-free, so any split agrees).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OverlapWatch {
    pub max_overlap: f64,
}

impl OverlapWatch {
    #[inline(always)]
    fn see(&mut self, overlap: f64) {
        self.max_overlap = if overlap > self.max_overlap {
            overlap
        } else {
            self.max_overlap
        };
    }

    fn merge(a: OverlapWatch, b: OverlapWatch) -> OverlapWatch {
        let mut m = a;
        m.see(b.max_overlap);
        m
    }
}

/// The mobile particle with the largest overlap (slow path, only to name it in a fault).
pub fn worst_overlap_particle(bodies: &[Body], nl: &NeighborList, domain: &Domain) -> (usize, f64) {
    let mut worst = (0usize, f64::MIN);
    let mut see = |k: usize, ov: f64| {
        if ov > worst.1 {
            worst = (k, ov);
        }
    };
    for i in 0..nl.pair_start.len() - 1 {
        let bi = &bodies[i];
        for e in &nl.pairs[nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize] {
            let bj = &bodies[e.j as usize];
            let d = bi.pos - (bj.pos + DVec2::new(e.shift, 0.0));
            see(i, bi.radius + bj.radius - d.length());
        }
        for e in &nl.wall_pairs[nl.wall_start[i] as usize..nl.wall_start[i + 1] as usize] {
            let (_, dist) = domain.walls[e.wall as usize]
                .normal_and_distance(bi.pos + DVec2::new(e.shift, 0.0));
            see(i, bi.radius - dist);
        }
    }
    worst
}

/// Serial force pass (scatter): for each mobile i, its listed pairs in order, continuing i's
/// running sum in registers and scattering the reactions to j; then i's walls. Writes `loads`
/// for every particle, fixed ones included; the mobile loads must arrive zeroed (the first
/// integration pass zeroes each one as it reads it). (Measured alternatives — a flat loop over pairs, a
/// branch-free kernel, a compacted contact list — were slower: docs/performance.md.)
pub fn compute_serial(
    bodies: &[Body],
    loads: &mut [Load],
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
) -> OverlapWatch {
    let n_mobile = nl.pair_start.len() - 1;
    loads[n_mobile..].fill(Load::default());
    let mut watch = OverlapWatch::default();
    for i in 0..n_mobile {
        let bi = bodies[i];
        let mut acc = loads[i];
        let range = nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize;
        for e in &nl.pairs[range] {
            let j = e.j as usize;
            let bj = &bodies[j];
            if let Some(c) = pair_force(&bi, bj, e.shift, e.cn, law) {
                acc.force += c.force;
                acc.torque += -bi.radius * c.ft;
                let lj = &mut loads[j];
                lj.force -= c.force;
                lj.torque += -bj.radius * c.ft;
                watch.see(c.overlap);
            }
        }
        add_walls(&bi, i, &mut acc, nl, domain, law, &mut watch);
        loads[i] = acc;
    }
    watch
}

/// Parallel force pass (pair results, then per-particle gather). Same bits as `compute_serial`.
pub fn compute_parallel(
    bodies: &[Body],
    loads: &mut [Load],
    pair_results: &mut Vec<PairResult>,
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
) -> OverlapWatch {
    const CHUNK: usize = 2048;
    pair_results.resize(nl.pairs.len(), PairResult::default());
    let pair_watch = pair_results
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let mut watch = OverlapWatch::default();
            let base = c * CHUNK;
            for (k, r) in out.iter_mut().enumerate() {
                let p = base + k;
                let e = nl.pairs[p];
                let i = nl.pair_owner[p] as usize;
                let (bi, bj) = (&bodies[i], &bodies[e.j as usize]);
                let c = pair_force_masked(bi, bj, e.shift, e.cn, law);
                watch.see(c.overlap);
                *r = PairResult {
                    force: c.force,
                    torque_i: -bi.radius * c.ft,
                    torque_j: -bj.radius * c.ft,
                };
            }
            watch
        })
        .reduce(OverlapWatch::default, OverlapWatch::merge);
    let n_mobile = nl.pair_start.len() - 1;
    let results = &pair_results[..];
    let load_watch = loads
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let mut watch = OverlapWatch::default();
            for (k, l) in out.iter_mut().enumerate() {
                let idx = c * CHUNK + k;
                let mut acc = Load::default();
                let js = nl.as_j_start[idx] as usize..nl.as_j_start[idx + 1] as usize;
                for &p in &nl.as_j_pairs[js] {
                    let r = &results[p as usize];
                    acc.force -= r.force;
                    acc.torque += r.torque_j;
                }
                if idx < n_mobile {
                    let own = nl.pair_start[idx] as usize..nl.pair_start[idx + 1] as usize;
                    for r in &results[own] {
                        acc.force += r.force;
                        acc.torque += r.torque_i;
                    }
                    add_walls(&bodies[idx], idx, &mut acc, nl, domain, law, &mut watch);
                }
                *l = acc;
            }
            watch
        })
        .reduce(OverlapWatch::default, OverlapWatch::merge);
    OverlapWatch::merge(pair_watch, load_watch)
}

/// Adds the wall forces on mobile particle `i` to its running sum, in wall-list order.
#[inline(always)]
fn add_walls(
    b: &Body,
    i: usize,
    acc: &mut Load,
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
    watch: &mut OverlapWatch,
) {
    let range = nl.wall_start[i] as usize..nl.wall_start[i + 1] as usize;
    for e in &nl.wall_pairs[range] {
        let wall = &domain.walls[e.wall as usize];
        let (n, dist) = wall.normal_and_distance(b.pos + DVec2::new(e.shift, 0.0));
        if let Some(c) = wall_force(b, n, dist, e.cn, law) {
            acc.force += c.force;
            acc.torque += -b.radius * c.ft;
            watch.see(c.overlap);
        }
    }
}

/// One active contact, as the coarse-graining needs it.
#[derive(Clone, Copy, Debug)]
pub struct ContactRecord {
    pub i: usize,
    /// Force on i.
    pub force: DVec2,
    /// Where the branch vector starts: j's (unwrapped) centre, or the contact point on a wall.
    pub from: DVec2,
    /// i's centre.
    pub to: DVec2,
    /// The other body is a fixed disk or a wall.
    pub with_fixed: bool,
}

/// Calls `f` for every active contact, in pair order then wall order, evaluating the force law
/// on the current state (positions and velocities at the step boundary).
pub fn visit_contacts(
    bodies: &[Body],
    n_mobile: usize,
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
    mut f: impl FnMut(ContactRecord),
) {
    for i in 0..n_mobile {
        let bi = &bodies[i];
        for e in &nl.pairs[nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize] {
            let j = e.j as usize;
            let bj = &bodies[j];
            if let Some(c) = pair_force(bi, bj, e.shift, e.cn, law) {
                f(ContactRecord {
                    i,
                    force: c.force,
                    from: bj.pos + DVec2::new(e.shift, 0.0),
                    to: bi.pos,
                    with_fixed: j >= n_mobile,
                });
            }
        }
        for e in &nl.wall_pairs[nl.wall_start[i] as usize..nl.wall_start[i + 1] as usize] {
            let p = bi.pos + DVec2::new(e.shift, 0.0);
            let (n, dist) = domain.walls[e.wall as usize].normal_and_distance(p);
            if let Some(c) = wall_force(bi, n, dist, e.cn, law) {
                f(ContactRecord {
                    i,
                    force: c.force,
                    from: bi.pos - n * dist,
                    to: bi.pos,
                    with_fixed: true,
                });
            }
        }
    }
}
