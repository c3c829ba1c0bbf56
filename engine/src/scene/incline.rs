//! `incline` and `intruder`: a layer on a bumpy base of fixed disks, gravity tilted by theta.
//!
//! Base rule (drawn from stream 1 of the seed, or of `base_seed` where it is set, so it does not
//! depend on the grains): m =
//! round(length / 1.25) fixed disks of diameter d; centre spacings drawn uniform in [1.05, 1.45] d
//! and rescaled to sum to the period, redrawn until every rescaled spacing lies in [1.0, 1.5] d;
//! heights uniform in [0, j] d, j = `base_jitter` (0.3 by default, 0 for the intruder scene:
//! `INTRUDER_BASE_JITTER`). So base disks never
//! overlap, and every gap between neighbours (< sqrt(1.5² + j²) − 1: 0.53 d at the default,
//! 0.80 d at the largest j accepted, `MAX_BASE_JITTER` = 1) is narrower than the smallest grain
//! (0.9 d): nothing slips through, and the random heights and spacings leave no regular pockets.
//! j = 0 lays the disks on one line, still bumpy by their spacing.
//!
//! The intruder's surface (`IntruderSurface`): a smooth circular wall of the intruder's radius
//! R (the default), or a ring of fixed disks of diameter d like the base's, their centres
//! evenly spaced on the circle of radius R − d/2 (so their outer envelope has radius R), as
//! many as make the centre spacing nearest the base's mean 1.25 d: k = round(2π (R − 1/2) /
//! 1.25). For R = 5 that is 23 disks 1.23 d apart, a gap of 0.23 d between neighbours: no grain
//! enters. The ring's disks are fixed disks as the base's are, so a grain meets them through
//! the grain–grain law (the paper's "same values for grain-wall interactions").
//!
//! Preparation: a loose lattice above the base (skipping the intruder), released under the
//! tilted gravity at t = 0; the layer collapses and starts to flow (no separate settling phase).
//! From rest a layer needs hundreds to thousands of time units to accelerate to its steady
//! speed (1400 at 19.5° and 2250 at 13.5° in the quick profile's steady states), and it
//! approaches that speed from below so slowly that the steady criterion passes it early.
//! `start_speed` = U gives every grain of the lattice, on top of its random velocity, the
//! Bagnold profile U (1 − (1 − s)^{3/2}) at its fractional height s in the lattice (0 at the
//! lowest row, 1 at the highest): the layer then starts near its steady flow instead of at rest
//! (a "flowing start"; docs/history.md, "Flowing starts"). Each seed still gives its own configuration, but
//! every replica of an ensemble started so shares the start speed, and a layer's speed relaxes
//! slowly: 8 flowing replicas at 14.5° averaged 7 % faster than 8 prepared at rest and
//! scattered about half as much, so the paper profile does not start its ensembles so.

use crate::domain::{Domain, Wall};
use crate::error::EngineError;
use crate::particles::{Body, Disk};
use crate::rng::Rng;
use crate::scene::{packing, SceneSpec};
use glam::DVec2;
use serde::{Deserialize, Serialize};

const BASE_RADIUS: f64 = 0.5;
const BASE_MEAN_SPACING: f64 = 1.25;
/// The base disks' default height spread `base_jitter`, in d.
pub const DEFAULT_BASE_JITTER: f64 = 0.3;
/// The largest `base_jitter` accepted: the widest gap between base neighbours is then
/// sqrt(1.5² + 1²) − 1 = 0.80 d, still narrower than the smallest grain (0.9 d).
pub const MAX_BASE_JITTER: f64 = 1.0;
/// The highest point of any base disk at the default jitter.
pub const BASE_TOP: f64 = DEFAULT_BASE_JITTER + BASE_RADIUS;
/// The intruder scene's default `base_jitter`: a flat base (the disks' centres on one line),
/// the configuration the intruder scan's rule chose (docs/intruder-placement.md).
pub const INTRUDER_BASE_JITTER: f64 = 0.0;
/// The highest point of the intruder scene's default base.
pub const INTRUDER_BASE_TOP: f64 = INTRUDER_BASE_JITTER + BASE_RADIUS;
/// The centre spacing the intruder's ring of fixed disks comes nearest to (the base's mean).
const RING_SPACING: f64 = BASE_MEAN_SPACING;

