//! Every scene parameter that `--set KEY=VALUE` reaches, declared once: its flat key, its type,
//! what it takes, where it lives in the spec and which kinds have it. From this one table come
//! the typed `Setting` (what Rust code sets: `spec.apply(Setting::Theta(14.5))`), the parsing
//! of `--set` (`Setting::parse`), the key list that `grains scene show --keys` prints and the
//! one in docs/scenes.md (`markdown_table`, checked against the file by a test). A value is
//! checked against its type here (a wrong type gets the table's `allowed` text) and against its
//! range by `SceneSpec::validate` after it is set (a range that depends on other keys, such as
//! the orifice's on the width, is said there with the numbers in force); a test sets every key
//! out of its range and checks the message names the key.

use super::{Geometry, SceneSpec};
use crate::error::EngineError;
use crate::integrator::Scheme;

/// A value type of a parameter, as `--set` spells it.
trait Value: Sized {
    fn parse(text: &str) -> Option<Self>;
    /// As `--set` spells it; None for an unset optional value.
    fn show(&self) -> Option<String>;
}

impl Value for f64 {
    fn parse(text: &str) -> Option<f64> {
        text.parse().ok()
    }
    fn show(&self) -> Option<String> {
        // Shortest text that parses back to the same bits: 19.5 → "19.5", 18 → "18".
        Some(format!("{self}"))
    }
}

impl Value for u64 {
    fn parse(text: &str) -> Option<u64> {
        text.parse().ok()
    }
    fn show(&self) -> Option<String> {
        Some(self.to_string())
    }
}

impl Value for u32 {
    fn parse(text: &str) -> Option<u32> {
        text.parse().ok()
    }
    fn show(&self) -> Option<String> {
        Some(self.to_string())
    }
}

impl Value for bool {
    fn parse(text: &str) -> Option<bool> {
        text.parse().ok()
    }
    fn show(&self) -> Option<String> {
        Some(self.to_string())
    }
}

impl Value for Scheme {
    fn parse(text: &str) -> Option<Scheme> {
        Scheme::parse(text)
    }
    fn show(&self) -> Option<String> {
        Some(self.name().to_string())
    }
}

impl Value for super::IntruderSurface {
    fn parse(text: &str) -> Option<super::IntruderSurface> {
        super::IntruderSurface::parse(text)
    }
    fn show(&self) -> Option<String> {
        Some(self.name().to_string())
    }
}

/// An optional value (`base_seed`, `wall_friction`): `--set` always gives one; unset, it
/// shows as absent.
impl<T: std::str::FromStr + ToString + Copy> Value for Option<T> {
    fn parse(text: &str) -> Option<Option<T>> {
        text.parse().ok().map(Some)
    }
    fn show(&self) -> Option<String> {
        self.map(|v| v.to_string())
    }
}

/// The kind of scene lacks the parameter a setting names.
struct NotHere;

/// One row of the table: a parameter as `--set`, `scene show --keys` and the docs see it.
pub struct Parameter {
    /// The flat `--set` key.
    pub key: &'static str,
    /// What it takes: meaning, unit and range.
    pub allowed: &'static str,
    parse: fn(&str) -> Option<Setting>,
    current: fn(&SceneSpec) -> Option<String>,
}

impl Parameter {
    /// The parameter's value in `spec`, as `--set` would spell it (None: the scene's kind has
    /// no such parameter, or an optional one is unset).
    pub fn current(&self, spec: &SceneSpec) -> Option<String> {
        (self.current)(spec)
    }
}

