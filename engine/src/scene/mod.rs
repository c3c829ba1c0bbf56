//! Scene specifications (serde/TOML) and the builders that turn a spec and its seed into a
//! `World`. `grains scene show NAME` prints a spec with every default filled in; `--set k=v`
//! edits one field by its flat key (see `SceneSpec::set`).

mod boxed;
mod geometry;
mod incline;
pub mod init;
pub mod packing;
mod plane_shear;
pub mod settings;
mod silo;

use crate::domain::Domain;
use crate::error::EngineError;
use crate::material::Material;
use crate::particles::{Disk, Particles};
use crate::rng::Rng;
use crate::world::{World, WorldConfig};
use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::integrator::Scheme;
pub use crate::numerics::{NumericsPreset, NumericsSpec};
pub use boxed::BoxGeometry;
pub use geometry::Geometry;
use geometry::SceneFile;
pub use incline::{
    bagnold_shape, fitted_start_speed, InclineGeometry, IntruderGeometry, IntruderSurface,
    BASE_TOP, DEFAULT_BASE_JITTER, INTRUDER_BASE_JITTER, INTRUDER_BASE_TOP,
};
pub use plane_shear::PlaneShearGeometry;
pub use settings::{Setting, PARAMETERS};
pub use silo::SiloGeometry;

/// The built-in scene kinds (the `kind` key, lowercase in files).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneKind {
    /// A pile settling on a flat floor, periodic in x (core tests).
    Box,
    /// A layer flowing down a bumpy incline of fixed disks (the paper's Fig. 1a).
    Incline,
    /// The incline with a fixed circular intruder in the layer (the paper's Fig. 1b).
    Intruder,
    /// A planar silo with a centred orifice and reinsertion (the paper's Fig. 1c).
    Silo,
    /// Simple shear without gravity between two rough walls, the top one driven and held at a
    /// set pressure (`plane_shear.rs`).
    #[serde(rename = "plane-shear")]
    PlaneShear,
}

impl SceneKind {
    /// Every kind's name, as messages and help list them: `box | incline | …`.
    pub fn names() -> String {
        let names: Vec<&str> = SceneKind::ALL.iter().map(|k| k.name()).collect();
        names.join(" | ")
    }

    /// Every kind.
    pub const ALL: [SceneKind; 5] = [
        SceneKind::Box,
        SceneKind::Incline,
        SceneKind::Intruder,
        SceneKind::Silo,
        SceneKind::PlaneShear,
    ];

    /// The kind's name in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Box => "box",
            SceneKind::Incline => "incline",
            SceneKind::Intruder => "intruder",
            SceneKind::Silo => "silo",
            SceneKind::PlaneShear => "plane-shear",
        }
    }

    /// A one-line description of the kind (for listings).
    pub fn description(self) -> &'static str {
        match self {
            SceneKind::Box => "settling pile on a flat floor, periodic in x (core tests)",
            SceneKind::Incline => {
                "layer flowing down a bumpy incline of fixed disks (paper Fig. 1a)"
            }
            SceneKind::Intruder => "bumpy incline with a fixed disk of radius 5 d (paper Fig. 1b)",
            SceneKind::Silo => "planar silo with a centred orifice and reinsertion (paper Fig. 1c)",
            SceneKind::PlaneShear => {
                "simple shear without gravity between rough walls, the top one at a set speed \
                 and pressure (da Cruz et al. 2005)"
            }
        }
    }
}

/// The scene-file format this build reads and writes (the `version` key). 2: the friction law
/// `c_t = gamma_t m_eff` (format 1 had `tangential_damping`, c_t = ratio · c_n, which changed
/// with k_n), speed-only settings outside the spec identity, partial files filled from the
/// built-in defaults of their kind. 3: the intruder's default height moved from 8 d to resting
/// on the base (`radius + BASE_TOP` = 5.8 d, chosen by the placement scan:
/// docs/intruder-placement.md); a format-2 file is read as it was meant (migrated) unless it
/// is an intruder scene that left the height to the default, which is refused. 4: the intruder
/// scene's default base became flat (`base_jitter` 0.3 → 0, `INTRUDER_BASE_JITTER`; the
/// plain incline keeps 0.3) and its resting intruder followed it (5.8 → 5.5 d), chosen by
/// the configuration scan (docs/intruder-placement.md); an older intruder file that leaves
/// `base_jitter` to the default is refused, naming the line that keeps its old base; a
/// complete older file (every required key written; a jitter of 0.3 was left out as the
/// default) means the 0.3 it was written with.
pub const SCENE_FORMAT: u32 = 4;

