//! `incline` and `intruder`: a layer on a bumpy base of fixed disks, gravity tilted by theta.
//!
//! Base rule (drawn from stream 1 of the seed, or of `base_seed` where it is set, so it does not
//! depend on the grains): m =
//! round(length / 1.25) fixed disks of diameter d; centre spacings drawn uniform in [1.05, 1.45] d
//! and rescaled to sum to the period, redrawn until every rescaled spacing lies in [1.0, 1.5] d;
//! heights uniform in [0, 0.3] d. So base disks never overlap, and every gap between neighbours
//! (< sqrt(1.5² + 0.3²) − 1 = 0.53 d) is narrower than the smallest grain (0.9 d): nothing slips
//! through, and the random heights and spacings leave no regular pockets.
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
const BASE_HEIGHT_JITTER: f64 = 0.3;
/// The highest point of any base disk.
pub const BASE_TOP: f64 = BASE_HEIGHT_JITTER + BASE_RADIUS;
/// Height above which the loose lattice of mobile grains starts.
const LAYER_START: f64 = BASE_HEIGHT_JITTER + 2.0 * BASE_RADIUS + 0.2;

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
}

fn at_rest(speed: &f64) -> bool {
    *speed == 0.0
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
        }
    }
}

/// The intruder: a fixed disk (a rigid circular wall) above the base.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntruderGeometry {
    /// Radius of the intruder, in d.
    pub radius: f64,
    /// Height of the centre above y = 0 (the base disks' centres lie in [0, 0.3] d).
    pub height: f64,
    /// x of the centre.
    pub x: f64,
}

impl Default for IntruderGeometry {
    fn default() -> Self {
        // Resting on the base: of the heights scanned (5.8–15 d at 19.5°), the one with the
        // least stagnant area; none makes the flow just above it extensional
        // (docs/intruder-placement.md).
        IntruderGeometry {
            radius: 5.0,
            height: 5.0 + BASE_TOP,
            x: 12.5,
        }
    }
}

impl InclineGeometry {
    /// Checks the ranges (0 ≤ θ < 90°, the period against the interaction range, start_speed).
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
        Ok(())
    }
}

impl IntruderGeometry {
    /// The lowest centre height: the intruder rests on the highest possible base disk (no
    /// grain passes below it). Heights up to `radius + 0.8 + 1.1` leave a gap narrower than the
    /// largest grain; the placement scan (docs/intruder-placement.md) covers the whole range.
    pub fn lowest_height(&self) -> f64 {
        self.radius + BASE_TOP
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
        let lowest = self.lowest_height();
        // The intruder must lie inside the settled layer (a loose lattice of the same grains
        // stands taller than the flowing layer, so this bound is generous, never too tight).
        let highest =
            packing::lattice_top(spec, incline.length, LAYER_START, spec.n as usize) - self.radius;
        if !(self.height.is_finite() && self.height >= lowest && self.height <= highest) {
            return Err(EngineError::input(
                "intruder_height",
                self.height,
                &format!(
                    "radius + 0.8 = {lowest} <= height <= {highest:.1} d (on the base's highest \
                     disk up to inside the layer of n grains)"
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
    packing::lattice_top(spec, g.length, LAYER_START, spec.n as usize) + extra
}

pub fn domain(
    spec: &SceneSpec,
    g: &InclineGeometry,
    intruder: Option<&IntruderGeometry>,
) -> Domain {
    let walls = intruder
        .iter()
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
            let d = Disk::at_rest(
                DVec2::new(x, rng.range(0.0, BASE_HEIGHT_JITTER)),
                BASE_RADIUS,
            );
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
    let base = scene_base(spec, g);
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
        LAYER_START,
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
}
