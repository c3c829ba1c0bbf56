//! The force pass, in one summation order that both paths reproduce exactly.
//!
//! For every particle k the total load is `(S_j + S_own) + S_wall`, where
//! - `S_j`   = sum, from +0.0 in ascending pair order, of the reactions of pairs where k is j,
//! - `S_own` = sum, from +0.0 in ascending pair order, of the forces of pairs where k is i,
//! - `S_wall`= sum, from +0.0 in wall-list order, of wall forces on k.
//!
//! The serial path scatters pair forces (pairs where k is j all precede k's own pairs, so the
//! array slot holds exactly `S_j` when k's turn comes); the parallel path writes one result per
//! pair, then gathers per particle. Adding +0.0 for a pair out of contact is an identity (a sum
//! started at +0.0 is never −0.0), so the two paths give the same bits for any thread count.

use crate::contact::{pair_force, wall_force, ContactLaw};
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

/// Largest overlap seen in a pass and the index of a particle that has it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OverlapWatch {
    pub max_overlap: f64,
    pub particle: usize,
}

impl OverlapWatch {
    #[inline(always)]
    fn see(&mut self, overlap: f64, particle: usize) {
        if overlap > self.max_overlap {
            self.max_overlap = overlap;
            self.particle = particle;
        }
    }

    fn merge(a: OverlapWatch, b: OverlapWatch) -> OverlapWatch {
        // Ties resolved by the lower index so the result does not depend on the split.
        if b.max_overlap > a.max_overlap
            || (b.max_overlap == a.max_overlap && b.particle < a.particle)
        {
            b
        } else {
            a
        }
    }
}

/// Serial force pass (scatter). Writes `loads` for every particle, fixed ones included.
pub fn compute_serial(
    bodies: &[Body],
    loads: &mut [Load],
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
) -> OverlapWatch {
    loads.fill(Load::default());
    let mut watch = OverlapWatch::default();
    let n_mobile = nl.pair_start.len() - 1;
    for i in 0..n_mobile {
        let bi = bodies[i];
        let mut own_f = DVec2::ZERO;
        let mut own_t = 0.0;
        let range = nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize;
        for e in &nl.pairs[range] {
            let j = e.j as usize;
            let bj = &bodies[j];
            if let Some(c) = pair_force(&bi, bj, e.shift, e.cn, law) {
                own_f += c.force;
                own_t += -bi.radius * c.ft;
                let lj = &mut loads[j];
                lj.force -= c.force;
                lj.torque += -bj.radius * c.ft;
                watch.see(c.overlap, i);
            }
        }
        let (wall_f, wall_t) = wall_sum(&bi, i, nl, domain, law, &mut watch);
        let li = &mut loads[i];
        li.force = (li.force + own_f) + wall_f;
        li.torque = (li.torque + own_t) + wall_t;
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
                *r = match pair_force(bi, bj, e.shift, e.cn, law) {
                    Some(c) => {
                        watch.see(c.overlap, i);
                        PairResult {
                            force: c.force,
                            torque_i: -bi.radius * c.ft,
                            torque_j: -bj.radius * c.ft,
                        }
                    }
                    None => PairResult::default(),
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
                let mut sj_f = DVec2::ZERO;
                let mut sj_t = 0.0;
                let js = nl.as_j_start[idx] as usize..nl.as_j_start[idx + 1] as usize;
                for &p in &nl.as_j_pairs[js] {
                    let r = &results[p as usize];
                    sj_f -= r.force;
                    sj_t += r.torque_j;
                }
                if idx >= n_mobile {
                    *l = Load {
                        force: sj_f,
                        torque: sj_t,
                    };
                    continue;
                }
                let mut own_f = DVec2::ZERO;
                let mut own_t = 0.0;
                let own = nl.pair_start[idx] as usize..nl.pair_start[idx + 1] as usize;
                for r in &results[own] {
                    own_f += r.force;
                    own_t += r.torque_i;
                }
                let (wall_f, wall_t) = wall_sum(&bodies[idx], idx, nl, domain, law, &mut watch);
                *l = Load {
                    force: (sj_f + own_f) + wall_f,
                    torque: (sj_t + own_t) + wall_t,
                };
            }
            watch
        })
        .reduce(OverlapWatch::default, OverlapWatch::merge);
    OverlapWatch::merge(pair_watch, load_watch)
}

/// Sum of wall forces on mobile particle `i`, from +0.0 in wall-list order.
#[inline(always)]
fn wall_sum(
    b: &Body,
    i: usize,
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
    watch: &mut OverlapWatch,
) -> (DVec2, f64) {
    let mut f = DVec2::ZERO;
    let mut t = 0.0;
    let range = nl.wall_start[i] as usize..nl.wall_start[i + 1] as usize;
    for e in &nl.wall_pairs[range] {
        let wall = &domain.walls[e.wall as usize];
        let (n, dist) = wall.normal_and_distance(b.pos + DVec2::new(e.shift, 0.0));
        if let Some(c) = wall_force(b, n, dist, e.cn, law) {
            f += c.force;
            t += -b.radius * c.ft;
            watch.see(c.overlap, i);
        }
    }
    (f, t)
}