/// Declares the table: `Variant(type) "key" "allowed", |spec| place` where `place` is the
/// spec's field (an `Option` of a mutable reference: None where the kind lacks it).
macro_rules! parameters {
    ($( $(#[$doc:meta])* $variant:ident($ty:ty) $key:literal $allowed:literal,
        |$s:ident| $place:expr; )*) => {
        /// One scene parameter with a typed value: what Rust code sets on a spec
        /// (`SceneSpec::apply`), and what a parsed `--set KEY=VALUE` is.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Setting {
            $( $(#[$doc])* $variant($ty), )*
        }

        /// Every parameter `--set` takes, in the order the help and the docs list them.
        pub const PARAMETERS: &[Parameter] = &[
            $( Parameter {
                key: $key,
                allowed: $allowed,
                parse: |text| <$ty as Value>::parse(text).map(Setting::$variant),
                current: |spec| {
                    // The place is a mutable borrow; reading works on a copy of the spec.
                    let mut copy = spec.clone();
                    let $s = &mut copy;
                    let place: Option<&mut $ty> = $place;
                    place.and_then(|v| Value::show(&*v))
                },
            }, )*
        ];

        impl Setting {
            /// The flat key of this setting.
            pub fn key(&self) -> &'static str {
                match self { $( Setting::$variant(_) => $key, )* }
            }

            /// The value as `--set` spells it (`KEY=` this parses back to the same setting).
            pub fn value_text(&self) -> String {
                match self { $( Setting::$variant(v) => Value::show(v).unwrap_or_default(), )* }
            }

            /// Writes the value into its place (unchecked: `SceneSpec::apply` validates).
            fn write(self, spec: &mut SceneSpec) -> Result<(), NotHere> {
                match self {
                    $( Setting::$variant(v) => {
                        let $s = &mut *spec;
                        let place: Option<&mut $ty> = $place;
                        *place.ok_or(NotHere)? = v;
                    } )*
                }
                Ok(())
            }
        }
    };
}

parameters! {
    /// Number of mobile grains.
    N(u32) "n" "number of mobile grains, integer 1 <= n <= 10 000 000", |s| Some(&mut s.n);
    /// Seed of the preparation.
    Seed(u64) "seed" "integer >= 0", |s| Some(&mut s.seed);
    /// Absolute timestep (0: from `dt_over_tc`).
    Dt(f64) "dt" "absolute timestep >= 0 (0 = from dt_over_tc)", |s| Some(&mut s.numerics.dt);
    /// Timestep as a fraction of the collision time t_c.
    DtOverTc(f64) "dt_over_tc" "dt / t_c > 0", |s| Some(&mut s.numerics.dt_over_tc);
    /// Integration scheme.
    Scheme(Scheme) "scheme" "velocity-verlet | symplectic-euler", |s| Some(&mut s.numerics.scheme);
    /// Verlet skin in d.
    Skin(f64) "skin" "Verlet skin in d, 0 < skin <= 1", |s| Some(&mut s.numerics.skin);
    /// Overlap (in d) above which a run faults.
    MaxOverlap(f64) "max_overlap" "fault threshold in d, 0 < x < 1",
        |s| Some(&mut s.numerics.max_overlap);
    /// Grains above which the block-parallel force path is used (changes no bit).
    ParallelThreshold(u32) "parallel_threshold" "integer >= 0",
        |s| Some(&mut s.numerics.parallel_threshold);
    /// Threads below which the parallel force path is not used (changes no bit).
    ParallelMinThreads(u32) "parallel_min_threads" "integer >= 1",
        |s| Some(&mut s.numerics.parallel_min_threads);
    /// Whether dt above the stable limits is refused.
    DtGuard(bool) "dt_guard" "true | false (false only to measure stability limits)",
        |s| Some(&mut s.numerics.dt_guard);
    /// Normal stiffness (m g / d).
    Kn(f64) "kn" "normal stiffness 1 <= kn <= 1e12 (m g / d)", |s| Some(&mut s.material.kn);
    /// Normal restitution of every pair.
    Restitution(f64) "restitution" "0 < e <= 1", |s| Some(&mut s.material.restitution);
    /// Coulomb friction coefficient μ_p.
    Friction(f64) "friction" "mu_p >= 0", |s| Some(&mut s.material.friction);
    /// Coulomb friction of grain–wall contacts μ_w (unset: μ_p).
    WallFriction(Option<f64>) "wall_friction"
        "mu_w >= 0 of grain-wall contacts (the intruder's wall, the silo's walls; default: mu_p)",
        |s| Some(&mut s.material.wall_friction);
    /// Tangential dashpot rate γ_t in sqrt(g/d).
    GammaT(f64) "gamma_t"
        "tangential dashpot rate >= 0 in sqrt(g/d), c_t = gamma_t m_eff (3 gamma_t dt <= 1)",
        |s| Some(&mut s.material.gamma_t);
    /// Cut the normal force at zero at the end of a contact.
    ClampAttractive(bool) "clamp_attractive" "true | false",
        |s| Some(&mut s.material.clamp_attractive);
    /// Half-width of the uniform diameter distribution.
    Polydispersity(f64) "polydispersity" "0 <= p < 0.5", |s| Some(&mut s.polydispersity);
    /// Period in x, in d.
    Length(f64) "length" "box/incline/intruder/plane-shear: period in x, in d",
        |s| match &mut s.geometry {
        Geometry::Box(b) => Some(&mut b.length),
        Geometry::Incline(g) | Geometry::Intruder(g, _) => Some(&mut g.length),
        Geometry::PlaneShear(p) => Some(&mut p.length),
        Geometry::Silo(_) => None,
    };
    /// Inclination in degrees.
    Theta(f64) "theta" "incline/intruder: angle in degrees, 0 <= theta < 90",
        |s| s.geometry.incline_mut().map(|g| &mut g.theta);
    /// Surface speed of the Bagnold profile a preparation starts with.
    StartSpeed(f64) "start_speed"
        "incline/intruder: surface speed of the Bagnold profile the preparation starts with, 0 <= U <= 1000 sqrt(g d) (0 = at rest)",
        |s| s.geometry.incline_mut().map(|g| &mut g.start_speed);
    /// Seed the bumpy base is drawn from.
    BaseSeed(Option<u64>) "base_seed"
        "incline/intruder: integer >= 0, the seed the bumpy base is drawn from (default: the scene's seed)",
        |s| s.geometry.incline_mut().map(|g| &mut g.base_seed);
    /// Height spread of the base disks' centres, in d.
    BaseJitter(f64) "base_jitter"
        "incline/intruder: the base disks' centre heights spread uniform in [0, j], 0 <= j <= 1 d (default 0.3, the intruder scene 0; a resting intruder follows the base's top)",
        |s| s.geometry.incline_mut().map(|g| &mut g.base_jitter);
    /// Intruder radius in d.
    IntruderRadius(f64) "intruder_radius"
        "intruder: radius in d, 0.5 <= R <= (length - 4) / 2 (a height left resting on the base, radius + base_jitter + 0.5, follows it)",
        |s| s.geometry.intruder_mut().map(|i| &mut i.radius);
    /// Height of the intruder's centre above y = 0, in d.
    IntruderHeight(f64) "intruder_height"
        "intruder: height of the centre above y = 0, in d (the base's top is at base_jitter + 0.5, 0.5 d by default; resting on it: radius + 0.5)",
        |s| s.geometry.intruder_mut().map(|i| &mut i.height);
    /// x of the intruder's centre, in d.
    IntruderX(f64) "intruder_x" "intruder: x of the centre, in d",
        |s| s.geometry.intruder_mut().map(|i| &mut i.x);
    /// The intruder's surface.
    IntruderSurface(super::IntruderSurface) "intruder_surface"
        "intruder: wall (a smooth circular wall, default) | ring (fixed disks of diameter d, centres on radius R - 0.5, spacing nearest 1.25 d)",
        |s| s.geometry.intruder_mut().map(|i| &mut i.surface);
    /// Orifice width D_o in d.
    Orifice(f64) "orifice" "silo: D_o in d, 6 < D_o < width - 2 cutoff (the base needs length on each side)",
        |s| s.geometry.silo_mut().map(|g| &mut g.orifice);
    /// Silo width in d.
    Width(f64) "width" "silo: width in d, 20 <= W <= 1e5", |s| s.geometry.silo_mut().map(|g| &mut g.width);
    /// Height at which discharged grains are reinserted, in d.
    FillHeight(f64) "fill_height" "silo: fill height in d, 5 <= H <= 1e5",
        |s| s.geometry.silo_mut().map(|g| &mut g.fill_height);
    /// The plane-shear top wall's speed V in x, in sqrt(g d).
    ShearSpeed(f64) "shear_speed"
        "plane-shear: the top wall's speed V in x, 0 <= V <= 1000 sqrt(g d)",
        |s| s.geometry.plane_shear_mut().map(|g| &mut g.shear_speed);
    /// The normal pressure the plane-shear top wall is held at, in m g / d.
    Pressure(f64) "pressure"
        "plane-shear: normal pressure P on the top wall, 1e-3 <= P <= kn / 100 m g / d",
        |s| s.geometry.plane_shear_mut().map(|g| &mut g.pressure);
    /// The plane-shear top wall's mass, in m.
    WallMass(f64) "wall_mass" "plane-shear: the top wall's mass M, 0.1 <= M <= 1e6 m",
        |s| s.geometry.plane_shear_mut().map(|g| &mut g.wall_mass);
}

impl Setting {
    /// Parses `--set KEY=VALUE`'s two halves: an unknown key names the keys there are; a
    /// value of the wrong type names what the key takes.
    pub fn parse(key: &str, value: &str) -> Result<Setting, EngineError> {
        let p = parameter(key)?;
        (p.parse)(value).ok_or_else(|| EngineError::input(key, value, p.allowed))
    }
}

/// The table's row of `key`.
pub fn parameter(key: &str) -> Result<&'static Parameter, EngineError> {
    PARAMETERS.iter().find(|p| p.key == key).ok_or_else(|| {
        let keys: Vec<&str> = PARAMETERS.iter().map(|p| p.key).collect();
        EngineError::input("--set key", key, &keys.join(", "))
    })
}

