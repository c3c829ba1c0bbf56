//! Verlet neighbour lists built with a cell grid, in a fixed order defined by the state alone.
//!
//! Pair list: a half list in CSR form by the lower index `i` (mobile only; `j > i` may be mobile
//! or fixed, fixed–fixed pairs are never listed), candidates visited cell by cell in a fixed
//! stencil order and, inside a cell, in index order. Each entry stores what the pair loop needs
//! besides the two bodies: `j`, the periodic x shift of j, and sqrt of the pair's reduced mass
//! (both dashpots follow from it: `contact.rs`).
//! Wall list: for each mobile grain, the walls (and periodic images) within reach.
//!
//! The list is a pure function of the reference positions (positions at the last rebuild, or,
//! for a grain put back since, where it was put back), so a checkpoint stores those and a
//! restored world rebuilds exactly the same list and pair order.
//!
//! In a scene with an exit (the silo) each row is sorted by `j` (`sorted_rows`): the order is
//! then a function of the set of pairs alone, not of the cell grid a rebuild happens to lay
//! (which depends on the heights of all grains), so a discharged grain can be put back by
//! `reinsert` — its reference moved, its pairs and walls replaced — in O(n) distance tests and
//! one O(pairs) copy per grain put back (plus the gather lists on the parallel path), and the
//! list is exactly the one a rebuild from the same references gives (tested); a restored world
//! rebuilds it. That equality needs the cell grid to find exactly the brute-force pair set
//! (`list_matches_brute_force`): before, a pair missed by rounding at a cell edge was harmless
//! to the bits; now it would part `reinsert` from a rebuild. Without an exit the rows keep the scan order
//! (the bits of every other scene are unchanged).

use crate::domain::Domain;
use crate::particles::Body;
use glam::DVec2;

/// One listed pair (i, j) of i's row.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct PairEntry {
    /// Index of the second body (j > i; mobile or fixed).
    pub j: u32,
    /// Periodic x shift added to j's position, in d (0 or ± the period).
    pub shift: f64,
    /// sqrt(m_eff) of the pair.
    pub root_mass: f64,
}

/// One wall (or periodic image of it) within reach of a grain.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallEntry {
    /// Index of the wall in `Domain::walls`.
    pub wall: u32,
    /// Periodic x shift added to the grain's position for this image, in d.
    pub shift: f64,
    /// sqrt of the grain's mass (a wall's reduced mass is the grain's).
    pub root_mass: f64,
}

/// Verlet neighbour lists (pairs and walls) in CSR form, rebuilt from reference positions.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Verlet skin, in d: pairs within r_i + r_j + skin are listed.
    pub skin: f64,
    /// Positions of all particles at the last rebuild, or where a grain was put back since
    /// (mobile ones are what the skin test reads).
    pub ref_pos: Vec<DVec2>,
    /// Number of rebuilds so far (bookkeeping; stored in checkpoints).
    pub rebuilds: u64,
    /// CSR over mobile i: pairs of i are `pairs[pair_start[i]..pair_start[i+1]]`.
    pub pair_start: Vec<u32>,
    /// Every listed pair, row after row.
    pub pairs: Vec<PairEntry>,
    /// Owner i of each pair (built for the parallel force path only).
    pub pair_owner: Vec<u32>,
    /// CSR over all particles k: indices of the pairs where k is the second body, ascending.
    pub as_j_start: Vec<u32>,
    /// The pairs of `as_j_start`'s CSR, as indices into `pairs`.
    pub as_j_pairs: Vec<u32>,
    /// CSR over mobile i: walls of i are `wall_pairs[wall_start[i]..wall_start[i+1]]`.
    pub wall_start: Vec<u32>,
    /// Every listed wall contact, row after row.
    pub wall_pairs: Vec<WallEntry>,
    /// Rows sorted by `j` (set for scenes with an exit: what `reinsert` needs).
    pub sorted_rows: bool,
    // Cell-grid scratch, reused between rebuilds (no allocation once warm).
    cell_start: Vec<u32>,
    cell_data: Vec<CellItem>,
    cell_of: Vec<u32>,
}