/// The incline's parameters (`[incline]`; the intruder scene has them too).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InclineGeometry {
    /// Inclination in degrees.
    pub theta: f64,
    /// Period (base length) in x, in d.
    pub length: f64,
    /// Surface speed U of the Bagnold profile the preparation starts with, in √(g d); 0 (the
    /// default, left out of the file and so of every digest) starts the layer at rest.
    #[serde(default, skip_serializing_if = "at_rest")]
    pub start_speed: f64,
    /// The seed the bumpy base is drawn from; absent (the default, left out of the file and so
    /// of every digest), the scene's own seed. Set, every seed of an ensemble lays the same base
    /// and differs only in its grains: the paper's one bumpy base per case with "a different
    /// initial configuration" per run (docs/scenes.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_seed: Option<u64>,
    /// The base disks' centre heights are drawn uniform in [0, base_jitter] d: the base's
    /// roughness. 0.3 (`DEFAULT_BASE_JITTER`, the incline's default) is left out of the file
    /// and so of every digest; the intruder scene's default is `INTRUDER_BASE_JITTER`, and its
    /// file states a 0.3 (`SceneSpec::to_toml`).
    #[serde(
        default = "default_base_jitter",
        skip_serializing_if = "is_default_jitter"
    )]
    pub base_jitter: f64,
}

fn at_rest(speed: &f64) -> bool {
    *speed == 0.0
}

fn default_base_jitter() -> f64 {
    DEFAULT_BASE_JITTER
}

fn is_default_jitter(j: &f64) -> bool {
    *j == DEFAULT_BASE_JITTER
}

/// The largest `start_speed` accepted: far above any steady layer of the paper's angles (a
/// 56 d layer at 19.5° flows at a surface speed of ~50 √(g d)); larger is a typo.
pub const MAX_START_SPEED: f64 = 1000.0;

/// The Bagnold profile's shape at fractional height `s` in [0, 1]: 1 − (1 − s)^{3/2}, with
/// mean 3/5 over a uniform s.
pub fn bagnold_shape(s: f64) -> f64 {
    let below = 1.0 - s.clamp(0.0, 1.0);
    1.0 - below * libm::sqrt(below)
}

impl Default for InclineGeometry {
    fn default() -> Self {
        InclineGeometry {
            theta: 19.0,
            length: 25.0,
            start_speed: 0.0,
            base_seed: None,
            base_jitter: DEFAULT_BASE_JITTER,
        }
    }
}

/// What the intruder's surface is made of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntruderSurface {
    /// A smooth circular wall of the intruder's radius (grain–wall contacts).
    #[default]
    Wall,
    /// A ring of fixed disks of diameter d whose outer envelope is the intruder's radius
    /// (grain–grain contacts with fixed disks, as the base's).
    Ring,
}

impl IntruderSurface {
    /// The name a scene file and `--set intruder_surface` use.
    pub fn name(self) -> &'static str {
        match self {
            IntruderSurface::Wall => "wall",
            IntruderSurface::Ring => "ring",
        }
    }

    /// The surface a name means (None for another name).
    pub fn parse(text: &str) -> Option<IntruderSurface> {
        match text {
            "wall" => Some(IntruderSurface::Wall),
            "ring" => Some(IntruderSurface::Ring),
            _ => None,
        }
    }
}

fn is_wall(s: &IntruderSurface) -> bool {
    *s == IntruderSurface::Wall
}

/// The intruder: a fixed obstacle above the base, a rigid circular wall or a ring of fixed
/// disks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntruderGeometry {
    /// Radius of the intruder, in d.
    pub radius: f64,
    /// Height of the centre above y = 0 (the base disks' centres lie in [0, base_jitter] d).
    pub height: f64,
    /// x of the centre.
    pub x: f64,
    /// Its surface; the default (a smooth wall) is left out of the file and so of every digest.
    #[serde(default, skip_serializing_if = "is_wall")]
    pub surface: IntruderSurface,
}