/// The format number an identity TOML (`SceneSpec::identity_toml`, what accumulator headers and
/// ensemble digests hash) states. A complete file reads the same under every format from 2 on
/// (`to_toml` writes every value a format step moved: an intruder's base jitter always), so this
/// stays 3 across later format steps and a scene they did not change keeps its digests.
pub const IDENTITY_FORMAT: u32 = 3;
// An identity never states a format this build cannot read.
const _: () = assert!(IDENTITY_FORMAT <= SCENE_FORMAT);

/// A full scene: which geometry, its parameters, the grains, the material and the numerics.
/// Read and written as `SceneFile` (the flat TOML layout); a spec always has its kind's tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SceneFile", into = "SceneFile")]
pub struct SceneSpec {
    /// Scene-file format (`SCENE_FORMAT`); files of another version are refused with a message.
    pub version: u32,
    /// Seed of the scene's preparation and of the world's random stream.
    pub seed: u64,
    /// Number of mobile grains.
    pub n: u32,
    /// Half-width of the uniform diameter distribution: diameters in [1 − p, 1 + p] d.
    pub polydispersity: f64,
    /// Numerical settings (`[numerics]`).
    pub numerics: NumericsSpec,
    /// Contact-law parameters (`[material]`).
    pub material: Material,
    /// The kind's geometry and its parameters.
    pub geometry: Geometry,
}

impl TryFrom<SceneFile> for SceneSpec {
    type Error = EngineError;
    fn try_from(f: SceneFile) -> Result<SceneSpec, EngineError> {
        let geometry = Geometry::from_tables(
            f.kind,
            f.box_geometry,
            f.incline,
            f.intruder,
            f.silo,
            f.plane_shear,
        )?;
        Ok(SceneSpec {
            version: f.version,
            seed: f.seed,
            n: f.n,
            polydispersity: f.polydispersity,
            numerics: f.numerics,
            material: f.material,
            geometry,
        })
    }
}

impl From<SceneSpec> for SceneFile {
    fn from(s: SceneSpec) -> SceneFile {
        let kind = s.kind();
        let (box_geometry, incline, intruder, silo, plane_shear) = s.geometry.into_tables();
        SceneFile {
            version: s.version,
            kind,
            seed: s.seed,
            n: s.n,
            polydispersity: s.polydispersity,
            numerics: s.numerics,
            material: s.material,
            box_geometry,
            incline,
            intruder,
            silo,
            plane_shear,
        }
    }
}

/// Upper bound on the number of grains of a scene (about 1.5 GB of state and lists).
pub const MAX_GRAINS: u32 = 10_000_000;

