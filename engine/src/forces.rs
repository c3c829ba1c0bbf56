//! The force pass, in one summation order that both paths reproduce exactly.
//!
//! For every particle k the load is ONE running sum, started at +0.0, of its contributions in
//! ascending pair order (first the pairs where k is j — they all precede k's own pairs, since
//! j > i — then k's own pairs), followed by its wall contacts in wall-list order.
//!
//! The serial path scatters pair reactions into the j slots (so when k's turn comes its slot
//! holds the running sum of its as-j pairs) and continues the sum in a register over k's own
//! pairs and walls. The parallel path splits the particles into blocks that each write only
//! their own slots: a block gathers the as-j pairs owned by earlier blocks (re-evaluating them),
//! then runs the same scatter within itself, so every particle sees the same sequence of
//! additions for any block size and thread count.

use crate::contact::{pair_force, wall_force, ContactLaw};
use crate::domain::Domain;
use crate::neighbors::NeighborList;
use crate::particles::{Body, Load};
use glam::DVec2;
use rayon::prelude::*;

/// Largest overlap seen in a force pass (max is exact and order-free, so any split agrees).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OverlapWatch {
    /// The largest overlap, in d (0 when nothing overlaps).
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
            if let Some(c) = pair_force(&bi, bj, e.shift, e.root_mass, law) {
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

/// Parallel force pass over blocks of consecutive particles, each block writing only its own
/// loads. A block first gathers, for each of its particles, the as-j pairs whose i lies in an
/// earlier block (re-evaluated: a pair's force is a pure function of the two bodies, so these
/// are the bits the serial pass scattered), then runs the serial scatter over its own i,
/// scattering only into its own slots; a pair reaching into a later block is re-evaluated
/// there. Per particle that is the serial pass's running sum in the same order (earlier blocks'
/// pairs precede the block's own in pair order), so the bits do not depend on the block size or
/// the thread count. Pairs within a block are evaluated once, pairs across blocks twice.
pub fn compute_parallel(
    bodies: &[Body],
    loads: &mut [Load],
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
) -> OverlapWatch {
    compute_parallel_blocks(bodies, loads, nl, domain, law, PARALLEL_BLOCK)
}

/// Particles per block of the parallel pass (a speed setting only: any size gives the same bits).
pub const PARALLEL_BLOCK: usize = 4096;

/// `compute_parallel` with a given block size (exposed so that tests can take many blocks).
pub fn compute_parallel_blocks(
    bodies: &[Body],
    loads: &mut [Load],
    nl: &NeighborList,
    domain: &Domain,
    law: &ContactLaw,
    block: usize,
) -> OverlapWatch {
    let n_mobile = nl.pair_start.len() - 1;
    loads
        .par_chunks_mut(block)
        .enumerate()
        .map(|(c, out)| {
            let lo = c * block;
            let hi = lo + out.len();
            let mut watch = OverlapWatch::default();
            for (slot, k) in out.iter_mut().zip(lo..hi) {
                let bk = &bodies[k];
                let mut acc = Load::default();
                let js = nl.as_j_start[k] as usize..nl.as_j_start[k + 1] as usize;
                for &p in &nl.as_j_pairs[js] {
                    let i = nl.pair_owner[p as usize] as usize;
                    if i >= lo {
                        break; // ascending: the rest come from this block's own scatter
                    }
                    let e = &nl.pairs[p as usize];
                    if let Some(f) = pair_force(&bodies[i], bk, e.shift, e.root_mass, law) {
                        acc.force -= f.force;
                        acc.torque += -bk.radius * f.ft;
                        watch.see(f.overlap);
                    }
                }
                *slot = acc;
            }
            // The serial pass's loop with the scatter limited to the block. (Kept apart from
            // `compute_serial` on purpose: one shared loop with this bound cost the serial pass
            // 0.73x on the silo and 0.89x on the incline, measured.)
            for i in lo..hi.min(n_mobile) {
                let bi = bodies[i];
                let mut acc = out[i - lo];
                for e in &nl.pairs[nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize] {
                    let j = e.j as usize;
                    let bj = &bodies[j];
                    if let Some(f) = pair_force(&bi, bj, e.shift, e.root_mass, law) {
                        acc.force += f.force;
                        acc.torque += -bi.radius * f.ft;
                        watch.see(f.overlap);
                        if j < hi {
                            let lj = &mut out[j - lo];
                            lj.force -= f.force;
                            lj.torque += -bj.radius * f.ft;
                        }
                    }
                }
                add_walls(&bi, i, &mut acc, nl, domain, law, &mut watch);
                out[i - lo] = acc;
            }
            watch
        })
        .reduce(OverlapWatch::default, OverlapWatch::merge)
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
        if let Some(c) = wall_force(b, n, dist, e.root_mass, law) {
            acc.force += c.force;
            acc.torque += -b.radius * c.ft;
            watch.see(c.overlap);
        }
    }
}

/// One active contact, as the coarse-graining needs it.
#[derive(Clone, Copy, Debug)]
pub struct ContactRecord {
    /// Index of the mobile body i.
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
            if let Some(c) = pair_force(bi, bj, e.shift, e.root_mass, law) {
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
            if let Some(c) = wall_force(bi, n, dist, e.root_mass, law) {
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