impl Default for IntruderGeometry {
    fn default() -> Self {
        // Resting on the intruder scene's flat base: of the heights scanned (5.8–15 d at
        // 19.5°), resting had the least stagnant area, and of the configurations scanned the
        // flat base (`INTRUDER_BASE_JITTER`) the least (docs/intruder-placement.md).
        IntruderGeometry {
            radius: 5.0,
            height: 5.0 + INTRUDER_BASE_TOP,
            x: 12.5,
            surface: IntruderSurface::Wall,
        }
    }
}

impl InclineGeometry {
    /// The highest point of any base disk (`BASE_TOP` at the default jitter).
    pub fn base_top(&self) -> f64 {
        self.base_jitter + BASE_RADIUS
    }

    /// Height above which the loose lattice of mobile grains starts.
    fn layer_start(&self) -> f64 {
        self.base_jitter + 2.0 * BASE_RADIUS + 0.2
    }

    /// Checks the ranges (0 ≤ θ < 90°, the period against the interaction range, start_speed,
    /// base_jitter).
    pub fn validate(&self, spec: &SceneSpec) -> Result<(), EngineError> {
        if !(self.theta.is_finite() && (0.0..90.0).contains(&self.theta)) {
            return Err(EngineError::input(
                "theta",
                self.theta,
                "0 <= theta < 90 degrees (the paper flows steadily for 13.5..19.5)",
            ));
        }
        let min = 3.0 * (2.0 * spec.max_radius() + spec.numerics.skin);
        if !(self.length.is_finite() && self.length >= min.max(5.0) && self.length <= 1.0e6) {
            return Err(EngineError::input(
                "length",
                self.length,
                &format!("{:.2} <= length <= 1e6 d", min.max(5.0)),
            ));
        }
        if !(self.start_speed.is_finite() && (0.0..=MAX_START_SPEED).contains(&self.start_speed)) {
            return Err(EngineError::input(
                "start_speed",
                self.start_speed,
                &format!("0 <= start_speed <= {MAX_START_SPEED} (in sqrt(g d); 0 = from rest)"),
            ));
        }
        if !(self.base_jitter.is_finite() && (0.0..=MAX_BASE_JITTER).contains(&self.base_jitter)) {
            return Err(EngineError::input(
                "base_jitter",
                self.base_jitter,
                &format!(
                    "0 <= base_jitter <= {MAX_BASE_JITTER} d (wider gaps between base disks \
                     would let a grain through)"
                ),
            ));
        }
        Ok(())
    }
}

impl IntruderGeometry {
    /// The lowest centre height: the intruder rests on the highest possible base disk (no
    /// grain passes below it). Heights up to `radius + base_top + 1.1` leave a gap narrower
    /// than the largest grain; the placement scan (docs/intruder-placement.md) covers the
    /// whole range.
    pub fn lowest_height(&self, incline: &InclineGeometry) -> f64 {
        self.radius + incline.base_top()
    }

    /// The ring's fixed disks (none for a wall): diameter d, centres evenly spaced on the
    /// circle of radius R − 1/2 starting at angle 0, x wrapped into the period.
    pub fn ring_disks(&self, length: f64) -> Vec<Disk> {
        if self.surface != IntruderSurface::Ring {
            return Vec::new();
        }
        let centre_radius = self.radius - BASE_RADIUS;
        let circumference = 2.0 * std::f64::consts::PI * centre_radius;
        let k = libm::round(circumference / RING_SPACING).max(3.0) as usize;
        (0..k)
            .map(|j| {
                let angle = 2.0 * std::f64::consts::PI * j as f64 / k as f64;
                let x = (self.x + centre_radius * libm::cos(angle)).rem_euclid(length);
                let y = self.height + centre_radius * libm::sin(angle);
                Disk::at_rest(DVec2::new(x, y), BASE_RADIUS)
            })
            .collect()
    }