/// What the candidate scan of one rebuild shares across all particles.
struct Scan {
    n_mobile: usize,
    half_length: f64,
    length: f64,
    skin: f64,
}

impl Scan {
    /// Appends i's pairs with the candidates of one run of cells, in their order.
    #[inline(never)]
    fn run(
        &self,
        i: usize,
        pi: DVec2,
        bodies: &[Body],
        candidates: &[CellItem],
        pairs: &mut Vec<PairEntry>,
    ) {
        let ri = bodies[i].radius;
        for c in candidates {
            let k = c.index as usize;
            let mut ddx = pi.x - c.pos.x;
            let shift = if ddx > self.half_length {
                self.length
            } else if ddx < -self.half_length {
                -self.length
            } else {
                0.0
            };
            ddx -= shift;
            let ddy = pi.y - c.pos.y;
            let reach = ri + c.radius + self.skin;
            // Index order and reach in one condition (measured 1.2x over a `k <= i` skip first,
            // though the compiler may still test `k > i` first; a select did not help).
            if (k > i) & (ddx * ddx + ddy * ddy < reach * reach) {
                pairs.push(pair_entry(bodies, i, k, self.n_mobile, shift));
            }
        }
    }
}

/// The list entry of pair (i, j), i < j, i mobile: sqrt of the reduced mass (a fixed disk's
/// side counts as infinitely heavy), as `Scan::run` makes it.
fn pair_entry(bodies: &[Body], i: usize, j: usize, n_mobile: usize, shift: f64) -> PairEntry {
    let mi = 1.0 / bodies[i].inv_mass;
    let m_eff = if j >= n_mobile {
        mi
    } else {
        let mj = 1.0 / bodies[j].inv_mass;
        mi * mj / (mi + mj)
    };
    PairEntry {
        j: j as u32,
        shift,
        root_mass: m_eff.sqrt(),
    }
}

/// Appends the walls (and periodic images) within reach of a grain at reference `p`.
fn walls_of(p: DVec2, body: &Body, skin: f64, domain: &Domain, out: &mut Vec<WallEntry>) {
    let reach = body.radius + skin;
    let root_mass = (1.0 / body.inv_mass).sqrt();
    for (w, wall) in domain.walls.iter().enumerate() {
        let shifts: &[f64] = if wall.needs_images() {
            &[0.0, -1.0, 1.0]
        } else {
            &[0.0]
        };
        for &s in shifts {
            let shift = s * domain.length;
            let (_, dist) = wall.normal_and_distance(p + DVec2::new(shift, 0.0));
            if dist < reach {
                out.push(WallEntry {
                    wall: w as u32,
                    shift,
                    root_mass,
                });
            }
        }
    }
}

/// One particle in the cell-ordered copy the rebuild's candidate loop reads sequentially.
#[derive(Clone, Copy, Debug, Default)]
struct CellItem {
    pos: DVec2,
    radius: f64,
    index: u32,
}

/// Geometry of the cell grid for one rebuild.
struct Grid {
    nx: usize,
    ny: usize,
    inv_w: f64,
    inv_h: f64,
    y0: f64,
}

impl Grid {
    /// Cells at least one interaction range wide over the period and the occupied heights.
    fn new(pos: &[DVec2], bodies: &[Body], skin: f64, domain: &Domain) -> Grid {
        let n = pos.len();
        let cutoff = NeighborList::cutoff(bodies, skin);
        let nx = ((domain.length / cutoff) as usize).max(3);
        let (y_min, y_max) = pos.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
        let height = (y_max - y_min).max(cutoff);
        // Bound the cell count by the particle count: clamped far-away cells only cost time.
        let ny = ((height / cutoff) as usize).clamp(1, (4 * n / nx).max(1));
        Grid {
            nx,
            ny,
            inv_w: nx as f64 / domain.length,
            inv_h: ny as f64 / height,
            y0: y_min,
        }
    }

    #[inline]
    fn cell(&self, p: DVec2) -> (usize, usize) {
        let cx = ((p.x * self.inv_w) as isize).clamp(0, self.nx as isize - 1) as usize;
        let cy = (((p.y - self.y0) * self.inv_h) as isize).clamp(0, self.ny as isize - 1) as usize;
        (cx, cy)
    }
}

