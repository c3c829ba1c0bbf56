//! A scene's geometry as a type: one variant per kind, each holding exactly its own tables, so
//! no code past parsing asks whether a table is there. The scene file keeps its flat layout
//! (`kind` plus `[box]`, `[incline]`, `[intruder]`, `[silo]`): `SceneFile` is that layout, and
//! `TryFrom<SceneFile>` is the one place a file's tables are checked against its kind.

use super::{
    BoxGeometry, InclineGeometry, IntruderGeometry, PlaneShearGeometry, SceneKind, SiloGeometry,
    BASE_TOP, INTRUDER_BASE_JITTER,
};
use crate::error::EngineError;
use glam::DVec2;

/// A scene's geometry: one variant per kind, each with exactly its own tables.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// Settling pile on a flat floor, periodic in x.
    Box(BoxGeometry),
    /// Layer on a bumpy base, gravity tilted by θ.
    Incline(InclineGeometry),
    /// The incline with a fixed disk in the layer.
    Intruder(InclineGeometry, IntruderGeometry),
    /// Planar silo with a centred orifice.
    Silo(SiloGeometry),
    /// Simple shear between two rough walls, no gravity.
    PlaneShear(PlaneShearGeometry),
}

impl Geometry {
    /// The built-in geometry of a kind.
    pub fn default_of(kind: SceneKind) -> Geometry {
        match kind {
            SceneKind::Box => Geometry::Box(BoxGeometry::default()),
            SceneKind::Incline => Geometry::Incline(InclineGeometry::default()),
            SceneKind::Intruder => Geometry::Intruder(
                InclineGeometry {
                    theta: 19.5,
                    base_jitter: INTRUDER_BASE_JITTER,
                    ..InclineGeometry::default()
                },
                IntruderGeometry::default(),
            ),
            SceneKind::Silo => Geometry::Silo(SiloGeometry::default()),
            SceneKind::PlaneShear => Geometry::PlaneShear(PlaneShearGeometry::default()),
        }
    }

    /// The kind this geometry is of.
    pub fn kind(&self) -> SceneKind {
        match self {
            Geometry::Box(_) => SceneKind::Box,
            Geometry::Incline(_) => SceneKind::Incline,
            Geometry::Intruder(..) => SceneKind::Intruder,
            Geometry::Silo(_) => SceneKind::Silo,
            Geometry::PlaneShear(_) => SceneKind::PlaneShear,
        }
    }

    /// The incline of an incline or intruder scene.
    pub fn incline(&self) -> Option<&InclineGeometry> {
        match self {
            Geometry::Incline(g) | Geometry::Intruder(g, _) => Some(g),
            Geometry::Box(_) | Geometry::Silo(_) | Geometry::PlaneShear(_) => None,
        }
    }

    /// The intruder of an intruder scene.
    pub fn intruder(&self) -> Option<&IntruderGeometry> {
        match self {
            Geometry::Intruder(_, i) => Some(i),
            _ => None,
        }
    }

    /// The incline and the intruder of an intruder scene.
    pub fn intruder_scene(&self) -> Option<(&InclineGeometry, &IntruderGeometry)> {
        match self {
            Geometry::Intruder(g, i) => Some((g, i)),
            _ => None,
        }
    }

    /// The silo of a silo scene.
    pub fn silo(&self) -> Option<&SiloGeometry> {
        match self {
            Geometry::Silo(s) => Some(s),
            _ => None,
        }
    }

    /// The plane shear of a plane-shear scene.
    pub fn plane_shear(&self) -> Option<&PlaneShearGeometry> {
        match self {
            Geometry::PlaneShear(s) => Some(s),
            _ => None,
        }
    }

    pub(super) fn incline_mut(&mut self) -> Option<&mut InclineGeometry> {
        match self {
            Geometry::Incline(g) | Geometry::Intruder(g, _) => Some(g),
            Geometry::Box(_) | Geometry::Silo(_) | Geometry::PlaneShear(_) => None,
        }
    }

    pub(super) fn plane_shear_mut(&mut self) -> Option<&mut PlaneShearGeometry> {
        match self {
            Geometry::PlaneShear(s) => Some(s),
            _ => None,
        }
    }

    pub(super) fn intruder_mut(&mut self) -> Option<&mut IntruderGeometry> {
        match self {
            Geometry::Intruder(_, i) => Some(i),
            _ => None,
        }
    }

    pub(super) fn silo_mut(&mut self) -> Option<&mut SiloGeometry> {
        match self {
            Geometry::Silo(s) => Some(s),
            _ => None,
        }
    }

    /// The period in x (every scene is periodic in x; the silo's side walls lie inside it).
    pub fn period(&self) -> f64 {
        match self {
            Geometry::Box(b) => b.length,
            Geometry::Incline(g) | Geometry::Intruder(g, _) => g.length,
            Geometry::Silo(s) => s.width,
            Geometry::PlaneShear(s) => s.length,
        }
    }

    /// Gravity (g = 1) in the scene frame (none in plane shear).
    pub fn gravity(&self) -> DVec2 {
        if let Geometry::PlaneShear(_) = self {
            return DVec2::ZERO;
        }
        match self.incline() {
            Some(g) => {
                let theta = g.theta.to_radians();
                DVec2::new(libm::sin(theta), -libm::cos(theta))
            }
            None => DVec2::new(0.0, -1.0),
        }
    }

    /// Height of the floor the grains stand on: the flat floor or silo base at 0, the top of
    /// the bumpy base's highest possible disk on the incline and on plane shear's bottom wall.
    pub fn base_line(&self) -> f64 {
        match self {
            Geometry::Box(_) | Geometry::Silo(_) => 0.0,
            Geometry::Incline(g) | Geometry::Intruder(g, _) => g.base_top(),
            Geometry::PlaneShear(_) => BASE_TOP,
        }
    }