impl SceneSpec {
    /// Sets one typed parameter, then validates the whole spec (a value out of its range is
    /// refused with the table's `allowed` text, a key the scene's kind lacks is named, and
    /// either way the spec is left as it was).
    pub fn apply(&mut self, setting: Setting) -> Result<(), EngineError> {
        let kind = self.kind();
        // Into a copy first: a refused value leaves the spec as it was.
        let mut next = self.clone();
        setting.write(&mut next).map_err(|NotHere| {
            EngineError::Scene(format!(
                "--set {}: scene {} has no parameter {}",
                setting.key(),
                kind.name(),
                setting.key()
            ))
        })?;
        // An intruder left resting on the base (its default height, radius + the base's top)
        // stays resting when its radius or the base's jitter changes; a height set otherwise
        // is kept.
        if matches!(setting, Setting::IntruderRadius(_) | Setting::BaseJitter(_)) {
            if let (Some((g, i)), Some((next_g, _))) = (
                self.geometry.intruder_scene(),
                next.geometry.intruder_scene(),
            ) {
                if i.height == i.lowest_height(g) {
                    let resting = next_g.clone();
                    if let Some(j) = next.geometry.intruder_mut() {
                        j.height = j.lowest_height(&resting);
                    }
                }
            }
        }
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// Sets one parameter by its flat `--set` key and its text (`Setting::parse`, then
    /// `apply`).
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), EngineError> {
        self.apply(Setting::parse(key, value)?)
    }
}

/// The `--set` keys as a Markdown table (key, what it takes), as docs/scenes.md lists them.
pub fn markdown_table() -> String {
    let mut out = String::from("| `--set` key | takes |\n|---|---|\n");
    for p in PARAMETERS {
        out.push_str(&format!(
            "| `{}` | {} |\n",
            p.key,
            p.allowed.replace('|', "\\|")
        ));
    }
    out
}