impl NeighborList {
    /// An empty list; `sorted_rows` for a scene whose grains are reinserted (`reinsert`).
    pub fn new(skin: f64, sorted_rows: bool) -> NeighborList {
        NeighborList {
            skin,
            sorted_rows,
            ..Default::default()
        }
    }

    /// Largest interaction range between two listed bodies.
    pub fn cutoff(bodies: &[Body], skin: f64) -> f64 {
        let r_max = bodies.iter().fold(0.0f64, |m, b| m.max(b.radius));
        2.0 * r_max + skin
    }

    /// Makes the current positions the reference positions (call after wrapping them).
    pub fn set_reference(&mut self, bodies: &[Body]) {
        self.ref_pos.clear();
        self.ref_pos.extend(bodies.iter().map(|b| b.pos));
    }

    /// Rebuilds every list from `self.ref_pos` (already wrapped into the period).
    pub fn build(&mut self, bodies: &[Body], n_mobile: usize, domain: &Domain, with_gather: bool) {
        let refs = std::mem::take(&mut self.ref_pos);
        self.build_lists(&refs, bodies, n_mobile, domain, with_gather);
        self.ref_pos = refs;
    }

    fn build_lists(
        &mut self,
        ref_pos: &[DVec2],
        bodies: &[Body],
        n_mobile: usize,
        domain: &Domain,
        with_gather: bool,
    ) {
        let n = bodies.len();
        let grid = Grid::new(ref_pos, bodies, self.skin, domain);
        let (nx, ny) = (grid.nx, grid.ny);
        self.bin(ref_pos, bodies, &grid);

        let scan = Scan {
            n_mobile,
            half_length: 0.5 * domain.length,
            length: domain.length,
            skin: self.skin,
        };
        self.pair_start.clear();
        self.pairs.clear();
        for (i, &pi) in ref_pos[..n_mobile].iter().enumerate() {
            self.pair_start.push(self.pairs.len() as u32);
            let (cx, cy) = grid.cell(pi);
            for y in cy.saturating_sub(1)..(cy + 2).min(ny) {
                // The three cells x-1, x, x+1 of a row, in that order: one contiguous run of
                // the cell-ordered items, or two where the stencil wraps around the period.
                let row = y * nx;
                let s = &self.cell_start;
                let runs = if cx == 0 {
                    [(s[row + nx - 1], s[row + nx]), (s[row], s[row + 2])]
                } else if cx == nx - 1 {
                    [(s[row + nx - 2], s[row + nx]), (s[row], s[row + 1])]
                } else {
                    [(s[row + cx - 1], s[row + cx + 2]), (0, 0)]
                };
                for (from, to) in runs {
                    scan.run(
                        i,
                        pi,
                        bodies,
                        &self.cell_data[from as usize..to as usize],
                        &mut self.pairs,
                    );
                }
            }
            if self.sorted_rows {
                let row = *self.pair_start.last().expect("row start") as usize;
                // j is unique within a row: the unstable sort is deterministic.
                self.pairs[row..].sort_unstable_by_key(|e| e.j);
            }
        }
        self.pair_start.push(self.pairs.len() as u32);
        self.build_walls(ref_pos, bodies, n_mobile, domain);
        if with_gather {
            self.build_gather(n);
        }
    }