    /// Whether the flow is uniform in x, so coarse-graining bins in y only (one column).
    pub fn is_layer(&self) -> bool {
        matches!(
            self,
            Geometry::Box(_) | Geometry::Incline(_) | Geometry::PlaneShear(_)
        )
    }

    /// The y range a coarse-graining grid must cover, for grains of total area `grain_area`:
    /// the layer's height at a packing fraction of 0.75 plus 5 d for a layer, the fill height
    /// plus 5 d above the silo's base, from 2 d below it (the orifice's jet); for plane shear the
    /// grains at a packing fraction of 0.4 plus 5 d, so the grid reaches past the top wall of a
    /// fast, dilated shear too (its height is set by the pressure).
    pub fn cg_span(&self, grain_area: f64) -> (f64, f64) {
        match self {
            Geometry::Silo(s) => (-2.0, s.fill_height + 5.0),
            Geometry::PlaneShear(s) => (0.0, grain_area / (0.4 * s.length) + 5.0),
            _ => (0.0, grain_area / (0.75 * self.period()) + 5.0),
        }
    }
}

/// The scene file's layout: a kind and one optional table per geometry. Only this type is
/// (de)serialised; `SceneSpec` converts from it (checking the tables) and into it.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    pub version: u32,
    pub kind: SceneKind,
    pub seed: u64,
    pub n: u32,
    pub polydispersity: f64,
    pub numerics: super::NumericsSpec,
    pub material: crate::material::Material,
    #[serde(rename = "box", default, skip_serializing_if = "Option::is_none")]
    pub box_geometry: Option<BoxGeometry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub incline: Option<InclineGeometry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intruder: Option<IntruderGeometry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub silo: Option<SiloGeometry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane_shear: Option<PlaneShearGeometry>,
}

impl Geometry {
    /// The geometry of a file's kind from its tables: exactly the kind's own, or an error.
    pub(super) fn from_tables(
        kind: SceneKind,
        box_geometry: Option<BoxGeometry>,
        incline: Option<InclineGeometry>,
        intruder: Option<IntruderGeometry>,
        silo: Option<SiloGeometry>,
        plane_shear: Option<PlaneShearGeometry>,
    ) -> Result<Geometry, EngineError> {
        let geometry = match (kind, box_geometry, incline, intruder, silo, plane_shear) {
            (SceneKind::Box, Some(b), None, None, None, None) => Some(Geometry::Box(b)),
            (SceneKind::Incline, None, Some(g), None, None, None) => Some(Geometry::Incline(g)),
            (SceneKind::Intruder, None, Some(g), Some(i), None, None) => {
                Some(Geometry::Intruder(g, i))
            }
            (SceneKind::Silo, None, None, None, Some(s), None) => Some(Geometry::Silo(s)),
            (SceneKind::PlaneShear, None, None, None, None, Some(s)) => {
                Some(Geometry::PlaneShear(s))
            }
            _ => None,
        };
        geometry.ok_or_else(|| {
            EngineError::Scene(format!(
                "kind = \"{}\" needs exactly the table(s) [{}]",
                kind.name(),
                match kind {
                    SceneKind::Box => "box",
                    SceneKind::Incline => "incline",
                    SceneKind::Intruder => "incline] and [intruder",
                    SceneKind::Silo => "silo",
                    SceneKind::PlaneShear => "plane_shear",
                }
            ))
        })
    }

    /// The file's tables of this geometry.
    #[allow(clippy::type_complexity)]
    pub(super) fn into_tables(
        self,
    ) -> (
        Option<BoxGeometry>,
        Option<InclineGeometry>,
        Option<IntruderGeometry>,
        Option<SiloGeometry>,
        Option<PlaneShearGeometry>,
    ) {
        match self {
            Geometry::Box(b) => (Some(b), None, None, None, None),
            Geometry::Incline(g) => (None, Some(g), None, None, None),
            Geometry::Intruder(g, i) => (None, Some(g), Some(i), None, None),
            Geometry::Silo(s) => (None, None, None, Some(s), None),
            Geometry::PlaneShear(s) => (None, None, None, None, Some(s)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kind_takes_exactly_its_own_tables() {
        for kind in SceneKind::ALL {
            let (b, g, i, s, p) = Geometry::default_of(kind).into_tables();
            let back = Geometry::from_tables(kind, b, g, i, s, p);
            assert_eq!(back.unwrap(), Geometry::default_of(kind));
        }
        let e = Geometry::from_tables(
            SceneKind::Intruder,
            None,
            Some(InclineGeometry::default()),
            None,
            None,
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("[incline] and [intruder]"), "{e}");
        let extra = Geometry::from_tables(
            SceneKind::Silo,
            Some(BoxGeometry::default()),
            None,
            None,
            Some(SiloGeometry::default()),
            None,
        );
        assert!(extra.is_err(), "a silo with a [box] table is refused");
    }

    #[test]
    fn gravity_is_tilted_only_on_the_incline() {
        let flat = Geometry::default_of(SceneKind::Silo).gravity();
        assert_eq!(flat, DVec2::new(0.0, -1.0));
        let g = Geometry::default_of(SceneKind::Incline).gravity();
        let theta = 19f64.to_radians();
        assert!((g.x - libm::sin(theta)).abs() < 1e-15 && (g.y + libm::cos(theta)).abs() < 1e-15);
        assert!((g.length() - 1.0).abs() < 1e-15);
    }
}