    /// Checks the intruder's radius, height (from resting on the base up to inside the layer)
    /// and x against the incline.
    pub fn validate(&self, spec: &SceneSpec, incline: &InclineGeometry) -> Result<(), EngineError> {
        if !(self.radius.is_finite()
            && self.radius >= 0.5
            && 2.0 * self.radius <= incline.length - 4.0)
        {
            return Err(EngineError::input(
                "intruder_radius",
                self.radius,
                &format!(
                    "0.5 <= radius <= (length - 4) / 2 = {} d",
                    (incline.length - 4.0) / 2.0
                ),
            ));
        }
        let lowest = self.lowest_height(incline);
        // The intruder must lie inside the settled layer (a loose lattice of the same grains
        // stands taller than the flowing layer, so this bound is generous, never too tight).
        let highest =
            packing::lattice_top(spec, incline.length, incline.layer_start(), spec.n as usize)
                - self.radius;
        if !(self.height.is_finite() && self.height >= lowest && self.height <= highest) {
            return Err(EngineError::input(
                "intruder_height",
                self.height,
                &format!(
                    "radius + base_jitter + 0.5 = {lowest} <= height <= {highest:.1} d (on the \
                     base's highest disk up to inside the layer of n grains)"
                ),
            ));
        }
        if !(self.x.is_finite() && (0.0..incline.length).contains(&self.x)) {
            return Err(EngineError::input(
                "intruder_x",
                self.x,
                &format!("0 <= x < length = {}", incline.length),
            ));
        }
        Ok(())
    }
}

fn layer_top(spec: &SceneSpec, g: &InclineGeometry, intruder: Option<&IntruderGeometry>) -> f64 {
    // Room for the lattice plus the rows skipped around an intruder.
    let extra = intruder.map_or(0.0, |i| 2.0 * i.radius + 2.0);
    packing::lattice_top(spec, g.length, g.layer_start(), spec.n as usize) + extra
}

pub fn domain(
    spec: &SceneSpec,
    g: &InclineGeometry,
    intruder: Option<&IntruderGeometry>,
) -> Domain {
    let walls = intruder
        .iter()
        .filter(|i| i.surface == IntruderSurface::Wall)
        .map(|i| Wall::Circle {
            center: DVec2::new(i.x, i.height),
            radius: i.radius,
        })
        .collect();
    Domain {
        length: g.length,
        y_low: -2.0,
        y_high: 2.0 * layer_top(spec, g, intruder) + 50.0,
        walls,
        exit: None,
    }
}

/// The scene's bumpy base: drawn from stream 1 of `base_seed` where it is set, else of the
/// scene's seed (the one rule for a prepared layer and for an init file that omits the base).
pub fn scene_base(spec: &SceneSpec, g: &InclineGeometry) -> Vec<Disk> {
    base_disks(g, &mut Rng::new(g.base_seed.unwrap_or(spec.seed), 1))
}

/// The base rule (module docs) drawn from `rng`.
pub fn base_disks(g: &InclineGeometry, rng: &mut Rng) -> Vec<Disk> {
    let length = g.length;
    let m = libm::round(length / BASE_MEAN_SPACING).max(3.0) as usize;
    let spacings = loop {
        let raw: Vec<f64> = (0..m).map(|_| rng.range(1.05, 1.45)).collect();
        let scale = length / raw.iter().sum::<f64>();
        let s: Vec<f64> = raw.iter().map(|x| x * scale).collect();
        if s.iter().all(|&x| (1.0..=1.5).contains(&x)) {
            break s;
        }
    };
    let mut x = 0.0;
    spacings
        .iter()
        .map(|s| {
            let d = Disk::at_rest(DVec2::new(x, rng.range(0.0, g.base_jitter)), BASE_RADIUS);
            x += s;
            d
        })
        .collect()
}

pub fn prepare(
    spec: &SceneSpec,
    g: &InclineGeometry,
    intruder: Option<&IntruderGeometry>,
    rng: &mut Rng,
) -> Result<(Vec<Disk>, Vec<Disk>), EngineError> {
    let mut base = scene_base(spec, g);
    if let Some(i) = intruder {
        base.extend(i.ring_disks(g.length));
    }
    let obstacle = intruder.cloned();
    let clear_of_intruder = move |p: DVec2, r: f64| {
        obstacle
            .as_ref()
            .is_none_or(|i| (p - DVec2::new(i.x, i.height)).length() > i.radius + r + 0.1)
    };
    let mut mobile = packing::loose_lattice(
        spec,
        rng,
        g.length,
        g.layer_start(),
        layer_top(spec, g, intruder) + 1.0,
        clear_of_intruder,
    )?;
    if g.start_speed > 0.0 {
        add_flowing_start(&mut mobile, g.start_speed);
    }
    Ok((mobile, base))
}