impl SceneSpec {
    /// The built-in scene called `name`, with every default.
    pub fn builtin(name: &str) -> Result<SceneSpec, EngineError> {
        let kind = SceneKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                EngineError::input(
                    "scene",
                    name,
                    "box | incline | intruder | silo | plane-shear",
                )
            })?;
        Ok(SceneSpec {
            version: SCENE_FORMAT,
            seed: 1,
            n: match kind {
                SceneKind::Box => 600,
                SceneKind::Incline | SceneKind::Intruder => 1500,
                SceneKind::Silo => 3000,
                SceneKind::PlaneShear => 400,
            },
            polydispersity: 0.1,
            numerics: NumericsSpec::default(),
            material: Material::default(),
            geometry: Geometry::default_of(kind),
        })
    }

    /// Parses a scene file: `version` must be `SCENE_FORMAT`; `kind` is required and every other
    /// key may be left out (it then takes the built-in default of that kind, which `grains
    /// scene show` prints); unknown keys are refused.
    pub fn from_toml(text: &str) -> Result<SceneSpec, EngineError> {
        // A complete file of this format parses directly (this keeps u64 seeds above i64::MAX,
        // which replica seeds are and which a TOML table of i64 integers cannot hold).
        if let Ok(mut spec) = toml::from_str::<SceneSpec>(text) {
            // A complete format-2 or -3 file states the intruder's height and (left out) means
            // the base jitter of its format, 0.3, which is the key's serde default: it means
            // what it meant. A complete file of this format that leaves the jitter out means
            // its kind's default.
            if (2..=SCENE_FORMAT).contains(&spec.version) {
                if spec.version == SCENE_FORMAT && !states_base_jitter(text) {
                    let builtin = SceneSpec::builtin(spec.kind().name())?;
                    if let (Some(g), Some(d)) =
                        (spec.geometry.incline_mut(), builtin.geometry.incline())
                    {
                        g.base_jitter = d.base_jitter;
                    }
                }
                spec.version = SCENE_FORMAT;
                spec.validate()?;
                return Ok(spec);
            }
        }
        let mut table: toml::Table = text.parse().map_err(|e| toml_error(text, &e))?;
        check_version(&table)?;
        table.insert("version".into(), toml::Value::Integer(SCENE_FORMAT as i64));
        let kind =
            match table.get("kind") {
                Some(toml::Value::String(k)) => k.clone(),
                _ => return Err(EngineError::Scene(
                    "scene TOML: missing `kind` (box | incline | intruder | silo | plane-shear)"
                        .into(),
                )),
            };
        let defaults = SceneSpec::builtin(&kind)?;
        let mut merged: toml::Table = toml::Table::try_from(&defaults)
            .map_err(|e| EngineError::Scene(format!("scene defaults: {e}")))?;
        if let Some(material) = table.get("material").and_then(|m| m.as_table()) {
            if material.contains_key("tangential_damping") {
                return Err(EngineError::Scene(
                    "scene TOML: material.tangential_damping (c_t as a multiple of c_n, format 1) \
                     was replaced by gamma_t (c_t = gamma_t m_eff, absolute, sqrt(g/d))"
                        .into(),
                ));
            }
        }
        // A file that gives the intruder's radius or the base's jitter but not the height
        // leaves the intruder resting on the base (the default's rule, radius + the base's
        // top), as `--set intruder_radius` and `--set base_jitter` do.
        if kind == "intruder" {
            let number = |v: &toml::Value| match v {
                toml::Value::Float(f) => Some(*f),
                toml::Value::Integer(k) => Some(*k as f64),
                _ => None,
            };
            let jitter = table
                .get("incline")
                .and_then(|g| g.get("base_jitter"))
                .and_then(number);
            if let Some(i) = table.get_mut("intruder").and_then(|i| i.as_table_mut()) {
                let radius = i.get("radius").and_then(number);
                if (radius.is_some() || jitter.is_some()) && !i.contains_key("height") {
                    let top = jitter.map_or(INTRUDER_BASE_TOP, |j| j + 0.5);
                    let r = radius.unwrap_or(IntruderGeometry::default().radius);
                    i.insert("height".into(), toml::Value::Float(r + top));
                }
            } else if let Some(j) = jitter {
                let mut i = toml::Table::new();
                let r = IntruderGeometry::default().radius;
                i.insert("height".into(), toml::Value::Float(r + j + 0.5));
                table.insert("intruder".into(), toml::Value::Table(i));
            }
        }
        merge_into(&mut merged, std::mem::take(&mut table));
        let spec: SceneSpec = merged.try_into().map_err(|e: toml::de::Error| {
            EngineError::Scene(format!("scene TOML: {}", e.message()))
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// The spec as a scene-file TOML (the flat `SceneFile` layout, every value written).
    pub fn to_toml(&self) -> String {
        let text = toml::to_string(self).expect("a scene spec always serialises");
        // The file leaves out a base jitter of 0.3 (the plain incline's default, so the
        // incline's digests keep their bits); an intruder scene's default is another, so its
        // file states a 0.3 jitter.
        match self.geometry.intruder_scene() {
            Some((g, _)) if g.base_jitter == DEFAULT_BASE_JITTER => text.replacen(
                "[incline]\n",
                &format!("[incline]\nbase_jitter = {DEFAULT_BASE_JITTER:?}\n"),
                1,
            ),
            _ => text,
        }
    }

    /// The spec with every setting that cannot change a bit of a run reset to its default:
    /// `parallel_threshold` and `parallel_min_threads` (the block-parallel force pass gives the
    /// serial pass's bits for any block size and thread count: `forces.rs` tests) and `dt_guard`
    /// (it only refuses). Two specs with the same identity give the same bits; the shipped
    /// states' check, accumulator headers and ensemble digests use it.
    pub fn identity(&self) -> SceneSpec {
        let d = NumericsSpec::default();
        let mut s = self.clone();
        // A complete spec holds every value: its format number changes no bit (it only says
        // how a partial file was filled in), so the identity states one fixed format and the
        // digests of scenes a format step did not touch keep their bits.
        s.version = IDENTITY_FORMAT;
        s.numerics.parallel_threshold = d.parallel_threshold;
        s.numerics.parallel_min_threads = d.parallel_min_threads;
        s.numerics.dt_guard = d.dt_guard;
        s
    }

    /// TOML of `identity()`: what digests of a spec are taken over.
    pub fn identity_toml(&self) -> String {
        self.identity().to_toml()
    }

    /// Whether two specs give the same bits (they differ at most in speed-only settings).
    pub fn same_identity(&self, other: &SceneSpec) -> bool {
        self.identity() == other.identity()
    }

    /// The spec with its preparation's flowing start taken off (`start_speed` = 0): the same
    /// case started at rest.
    pub fn at_rest(&self) -> SceneSpec {
        let mut spec = self.clone();
        if let Some(g) = spec.geometry.incline_mut() {
            g.start_speed = 0.0;
        }
        spec
    }

    /// The spec with its base drawn from its own seed (`base_seed` left out): the same case on
    /// the bases of its seeds.
    pub fn on_own_base(&self) -> SceneSpec {
        let mut spec = self.clone();
        if let Some(g) = spec.geometry.incline_mut() {
            g.base_seed = None;
        }
        spec
    }

    /// Whether two specs are the same case apart from their seeds (two ensembles of it, or a
    /// mother state and the ensemble branched from it).
    pub fn same_case(&self, other: &SceneSpec) -> bool {
        let mut reseeded = other.clone();
        reseeded.seed = self.seed;
        self.same_identity(&reseeded)
    }

    /// Applies a numerics profile: `paper` = the paper's settings (k_n = 1e6 m g/d, dt = t_c/50,
    /// velocity Verlet); `fast` = the paper's stiffness at a 5 times longer step (k_n = 1e6,
    /// dt = t_c/10): it answers like the paper's on long side-by-side runs of the incline, the
    /// intruder and the silo (docs/numerics-comparison.md); `soft` = k_n = 1e5, dt = t_c/20 (the
    /// fast profile until that test: the friction dashpot acts over a 3.2 times longer contact in
    /// these grains, and their layers flow 20–30 % slower; the calibration scans were made with it).
    pub fn apply_numerics(&mut self, preset: NumericsPreset) -> Result<(), EngineError> {
        let (kn, dt_over_tc) = match preset {
            NumericsPreset::Paper => (1e6, 0.02),
            NumericsPreset::Fast => (1e6, 0.1),
            NumericsPreset::Soft => (1e5, 0.05),
        };
        self.apply(Setting::Kn(kn))?;
        self.apply(Setting::Dt(0.0))?;
        self.apply(Setting::DtOverTc(dt_over_tc))?;
        self.apply(Setting::Scheme(Scheme::VelocityVerlet))
    }

    /// Checks every parameter against its allowed range.
    pub fn validate(&self) -> Result<(), EngineError> {
        self.material.validate()?;
        if self.n == 0 || self.n > MAX_GRAINS {
            return Err(EngineError::input(
                "n",
                self.n,
                &format!("1 <= n <= {MAX_GRAINS}"),
            ));
        }
        if !(self.polydispersity >= 0.0 && self.polydispersity < 0.5) {
            return Err(EngineError::input(
                "polydispersity",
                self.polydispersity,
                "0 <= p < 0.5",
            ));
        }
        let nu = &self.numerics;
        if !(nu.dt.is_finite() && nu.dt >= 0.0) {
            return Err(EngineError::input(
                "dt",
                nu.dt,
                "dt >= 0 (0 = from dt_over_tc)",
            ));
        }
        if !(nu.dt_over_tc.is_finite() && nu.dt_over_tc > 0.0) {
            return Err(EngineError::input(
                "dt_over_tc",
                nu.dt_over_tc,
                "dt / t_c > 0",
            ));
        }
        if !(nu.skin.is_finite() && nu.skin > 0.0 && nu.skin <= 1.0) {
            return Err(EngineError::input("skin", nu.skin, "0 < skin <= 1 (in d)"));
        }
        if !(nu.max_overlap > 0.0 && nu.max_overlap < 1.0) {
            return Err(EngineError::input(
                "max_overlap",
                nu.max_overlap,
                "0 < max_overlap < 1 (in d)",
            ));
        }
        if nu.parallel_min_threads == 0 {
            return Err(EngineError::input(
                "parallel_min_threads",
                nu.parallel_min_threads,
                "integer >= 1",
            ));
        }
        match &self.geometry {
            Geometry::Box(b) => b.validate(self),
            Geometry::Incline(g) => g.validate(self),
            Geometry::Intruder(g, i) => {
                g.validate(self)?;
                i.validate(self, g)
            }
            Geometry::Silo(s) => s.validate(self),
            Geometry::PlaneShear(s) => s.validate(self),
        }
    }

    /// The scene's kind (the variant of its geometry).
    pub fn kind(&self) -> SceneKind {
        self.geometry.kind()
    }

    /// The scene's domain (walls, period, exit): a pure function of the spec.
    pub fn domain(&self) -> Domain {
        match &self.geometry {
            Geometry::Box(b) => b.domain(self),
            Geometry::Incline(g) => incline::domain(self, g, None),
            Geometry::Intruder(g, i) => incline::domain(self, g, Some(i)),
            Geometry::Silo(s) => s.domain(self),
            Geometry::PlaneShear(s) => s.domain(self),
        }
    }

    /// θ in degrees of an incline or intruder scene.
    pub fn incline_angle(&self) -> Option<f64> {
        self.geometry.incline().map(|g| g.theta)
    }

    /// Gravity vector (g = 1) in the scene frame.
    pub fn gravity(&self) -> DVec2 {
        self.geometry.gravity()
    }

    /// Runs the scene's preparation protocol from the seed and returns the world at step 0.
    pub fn build(&self) -> Result<World, EngineError> {
        self.validate()?;
        let mut rng = Rng::new(self.seed, 0);
        let (mobile, fixed) = match &self.geometry {
            Geometry::Box(b) => b.prepare(self, &mut rng)?,
            Geometry::Incline(g) => incline::prepare(self, g, None, &mut rng)?,
            Geometry::Intruder(g, i) => incline::prepare(self, g, Some(i), &mut rng)?,
            Geometry::Silo(s) => s.prepare(self, &mut rng)?,
            Geometry::PlaneShear(s) => s.prepare(self, &mut rng)?,
        };
        self.world_from_disks(&mobile, &fixed, rng)
    }

    /// A world at step 0 from explicit disks (preparation output or an init file).
    pub fn world_from_disks(
        &self,
        mobile: &[Disk],
        fixed: &[Disk],
        rng: Rng,
    ) -> Result<World, EngineError> {
        let particles = Particles::from_disks(mobile, fixed, self.material.density);
        World::new(self.world_config(), particles, rng)
    }

    /// What a world of this scene is made of besides its state.
    pub fn world_config(&self) -> WorldConfig {
        WorldConfig {
            numerics: self.numerics.clone(),
            material: self.material.clone(),
            domain: self.domain(),
            gravity: self.gravity(),
            drive: self.wall_drive(),
        }
    }

    /// The moving wall's drive of a plane-shear scene (None for every other kind).
    pub fn wall_drive(&self) -> Option<crate::wall_drive::WallDrive> {
        self.geometry.plane_shear().map(|s| s.drive(self))
    }

    /// Base disks a scene always has (the bumpy base), for an init file that omits them.
    pub fn fixed_disks(&self) -> Vec<Disk> {
        if let Some(s) = self.geometry.plane_shear() {
            return s.wall_disks_of(self);
        }
        let mut disks = match self.geometry.incline() {
            Some(g) => incline::scene_base(self, g),
            None => Vec::new(),
        };
        if let Some((g, i)) = self.geometry.intruder_scene() {
            disks.extend(i.ring_disks(g.length));
        }
        disks
    }

    /// Draws a diameter-distributed radius from the rng.
    pub fn draw_radius(&self, rng: &mut Rng) -> f64 {
        0.5 * rng.range(1.0 - self.polydispersity, 1.0 + self.polydispersity)
    }

    /// Largest grain radius the polydispersity allows, (1 + p) / 2, in d.
    pub fn max_radius(&self) -> f64 {
        0.5 * (1.0 + self.polydispersity)
    }
}

/// The `version` key: present and equal to `SCENE_FORMAT`, or a message saying what to do.
fn check_version(table: &toml::Table) -> Result<(), EngineError> {
    let show = "`grains scene show KIND` prints a current file";
    match table.get("version") {
        None => Err(EngineError::Scene(format!(
            "scene TOML: missing `version` (this build reads scene format {SCENE_FORMAT}; a file \
             without it predates format 2 and its friction law; {show})"
        ))),
        Some(toml::Value::Integer(v)) if *v == SCENE_FORMAT as i64 => Ok(()),
        // Formats 3 and 4 changed the intruder scene's defaults: its height (8 d in format 2,
        // resting on the base from format 3) and its base jitter (0.3 until format 4). An
        // older intruder file means the same now unless it left one of those to the default.
        Some(toml::Value::Integer(v @ (2 | 3))) => {
            let intruder = table.get("kind").and_then(|k| k.as_str()) == Some("intruder");
            let given = |t: &str, key: &str| {
                table
                    .get(t)
                    .and_then(|i| i.as_table())
                    .is_some_and(|i| i.contains_key(key))
            };
            let mut lines = Vec::new();
            if *v == 2 && !given("intruder", "height") {
                lines.push("`height = 8.0` under [intruder]");
            }
            if !given("incline", "base_jitter") {
                lines.push("`base_jitter = 0.3` under [incline]");
            }
            if intruder && !lines.is_empty() {
                Err(EngineError::Scene(format!(
                    "scene TOML: version = {v} leaves the intruder scene's base (and its height) \
                     to the defaults, which scene format {SCENE_FORMAT} moved to a flat base \
                     (base_jitter 0) with the intruder resting on it (5.5 d; format 2: 8 d above \
                     a 0.3 base, format 3: 5.8 d; docs/intruder-placement.md): add {} to keep \
                     the old configuration, or set `version = {SCENE_FORMAT}` to take the new one",
                    lines.join(" and ")
                )))
            } else {
                Ok(())
            }
        }
        Some(toml::Value::Integer(v)) if *v < SCENE_FORMAT as i64 => {
            Err(EngineError::Scene(format!(
                "scene TOML: version = {v} is older than format 2, the oldest this build reads \
             (format 2 replaced material.tangential_damping by gamma_t, a friction law that no \
             longer changes with kn); rewrite it from {show}"
            )))
        }
        Some(v) => Err(EngineError::Scene(format!(
            "scene TOML: version = {v} is not a scene format this build reads (2 to \
             {SCENE_FORMAT}); upgrade grains or {show}"
        ))),
    }
}

/// Whether a scene file's text sets `[incline] base_jitter` (read past every other key, so a
/// replica's u64 seed above i64::MAX does not stop it).
fn states_base_jitter(text: &str) -> bool {
    #[derive(Deserialize)]
    struct Incline {
        base_jitter: Option<toml::Value>,
    }
    #[derive(Deserialize)]
    struct File {
        incline: Option<Incline>,
    }
    toml::from_str::<File>(text).is_ok_and(|f| f.incline.is_some_and(|i| i.base_jitter.is_some()))
}

/// Overlays `user` on `base`: tables merge key by key, any other value replaces.
fn merge_into(base: &mut toml::Table, user: toml::Table) {
    for (k, v) in user {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(u)) => merge_into(b, u),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// A TOML syntax error on one line, with its line and column.
fn toml_error(text: &str, e: &toml::de::Error) -> EngineError {
    let at = e
        .span()
        .map(|span| {
            // A span may end inside a multi-byte character of a hostile file: step back.
            let mut start = span.start.min(text.len());
            while !text.is_char_boundary(start) {
                start -= 1;
            }
            let before = &text[..start];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!(" at line {line}, column {col}")
        })
        .unwrap_or_default();
    EngineError::Scene(format!("scene TOML{at}: {}", e.message().trim()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_error(text: &str) -> String {
        SceneSpec::from_toml(text).unwrap_err().to_string()
    }

    #[test]
    fn a_partial_file_takes_the_defaults_of_its_kind() {
        let spec = SceneSpec::from_toml(
            "version = 3\nkind = \"incline\"\n[incline]\ntheta = 14.5\n[material]\ngamma_t = 30.0\n",
        )
        .unwrap();
        let mut expected = SceneSpec::builtin("incline").unwrap();
        expected.set("theta", "14.5").unwrap();
        expected.set("gamma_t", "30").unwrap();
        assert_eq!(spec, expected);
        // A full file round-trips, a replica's u64 seed above i64::MAX included.
        let mut full = SceneSpec::builtin("silo").unwrap();
        full.seed = u64::MAX - 7;
        assert_eq!(SceneSpec::from_toml(&full.to_toml()).unwrap(), full);
    }

    #[test]
    fn files_of_another_format_are_refused_with_what_changed() {
        let missing = scene_error("kind = \"box\"\n");
        assert!(missing.contains("missing `version`"), "{missing}");
        let old = scene_error("version = 1\nkind = \"box\"\n");
        assert!(old.contains("older") && old.contains("gamma_t"), "{old}");
        let newer = scene_error("version = 5\nkind = \"box\"\n");
        assert!(newer.contains("upgrade grains"), "{newer}");
        let law =
            scene_error("version = 3\nkind = \"box\"\n[material]\ntangential_damping = 20.0\n");
        assert!(law.contains("replaced by gamma_t"), "{law}");
        let unknown = scene_error("version = 3\nkind = \"box\"\nnumber = 3\n");
        assert!(unknown.contains("number"), "{unknown}");
    }

    /// Formats 3 and 4 moved the intruder scene's defaults (its height, then its base): an
    /// older intruder file that relied on one is refused, naming the lines that keep its old
    /// configuration; every other older file means what it meant.
    #[test]
    fn an_older_file_is_migrated_unless_it_relied_on_a_moved_default() {
        let two = scene_error("version = 2\nkind = \"intruder\"\n");
        assert!(
            two.contains("`height = 8.0` under [intruder] and `base_jitter = 0.3` under [incline]"),
            "{two}"
        );
        assert!(!two.contains('\n'), "{two}");
        let three = scene_error("version = 3\nkind = \"intruder\"\n");
        assert!(
            three.contains("add `base_jitter = 0.3` under [incline] to keep")
                && !three.contains("height = 8.0"),
            "{three}"
        );
        let raised = scene_error("version = 3\nkind = \"intruder\"\n[intruder]\nheight = 7.0\n");
        assert!(raised.contains("base_jitter = 0.3"), "{raised}");
        let geometry = |text: &str| {
            let s = SceneSpec::from_toml(text).unwrap();
            assert_eq!(s.version, SCENE_FORMAT);
            let (g, i) = s.geometry.intruder_scene().unwrap();
            (g.base_jitter, i.height)
        };
        let old_base = "[incline]\nbase_jitter = 0.3\n";
        assert_eq!(
            geometry(&format!("version = 3\nkind = \"intruder\"\n{old_base}")),
            (0.3, 5.8)
        );
        assert_eq!(
            geometry(&format!(
                "version = 2\nkind = \"intruder\"\n{old_base}[intruder]\nheight = 8.0\n"
            )),
            (0.3, 8.0)
        );
        for kind in ["incline", "silo"] {
            for v in [2, 3] {
                let text = format!("version = {v}\nkind = \"{kind}\"\n");
                assert_eq!(
                    SceneSpec::from_toml(&text).unwrap(),
                    SceneSpec::builtin(kind).unwrap()
                );
            }
        }
        // A complete format-2 or -3 file left a 0.3 jitter out as its default: it means 0.3.
        let mut full = SceneSpec::builtin("intruder").unwrap();
        full.set("base_jitter", "0.3").unwrap();
        full.set("intruder_height", "8").unwrap();
        let current = full.to_toml();
        assert!(current.contains("base_jitter = 0.3"), "{current}");
        for v in [2, 3] {
            let old_text = current.replace("base_jitter = 0.3\n", "").replace(
                &format!("version = {SCENE_FORMAT}"),
                &format!("version = {v}"),
            );
            let read = SceneSpec::from_toml(&old_text).unwrap();
            assert_eq!(read, full, "format {v}");
            assert!(read.same_identity(&SceneSpec {
                version: v,
                ..full.clone()
            }));
        }
        // A complete file of this format that leaves the jitter out means its kind's default.
        let flat = SceneSpec::builtin("intruder").unwrap();
        let text = flat.to_toml().replace("base_jitter = 0.0\n", "");
        assert!(!text.contains("base_jitter"), "{text}");
        assert_eq!(SceneSpec::from_toml(&text).unwrap(), flat);
        // A replica's u64 seed above i64::MAX does not hide the stated jitter.
        let mut replica = full.clone();
        replica.seed = u64::MAX - 7;
        assert_eq!(SceneSpec::from_toml(&replica.to_toml()).unwrap(), replica);
    }

    #[test]
    fn a_toml_syntax_error_names_its_line_and_column_on_one_line() {
        let e = scene_error("version = 3\nkind = \"box\"\nn = = 3\n");
        assert!(e.contains("line 3, column"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn speed_only_settings_are_outside_the_identity() {
        let a = SceneSpec::builtin("incline").unwrap();
        let mut b = a.clone();
        b.set("parallel_min_threads", "8").unwrap();
        b.set("parallel_threshold", "0").unwrap();
        b.set("dt_guard", "false").unwrap();
        assert!(a.same_identity(&b) && a != b);
        assert_eq!(a.identity_toml(), b.identity_toml());
        let mut c = a.clone();
        c.set("skin", "0.3").unwrap();
        assert!(
            !a.same_identity(&c),
            "the skin changes the pair order, so the bits"
        );
    }

    /// A format step that moved only the intruder's defaults leaves every other scene's identity
    /// TOML (what accumulator headers and ensemble digests hash) as format 3 wrote it, and every
    /// identity TOML reads back as the spec it came from.
    #[test]
    fn the_identity_states_its_fixed_format_and_reads_back_as_itself() {
        for kind in SceneKind::ALL {
            let spec = SceneSpec::builtin(kind.name()).unwrap();
            let text = spec.identity_toml();
            assert!(text.starts_with("version = 3\n"), "{text}");
            let read = SceneSpec::from_toml(&text).unwrap();
            assert!(read.same_identity(&spec), "{}", kind.name());
            assert_eq!(read.identity_toml(), text);
        }
        let mut old_base = SceneSpec::builtin("intruder").unwrap();
        old_base.set("base_jitter", "0.3").unwrap();
        let text = old_base.identity_toml();
        assert!(text.contains("base_jitter = 0.3"), "{text}");
        assert!(SceneSpec::from_toml(&text)
            .unwrap()
            .same_identity(&old_base));
    }

    #[test]
    fn the_dt_guard_names_gamma_t_when_the_friction_dashpot_binds() {
        let mut spec = SceneSpec::builtin("incline").unwrap();
        spec.apply_numerics(NumericsPreset::Soft).unwrap();
        spec.set("gamma_t", "1000").unwrap();
        assert!(spec.build().is_ok(), "3 gamma_t dt = 0.95 is allowed");
        spec.set("gamma_t", "1100").unwrap();
        let e = spec.build().unwrap_err().to_string();
        assert!(
            e.contains("gamma_t") && e.contains("3 gamma_t dt <= 1"),
            "{e}"
        );
    }
}