    /// Counting sort of all particles into cells, keeping index order inside each cell, with
    /// each one's position and radius copied alongside (the candidate loop reads them in order).
    fn bin(&mut self, pos: &[DVec2], bodies: &[Body], grid: &Grid) {
        let cells = grid.nx * grid.ny;
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        self.cell_of.clear();
        for p in pos {
            let (cx, cy) = grid.cell(*p);
            let c = cy * grid.nx + cx;
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_data.clear();
        self.cell_data.resize(pos.len(), CellItem::default());
        // cell_start[c] is used as a moving cursor, then restored.
        for (k, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cell_start[c as usize];
            self.cell_data[*slot as usize] = CellItem {
                pos: pos[k],
                radius: bodies[k].radius,
                index: k as u32,
            };
            *slot += 1;
        }
        for c in (1..=cells).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
    }

    fn build_walls(
        &mut self,
        ref_pos: &[DVec2],
        bodies: &[Body],
        n_mobile: usize,
        domain: &Domain,
    ) {
        self.wall_start.clear();
        self.wall_pairs.clear();
        for i in 0..n_mobile {
            self.wall_start.push(self.wall_pairs.len() as u32);
            let skin = self.skin;
            walls_of(ref_pos[i], &bodies[i], skin, domain, &mut self.wall_pairs);
        }
        self.wall_start.push(self.wall_pairs.len() as u32);
    }

    /// Puts mobile grain `g` back at `pos` (a discharged grain reinserted): `pos` becomes its
    /// reference position, its old pairs and walls go, and its pairs with every other disk
    /// within reach of the references (and its walls) come in at their sorted places. The
    /// result is exactly `build` from the updated references, but for the parallel path's
    /// gather lists: after the step's last reinsertion, `build_gather` once. Needs `sorted_rows`.
    pub fn reinsert(
        &mut self,
        g: usize,
        pos: DVec2,
        bodies: &[Body],
        n_mobile: usize,
        domain: &Domain,
    ) {
        assert!(self.sorted_rows, "reinsert needs rows sorted by j");
        self.ref_pos[g] = pos;
        let half_length = 0.5 * domain.length;
        // g's new pairs, (lower index, entry) in ascending order of the other disk: the rows
        // below g gain one entry each at most, g's own row is replaced.
        let mut below: Vec<(u32, PairEntry)> = Vec::new();
        let mut own: Vec<PairEntry> = Vec::new();
        for k in 0..bodies.len() {
            if k == g {
                continue;
            }
            // The rebuild's expression, with the lower index as i (the same bits).
            let (i, j) = if k < g { (k, g) } else { (g, k) };
            let (pi, pj) = (self.ref_pos[i], self.ref_pos[j]);
            let mut ddx = pi.x - pj.x;
            let shift = if ddx > half_length {
                domain.length
            } else if ddx < -half_length {
                -domain.length
            } else {
                0.0
            };
            ddx -= shift;
            let ddy = pi.y - pj.y;
            let reach = bodies[i].radius + bodies[j].radius + self.skin;
            if ddx * ddx + ddy * ddy < reach * reach {
                let entry = pair_entry(bodies, i, j, n_mobile, shift);
                if k < g {
                    below.push((k as u32, entry));
                } else {
                    own.push(entry);
                }
            }
        }
        // One pass over the rows: g's old entries out, the new ones in, in order.
        let old_pairs = std::mem::take(&mut self.pairs);
        let old_start = std::mem::take(&mut self.pair_start);
        let mut pairs = Vec::with_capacity(old_pairs.len() + own.len() + below.len());
        let mut start = Vec::with_capacity(old_start.len());
        let mut next_below = below.iter().peekable();
        for i in 0..n_mobile {
            start.push(pairs.len() as u32);
            if i == g {
                pairs.extend_from_slice(&own);
                continue;
            }
            let row = &old_pairs[old_start[i] as usize..old_start[i + 1] as usize];
            let new = next_below
                .next_if(|(lower, _)| *lower as usize == i)
                .map(|(_, e)| *e);
            let mut placed = new.is_none();
            for e in row.iter().filter(|e| e.j as usize != g) {
                if !placed && e.j as usize > g {
                    pairs.push(new.expect("a new pair"));
                    placed = true;
                }
                pairs.push(*e);
            }
            if !placed {
                pairs.push(new.expect("a new pair"));
            }
        }
        start.push(pairs.len() as u32);
        self.pairs = pairs;
        self.pair_start = start;
        // g's walls.
        let mut walls = Vec::new();
        walls_of(pos, &bodies[g], self.skin, domain, &mut walls);
        let (a, b) = (self.wall_start[g] as usize, self.wall_start[g + 1] as usize);
        let grown = walls.len() as i64 - (b - a) as i64;
        self.wall_pairs.splice(a..b, walls);
        for s in &mut self.wall_start[g + 1..] {
            *s = (*s as i64 + grown) as u32;
        }
    }

    /// What the parallel force path reads besides the pairs: each pair's owner i and the
    /// transposed list (for every particle, the pairs where it is j, in ascending pair order).
    pub fn build_gather(&mut self, n: usize) {
        self.pair_owner.clear();
        for (i, w) in self.pair_start.windows(2).enumerate() {
            self.pair_owner
                .extend(std::iter::repeat_n(i as u32, (w[1] - w[0]) as usize));
        }
        self.as_j_start.clear();
        self.as_j_start.resize(n + 1, 0);
        for e in &self.pairs {
            self.as_j_start[e.j as usize + 1] += 1;
        }
        for k in 0..n {
            self.as_j_start[k + 1] += self.as_j_start[k];
        }
        self.as_j_pairs.clear();
        self.as_j_pairs.resize(self.pairs.len(), 0);
        self.cell_of.clear();
        self.cell_of.extend_from_slice(&self.as_j_start[..n]);
        for (p, e) in self.pairs.iter().enumerate() {
            let slot = &mut self.cell_of[e.j as usize];
            self.as_j_pairs[*slot as usize] = p as u32;
            *slot += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// A loose polydisperse layer in a strip with grains on both periodic edges, a few fixed.
    fn layer(length: f64, n: usize, n_fixed: usize) -> (Vec<Body>, Domain) {
        let mut rng = Rng::new(7, 0);
        let bodies = (0..n + n_fixed)
            .map(|k| {
                let radius = rng.range(0.4, 0.6);
                // Every fifth grain hugs an edge of the period, where the stencil wraps.
                let x = match k % 5 {
                    0 => rng.range(0.0, 0.3),
                    1 => rng.range(length - 0.3, length),
                    _ => rng.range(0.0, length),
                };
                let mobile = k < n;
                Body {
                    pos: DVec2::new(x, rng.range(0.0, 12.0)),
                    radius,
                    inv_mass: if mobile { 1.0 / (radius * radius) } else { 0.0 },
                    ..Body::default()
                }
            })
            .collect();
        let domain = Domain {
            length,
            y_low: -10.0,
            y_high: 30.0,
            walls: Vec::new(),
            exit: None,
        };
        (bodies, domain)
    }

    /// The cell-grid list holds exactly the pairs a brute-force search finds (j > i, within
    /// r_i + r_j + skin, nearest periodic image), each once, with its shift and dashpot.
    #[test]
    fn list_matches_brute_force() {
        // 4.5 d gives the smallest grid (three cells across the period, all wrapping).
        for (length, skin) in [(4.5, 0.2), (9.0, 0.2), (13.7, 0.4), (25.0, 0.05)] {
            let (n, n_fixed) = (300, 20);
            let (bodies, domain) = layer(length, n, n_fixed);
            let mut nl = NeighborList::new(skin, false);
            nl.set_reference(&bodies);
            nl.build(&bodies, n, &domain, true);
            let mut total = 0;
            for i in 0..n {
                let mut found: Vec<(u32, f64, f64)> = nl.pairs
                    [nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize]
                    .iter()
                    .map(|e| (e.j, e.shift, e.root_mass))
                    .collect();
                found.sort_by_key(|e| e.0);
                let mut expected = Vec::new();
                for (k, bk) in bodies.iter().enumerate().skip(i + 1) {
                    let mut dx = bodies[i].pos.x - bk.pos.x;
                    let shift = if dx > 0.5 * length {
                        length
                    } else if dx < -0.5 * length {
                        -length
                    } else {
                        0.0
                    };
                    dx -= shift;
                    let dy = bodies[i].pos.y - bk.pos.y;
                    let reach = bodies[i].radius + bk.radius + skin;
                    if dx * dx + dy * dy < reach * reach {
                        let mi = 1.0 / bodies[i].inv_mass;
                        let m_eff = if k >= n {
                            mi
                        } else {
                            let mk = 1.0 / bk.inv_mass;
                            mi * mk / (mi + mk)
                        };
                        expected.push((k as u32, shift, m_eff.sqrt()));
                    }
                }
                assert_eq!(
                    found, expected,
                    "pairs of {i} (length {length}, skin {skin})"
                );
                total += expected.len();
            }
            assert!(total > n, "a dense enough layer to test: {total} pairs");
            // What the parallel path reads: each pair's owner, and the transposed list
            // (every pair once, under its j, ascending).
            for i in 0..n {
                let own = nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize;
                assert!(nl.pair_owner[own].iter().all(|&o| o as usize == i));
            }
            assert_eq!(nl.pair_owner.len(), nl.pairs.len());
            let mut seen = vec![false; nl.pairs.len()];
            for k in 0..bodies.len() {
                let js = &nl.as_j_pairs[nl.as_j_start[k] as usize..nl.as_j_start[k + 1] as usize];
                assert!(js.windows(2).all(|w| w[0] < w[1]));
                for &p in js {
                    assert_eq!(nl.pairs[p as usize].j as usize, k);
                    seen[p as usize] = true;
                }
            }
            assert!(seen.iter().all(|&s| s));
        }
    }

    /// What `reinsert` must give: the list `build` makes from the same references, entry for
    /// entry and bit for bit (pairs, rows, walls, the parallel path's gather), for grains put
    /// back anywhere: near the period's edges, among fixed disks, far above, one after another.
    #[test]
    fn a_reinserted_grain_gives_exactly_the_list_a_rebuild_gives() {
        let (length, skin) = (13.7, 0.3);
        let (n, n_fixed) = (300, 20);
        let (bodies, mut domain) = layer(length, n, n_fixed);
        domain.walls = vec![crate::domain::Wall::Segment {
            a: DVec2::new(0.0, 0.0),
            b: DVec2::new(6.0, 0.0),
        }];
        let mut nl = NeighborList::new(skin, true);
        nl.set_reference(&bodies);
        nl.build(&bodies, n, &domain, true);
        let mut rng = Rng::new(3, 0);
        for (step, g) in [0usize, 17, 299, 150, 1, 298, 17].into_iter().enumerate() {
            let pos = match step % 3 {
                0 => DVec2::new(rng.range(0.0, 0.2), rng.range(0.0, 12.0)),
                1 => DVec2::new(rng.range(length - 0.2, length), rng.range(0.0, 1.0)),
                _ => DVec2::new(rng.range(0.0, length), rng.range(0.0, 14.0)),
            };
            nl.reinsert(g, pos, &bodies, n, &domain);
            nl.build_gather(bodies.len());
            let mut rebuilt = NeighborList::new(skin, true);
            rebuilt.ref_pos = nl.ref_pos.clone();
            rebuilt.build(&bodies, n, &domain, true);
            assert_eq!(
                nl.pair_start, rebuilt.pair_start,
                "rows after reinserting {g}"
            );
            assert_eq!(nl.pairs, rebuilt.pairs, "pairs after reinserting {g}");
            assert_eq!(
                nl.wall_start, rebuilt.wall_start,
                "wall rows after reinserting {g}"
            );
            assert_eq!(
                nl.wall_pairs, rebuilt.wall_pairs,
                "walls after reinserting {g}"
            );
            assert_eq!(nl.pair_owner, rebuilt.pair_owner);
            assert_eq!(nl.as_j_start, rebuilt.as_j_start);
            assert_eq!(nl.as_j_pairs, rebuilt.as_j_pairs);
        }
        assert!(nl.wall_pairs.len() > 3, "some grains touch the wall");
    }

    #[test]
    fn sorted_rows_hold_the_same_pairs_as_the_scan_order() {
        let (bodies, domain) = layer(9.0, 300, 20);
        let built = |sorted| {
            let mut nl = NeighborList::new(0.2, sorted);
            nl.set_reference(&bodies);
            nl.build(&bodies, 300, &domain, false);
            nl
        };
        let (scan, sorted) = (built(false), built(true));
        assert_eq!(scan.pair_start, sorted.pair_start);
        for i in 0..300 {
            let row = scan.pair_start[i] as usize..scan.pair_start[i + 1] as usize;
            let mut a = scan.pairs[row.clone()].to_vec();
            a.sort_by_key(|e| e.j);
            assert_eq!(a, sorted.pairs[row.clone()]);
            assert!(sorted.pairs[row].windows(2).all(|w| w[0].j < w[1].j));
        }
    }
}