/// The lowest and the highest of `heights` (+∞ and −∞ when there are none).
fn height_range(heights: impl Iterator<Item = f64>) -> (f64, f64) {
    heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), y| {
        (low.min(y), high.max(y))
    })
}

/// Adds U · `bagnold_shape(s)` to every grain's v_x, s its fractional height in the lattice.
/// Draws nothing: the configuration is the seed's, only the mean flow is added.
fn add_flowing_start(mobile: &mut [Disk], surface_speed: f64) {
    let (low, high) = height_range(mobile.iter().map(|d| d.pos.y));
    let span = (high - low).max(f64::MIN_POSITIVE);
    for d in mobile {
        d.vel.x += surface_speed * bagnold_shape((d.pos.y - low) / span);
    }
}

/// The surface speed U whose Bagnold profile fits the mobile grains' v_x best (least squares
/// over the grains, each at its fractional height between the lowest and the highest grain):
/// the `start_speed` that starts a run at a steady state's flow. None without mobile grains or
/// height (otherwise the highest grain has shape 1, so the denominator is at least 1).
pub fn fitted_start_speed(mobile: &[Body]) -> Option<f64> {
    let (low, high) = height_range(mobile.iter().map(|b| b.pos.y));
    if high <= low {
        return None;
    }
    let (mut uv, mut uu) = (0.0, 0.0);
    for b in mobile {
        let shape = bagnold_shape((b.pos.y - low) / (high - low));
        uv += shape * b.vel.x;
        uu += shape * shape;
    }
    Some(uv / uu)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_incline(start_speed: &str) -> SceneSpec {
        let mut spec = SceneSpec::builtin("incline").unwrap();
        spec.set("n", "400").unwrap();
        spec.set("length", "20").unwrap();
        spec.set("start_speed", start_speed).unwrap();
        spec
    }

    #[test]
    fn a_flowing_start_adds_the_bagnold_profile_to_the_seeds_own_configuration() {
        let u = 40.0;
        let rest = small_incline("0").build().unwrap().state();
        let flowing = small_incline(&u.to_string()).build().unwrap().state();
        let (a, b) = (&rest.particles, &flowing.particles);
        assert_eq!(a.n_mobile, b.n_mobile);
        let mobile = a.n_mobile;
        let low = a.bodies[..mobile]
            .iter()
            .map(|p| p.pos.y)
            .fold(f64::INFINITY, f64::min);
        let high = a.bodies[..mobile]
            .iter()
            .map(|p| p.pos.y)
            .fold(f64::NEG_INFINITY, f64::max);
        for (p, q) in a.bodies.iter().zip(&b.bodies) {
            // Same positions, radii and vertical velocities: only the mean flow is added.
            assert_eq!((p.pos, p.radius, p.vel.y), (q.pos, q.radius, q.vel.y));
        }
        for (p, q) in a.bodies[..mobile].iter().zip(&b.bodies[..mobile]) {
            let expected = u * bagnold_shape((p.pos.y - low) / (high - low));
            assert!((q.vel.x - p.vel.x - expected).abs() < 1e-12);
        }
        // The base does not move.
        assert!(b.bodies[mobile..]
            .iter()
            .all(|p| p.vel == glam::DVec2::ZERO));
    }

    #[test]
    fn a_base_seed_lays_one_base_under_every_seed_and_is_absent_from_files_that_leave_it_out() {
        let with_seeds = |seed: &str, base: Option<&str>| {
            let mut spec = small_incline("0");
            spec.set("seed", seed).unwrap();
            if let Some(b) = base {
                spec.set("base_seed", b).unwrap();
            }
            spec
        };
        let parts = |spec: &SceneSpec| {
            let state = spec.build().unwrap().state();
            let p = state.particles;
            (
                p.bodies[..p.n_mobile].to_vec(),
                p.bodies[p.n_mobile..].to_vec(),
            )
        };
        let (grains_1, base_1) = parts(&with_seeds("1", None));
        // Two other seeds on seed 1's base: the same base, their own grains.
        let big = u64::MAX.to_string();
        for seed in ["2", big.as_str()] {
            let spec = with_seeds(seed, Some("1"));
            let (grains, base) = parts(&spec);
            assert_eq!(base, base_1, "seed {seed}");
            assert_ne!(grains, grains_1, "seed {seed}");
            // An init file that omits the base gets the same one (`fixed_disks`).
            let omitted: Vec<DVec2> = spec.fixed_disks().iter().map(|d| d.pos).collect();
            assert_eq!(omitted, base.iter().map(|b| b.pos).collect::<Vec<_>>());
            assert!(spec.to_toml().contains("base_seed = 1"));
            assert_eq!(SceneSpec::from_toml(&spec.to_toml()).unwrap(), spec);
            // Without it, the seed lays its own base.
            assert_ne!(parts(&with_seeds(seed, None)).1, base_1, "seed {seed}");
        }
        // Any u64 round-trips through the file (replica seeds lie above i64::MAX).
        let far = with_seeds("2", Some(&big));
        assert_eq!(SceneSpec::from_toml(&far.to_toml()).unwrap(), far);
        // Left out, it is in no file or digest: every existing spec keeps its bits.
        let plain = with_seeds("1", None);
        assert!(!plain.to_toml().contains("base_seed"));
        assert!(!plain.identity_toml().contains("base_seed"));
        // Set to the scene's own seed it lays the same world, but names another case.
        let explicit = with_seeds("1", Some("1"));
        assert_eq!(parts(&explicit), parts(&plain));
        assert!(!explicit.same_identity(&plain));
        let mut silo = SceneSpec::builtin("silo").unwrap();
        let e = silo.set("base_seed", "3").unwrap_err().to_string();
        assert!(e.contains("has no parameter base_seed"), "{e}");
        let e = plain
            .clone()
            .set("base_seed", "-1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("base_seed"), "{e}");
    }

    #[test]
    fn the_fitted_start_speed_recovers_the_profile_a_preparation_was_given() {
        let u = 25.0;
        let state = small_incline(&u.to_string()).build().unwrap().state();
        let mobile = &state.particles.bodies[..state.particles.n_mobile];
        let fitted = fitted_start_speed(mobile).unwrap();
        // The lattice's random velocities (uniform in ±0.5) are the only noise.
        assert!((fitted - u).abs() < 0.1, "{fitted}");
        let at_rest: Vec<Body> = mobile
            .iter()
            .map(|b| Body {
                vel: glam::DVec2::ZERO,
                ..*b
            })
            .collect();
        assert_eq!(fitted_start_speed(&at_rest), Some(0.0));
        assert_eq!(fitted_start_speed(&[]), None);
    }

    #[test]
    fn the_bagnold_shape_runs_from_zero_at_the_base_to_one_at_the_surface_with_mean_three_fifths() {
        assert_eq!(bagnold_shape(0.0), 0.0);
        assert_eq!(bagnold_shape(1.0), 1.0);
        assert_eq!(bagnold_shape(-1.0), 0.0);
        let n = 100_000;
        let mean = (0..n)
            .map(|k| bagnold_shape((k as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / n as f64;
        // ∫₀¹ 1 − (1 − s)^{3/2} ds = 1 − 2/5.
        assert!((mean - 0.6).abs() < 1e-9, "{mean}");
    }

    #[test]
    fn a_layer_at_rest_keeps_its_file_and_digest_and_a_bad_start_speed_is_refused_by_name() {
        let rest = small_incline("0");
        assert!(!rest.to_toml().contains("start_speed"));
        assert!(!rest.identity_toml().contains("start_speed"));
        // A partial file may set it: the defaults it is merged into leave it out.
        let partial = "version = 3\nkind = \"incline\"\n[incline]\nstart_speed = 5.0\n";
        let read = SceneSpec::from_toml(partial).unwrap();
        assert_eq!(read.geometry.incline().unwrap().start_speed, 5.0);
        let flowing = small_incline("12.5");
        assert!(flowing.to_toml().contains("start_speed = 12.5"));
        assert_eq!(SceneSpec::from_toml(&flowing.to_toml()).unwrap(), flowing);
        assert!(!rest.same_identity(&flowing));
        assert!(rest.same_identity(&flowing.at_rest()));
        for bad in ["-1", "NaN", "1e4", "inf"] {
            let e = small_incline("0")
                .set("start_speed", bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains("start_speed"), "{bad}: {e}");
        }
        let mut silo = SceneSpec::builtin("silo").unwrap();
        let e = silo.set("start_speed", "10").unwrap_err().to_string();
        assert!(e.contains("has no parameter start_speed"), "{e}");
    }

    fn intruder_spec(settings: &[(&str, &str)]) -> SceneSpec {
        let mut spec = SceneSpec::builtin("intruder").unwrap();
        for (k, v) in settings {
            spec.set(k, v).unwrap();
        }
        spec
    }

    #[test]
    fn the_ring_is_fixed_disks_of_diameter_d_enveloped_by_the_intruders_radius_clear_of_every_grain(
    ) {
        let spec = intruder_spec(&[("intruder_surface", "ring")]);
        let (g, i) = spec.geometry.intruder_scene().unwrap();
        let ring = i.ring_disks(g.length);
        // k = round(2π · 4.5 / 1.25) = 23, centres 2 · 4.5 · sin(π/23) = 1.227 d apart.
        assert_eq!(ring.len(), 23);
        let centre = DVec2::new(i.x, i.height);
        for (j, d) in ring.iter().enumerate() {
            assert_eq!(d.radius, 0.5);
            // The outer envelope: every disk's far edge lies on the circle of radius R.
            assert!(((d.pos - centre).length() + d.radius - i.radius).abs() < 1e-12);
            let next = ring[(j + 1) % ring.len()].pos;
            let gap = (next - d.pos).length() - 1.0;
            assert!((gap - (9.0 * libm::sin(std::f64::consts::PI / 23.0) - 1.0)).abs() < 1e-12);
            // Neighbours do not overlap and no grain (≥ 0.9 d) fits between them.
            assert!(gap > 0.0 && gap < 0.9, "{gap}");
        }
        let state = spec.build().unwrap().state();
        let p = &state.particles;
        // The ring's disks are fixed, after the base's; no rigid wall is left.
        assert_eq!(&p.bodies[p.bodies.len() - 23..].len(), &23);
        for (b, d) in p.bodies[p.bodies.len() - 23..].iter().zip(&ring) {
            assert_eq!((b.pos, b.radius, b.inv_mass), (d.pos, d.radius, 0.0));
        }
        assert!(spec.domain().walls.is_empty());
        // No mobile grain overlaps a ring disk (or sits inside the ring) at preparation.
        for m in &p.bodies[..p.n_mobile] {
            assert!((m.pos - centre).length() > i.radius + m.radius);
            for d in &ring {
                assert!((m.pos - d.pos).length() > m.radius + d.radius);
            }
        }
        // The wall leaves the file and digest as they were; the ring is written and read back.
        let wall = intruder_spec(&[]);
        assert!(!wall.to_toml().contains("surface"));
        assert!(spec.to_toml().contains("surface = \"ring\""));
        assert_eq!(SceneSpec::from_toml(&spec.to_toml()).unwrap(), spec);
        assert!(!spec.same_identity(&wall));
        assert!(wall
            .geometry
            .intruder()
            .unwrap()
            .ring_disks(25.0)
            .is_empty());
        let e = intruder_spec(&[])
            .set("intruder_surface", "rough")
            .unwrap_err()
            .to_string();
        assert!(e.contains("intruder_surface") && e.contains("ring"), "{e}");
    }

    #[test]
    fn the_base_keeps_its_gaps_closed_at_every_accepted_jitter_and_refuses_a_wider_one_by_name() {
        for j in [0.0, 0.1, 0.3, 0.6, MAX_BASE_JITTER] {
            let g = InclineGeometry {
                base_jitter: j,
                length: 56.0,
                ..InclineGeometry::default()
            };
            for seed in 0..20 {
                let disks = base_disks(&g, &mut Rng::new(seed, 1));
                let mut low = f64::INFINITY;
                let mut high = f64::NEG_INFINITY;
                for (k, d) in disks.iter().enumerate() {
                    low = low.min(d.pos.y);
                    high = high.max(d.pos.y);
                    let next = &disks[(k + 1) % disks.len()];
                    let mut dx = next.pos.x - d.pos.x;
                    if dx <= 0.0 {
                        dx += g.length;
                    }
                    assert!((1.0 - 1e-12..=1.5 + 1e-12).contains(&dx), "spacing {dx}");
                    let gap = libm::hypot(dx, next.pos.y - d.pos.y) - 1.0;
                    // No overlap, and narrower than the smallest grain (0.9 d).
                    assert!((-1e-12..0.9).contains(&gap), "j {j}: gap {gap}");
                }
                assert!(low >= 0.0 && high <= j, "j {j}: heights {low}..{high}");
                assert!(g.base_top() == j + 0.5);
            }
        }
        // The default's heights are the same draws as before the parameter existed.
        assert_eq!(InclineGeometry::default().base_top(), BASE_TOP);
        for bad in ["-0.1", "1.01", "NaN"] {
            let e = intruder_spec(&[])
                .set("base_jitter", bad)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("base_jitter") && e.contains("<= 1"),
                "{bad}: {e}"
            );
        }
        // A resting intruder follows the base's top; the default leaves the file as it was.
        let rough = intruder_spec(&[("base_jitter", "0.6")]);
        let i = rough.geometry.intruder().unwrap();
        assert_eq!(i.height, 5.0 + 0.6 + 0.5);
        assert!(rough.to_toml().contains("base_jitter = 0.6"));
        assert_eq!(SceneSpec::from_toml(&rough.to_toml()).unwrap(), rough);
        // The plain incline's default (0.3) is left out of its file, so of its digests; the
        // intruder scene's default base is flat, its intruder resting on it.
        let incline = SceneSpec::builtin("incline").unwrap();
        assert!(!incline.to_toml().contains("base_jitter"));
        let flat = intruder_spec(&[]);
        let (g, i) = flat.geometry.intruder_scene().unwrap();
        assert_eq!((g.base_jitter, i.height), (0.0, 5.5));
        assert_eq!(g.base_top(), INTRUDER_BASE_TOP);
        // An intruder on the old base (0.3, the incline's default) states it in its file.
        let old = intruder_spec(&[("base_jitter", "0.3")]);
        assert_eq!(old.geometry.intruder().unwrap().height, 5.8);
        assert!(old.to_toml().contains("base_jitter = 0.3"));
        assert_eq!(SceneSpec::from_toml(&old.to_toml()).unwrap(), old);
        let partial = "version = 3\nkind = \"intruder\"\n[incline]\nbase_jitter = 0.1\n";
        let read = SceneSpec::from_toml(partial).unwrap();
        assert_eq!(read.geometry.intruder().unwrap().height, 5.0 + 0.1 + 0.5);
        // A raised intruder keeps its height.
        let raised = intruder_spec(&[("intruder_height", "7.5"), ("base_jitter", "0.1")]);
        assert_eq!(raised.geometry.intruder().unwrap().height, 7.5);
    }

    #[test]
    fn a_frictionless_wall_slides_freely_and_an_unset_one_keeps_mu_p() {
        use crate::contact::{wall_force, ContactLaw};
        use crate::material::Material;
        let b = Body {
            pos: DVec2::new(0.0, 0.45),
            vel: DVec2::new(1.0, -0.1),
            omega: 0.0,
            radius: 0.5,
            inv_mass: 1.0,
            inv_inertia: 8.0,
        };
        let force =
            |m: &Material| wall_force(&b, DVec2::Y, 0.45, 1.0, &ContactLaw::new(m)).unwrap();
        let plain = Material::default();
        let same = Material {
            wall_friction: Some(plain.friction),
            ..Material::default()
        };
        let smooth = Material {
            wall_friction: Some(0.0),
            ..Material::default()
        };
        assert_ne!(force(&plain).force.x, 0.0);
        assert_eq!(force(&same), force(&plain));
        assert_eq!(force(&smooth).force.x, 0.0);
        assert_eq!(force(&smooth).force.y, force(&plain).force.y);
        let spec = intruder_spec(&[("wall_friction", "0")]);
        assert!(spec.to_toml().contains("wall_friction = 0"));
        assert!(!intruder_spec(&[]).to_toml().contains("wall_friction"));
        let e = intruder_spec(&[])
            .set("wall_friction", "-1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("wall_friction"), "{e}");
    }
}
