//! LAMMPS data files (`read_data` format, atom style sphere): `--init FILE` reads one, so packings
//! made with LAMMPS start a grains run, and `grains export --format lammps-data` writes one, so
//! a grains state starts a LAMMPS run.
//!
//! Read: the `N atoms` count and the `xlo xhi` box from the header, the `Atoms` section (`id
//! type diameter density x y z`, optionally three image flags) and, if present, `Velocities`
//! (`id vx vy vz wx wy wz`; ω = wz). Grains of the types named by `--init-fixed-type` are
//! fixed. Every row is checked (2D: z = 0 and vz = 0; the density giving the scene's areal
//! density in one of the two conventions below, the same for every row; the box as wide as the
//! scene's period); the rows then go through the same validation as a CSV init file. A
//! `Masses` section is skipped (atom style sphere takes masses from diameter and density); any
//! other section is refused.
//!
//! The density column, in either of LAMMPS's conventions (the file's rows say which):
//! - sphere: what `read_data` takes and `write_data` writes, also in 2D: mass = density ·
//!   (4/3) π r³, so the areal density is density · 4r/3 (a `set … density/disc` run's data file
//!   holds these values);
//! - disc: the areal density itself, the value given to `set … density/disc` (mass = density ·
//!   π r²).
//!
//! Written: ids from 1, type 1 mobile and 2 fixed, x wrapped into [0, length), image flags 0,
//! the density in the sphere convention (so `read_data` gives each grain its grains mass with
//! no `set` command), the box x in [0, length) and y the scene's escape bounds.

use crate::error::{CliError, CliResult};
use glam::DVec2;
use grains::particles::Disk;
use grains::scene::init::ParticleRow;
use grains::World;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

/// How a data file's density column gives a grain's mass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Density {
    /// `read_data`'s and `write_data`'s: mass = density · (4/3) π r³.
    Sphere,
    /// `set … density/disc`'s: mass = density · π r².
    Disc,
}

impl Density {
    /// The areal density (mass / π r²) of a grain of radius `r` with `density` in the column.
    fn areal(self, density: f64, r: f64) -> f64 {
        match self {
            Density::Sphere => density * 4.0 * r / 3.0,
            Density::Disc => density,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Density::Sphere => {
                "read_data's convention (mass = density (4/3) pi r^3, what write_data writes)"
            }
            Density::Disc => "set density/disc's convention (mass = density pi r^2)",
        }
    }
}

/// A LAMMPS data file of `world` (atom style sphere, 2D): what `parse` reads back to the same
/// rows and `read_data` reads with each grain's mass.
pub fn write(spec: &grains::scene::SceneSpec, world: &World) -> String {
    let p = world.particles();
    let domain = world.domain();
    let mut s = String::with_capacity(p.len() * 160);
    let _ = write!(
        s,
        "LAMMPS data file written by grains export ({} scene, atom style sphere, 2D: z = 0; \
         type 1 mobile, 2 fixed; density as read_data takes it)\n\n{} atoms\n2 atom types\n\n\
         0 {:?} xlo xhi\n{:?} {:?} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n",
        spec.kind().name(),
        p.len(),
        domain.length,
        domain.y_low,
        domain.y_high
    );
    for k in 0..p.len() {
        let b = &p.bodies[k];
        let _ = writeln!(
            s,
            "{} {} {:?} {:?} {:?} {:?} 0 0 0 0",
            u64::from(p.ids[k]) + 1,
            1 + u8::from(p.is_fixed(k)),
            2.0 * b.radius,
            p.mass[k] / (4.0 / 3.0 * PI * b.radius * b.radius * b.radius),
            domain.wrap_x(b.pos.x),
            b.pos.y
        );
    }
    s.push_str("\nVelocities\n\n");
    for k in 0..p.len() {
        let b = &p.bodies[k];
        let _ = writeln!(
            s,
            "{} {:?} {:?} 0 0 0 {:?}",
            u64::from(p.ids[k]) + 1,
            b.vel.x,
            b.vel.y,
            b.omega
        );
    }
    s
}

/// Whether `text` looks like a LAMMPS data file: a header line `N atoms` before any section.
pub fn is_lammps_data(text: &str) -> bool {
    text.lines()
        .skip(1)
        .map(strip_comment)
        .take_while(|l| !is_section(l))
        .any(|l| l.split_whitespace().nth(1) == Some("atoms"))
}

fn strip_comment(line: &str) -> &str {
    line.split('#').next().unwrap_or("").trim()
}

fn is_section(line: &str) -> bool {
    matches!(
        line,
        "Atoms" | "Velocities" | "Masses" | "Bonds" | "Angles" | "Ellipsoids" | "Lines"
    )
}

/// The particle rows of a LAMMPS data file: reads the sections, then checks the box and the
/// atom count against the header and the scene, and attaches the velocities to their atoms.
pub fn parse(
    path: &Path,
    text: &str,
    fixed_types: &[u32],
    period: f64,
    density: f64,
) -> CliResult<Vec<ParticleRow>> {
    let Sections {
        count,
        x_box,
        atoms,
        velocities,
        types,
        ..
    } = read_sections(path, text, fixed_types, density)?;
    if let Some(t) = fixed_types.iter().find(|t| !types.contains(t)) {
        return Err(CliError::BadInput(format!(
            "invalid --init-fixed-type = {t}: {} has no atom of type {t} (its types: {})",
            path.display(),
            types
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    check_box_and_count(path, count, x_box, atoms.len(), period)?;
    attach_velocities(path, atoms, velocities)
}

/// An error at `line` of the data file.
fn bad(path: &Path, line: usize, m: String) -> CliError {
    CliError::BadInput(format!("{}:{line}: {m} (LAMMPS data file)", path.display()))
}

/// One non-empty line of the file, split into its fields, with where its errors point.
struct DataLine<'a> {
    path: &'a Path,
    line: usize,
    f: Vec<&'a str>,
}

impl DataLine<'_> {
    fn bad(&self, m: String) -> CliError {
        bad(self.path, self.line, m)
    }

    /// Field `i` as a finite number (`name` is what the error calls it).
    fn num(&self, i: usize, name: &str) -> CliResult<f64> {
        self.f[i]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.bad(format!("{name} = `{}` is not a finite number", self.f[i])))
    }

    fn id(&self, s: &str) -> CliResult<u32> {
        s.parse::<u32>().ok().filter(|&id| id > 0).ok_or_else(|| {
            self.bad(format!(
                "atom id `{s}` is not an integer in 1..={} (LAMMPS counts atoms from 1)",
                u32::MAX
            ))
        })
    }
}

/// What the header and the sections say, before the checks across them.
struct Sections {
    count: Option<usize>,
    x_box: Option<(f64, f64)>,
    atoms: Vec<ParticleRow>,
    /// By atom id: (line, velocity, ω).
    velocities: BTreeMap<u32, (usize, DVec2, f64)>,
    /// The atom types of the Atoms section.
    types: std::collections::BTreeSet<u32>,
    /// The density conventions every Atoms row so far agrees with.
    conventions: Vec<Density>,
}

/// Reads the file line by line: the header, then the Atoms, Velocities and Masses sections
/// (any other section is refused).
fn read_sections(
    path: &Path,
    text: &str,
    fixed_types: &[u32],
    density: f64,
) -> CliResult<Sections> {
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .skip(1) // the first line of a data file is its title
        .map(|(k, l)| (k + 1, strip_comment(l)))
        .collect();
    let mut s = Sections {
        count: None,
        x_box: None,
        atoms: Vec::new(),
        velocities: BTreeMap::new(),
        types: Default::default(),
        conventions: vec![Density::Sphere, Density::Disc],
    };
    let mut section = "";
    for &(line, l) in &lines {
        if l.is_empty() {
            continue;
        }
        if is_section(l) {
            section = if matches!(l, "Atoms" | "Velocities" | "Masses") {
                l
            } else {
                return Err(bad(path, line, format!("section `{l}` is not read: atom style sphere has Atoms and Velocities only")));
            };
            continue;
        }
        let row = DataLine {
            path,
            line,
            f: l.split_whitespace().collect(),
        };
        match section {
            "" => header_line(&row, &mut s.count, &mut s.x_box)?,
            "Atoms" => {
                s.atoms.push(atom_row(
                    &row,
                    s.x_box,
                    fixed_types,
                    density,
                    &mut s.conventions,
                )?);
                if let Some(t) = row.f.get(1).and_then(|t| t.parse::<u32>().ok()) {
                    s.types.insert(t);
                }
            }
            // Masses come from the diameters and densities in atom style sphere.
            "Masses" => {}
            _ => {
                let (id, v) = velocity_row(&row)?;
                if let Some((first, _, _)) = s.velocities.insert(id, v) {
                    return Err(row.bad(format!(
                        "atom id {id} has a second Velocities row (the first is at line {first})"
                    )));
                }
            }
        }
    }
    Ok(s)
}

/// A header line: the atom count and the x extent of the box are read.
fn header_line(
    row: &DataLine,
    count: &mut Option<usize>,
    x_box: &mut Option<(f64, f64)>,
) -> CliResult<()> {
    match row.f.as_slice() {
        [n, "atoms"] => {
            *count = Some(
                n.parse::<usize>()
                    .map_err(|_| row.bad(format!("atom count `{n}` is not an integer")))?,
            )
        }
        [_, _, "xlo", "xhi"] => *x_box = Some((row.num(0, "xlo")?, row.num(1, "xhi")?)),
        _ => {} // other header lines (atom types, ylo yhi, zlo zhi) say nothing we use
    }
    Ok(())
}

/// A row of the Atoms section (`id type diameter density x y z`, optionally 3 image flags),
/// checked against the scene's density (in the `conventions` the rows so far agree with, which
/// it narrows) and 2D; x is taken from the box's left edge.
fn atom_row(
    row: &DataLine,
    x_box: Option<(f64, f64)>,
    fixed_types: &[u32],
    density: f64,
    conventions: &mut Vec<Density>,
) -> CliResult<ParticleRow> {
    let f = &row.f;
    if f.len() != 7 && f.len() != 10 {
        return Err(row.bad(format!("expected `id type diameter density x y z` (atom style sphere, optionally 3 image flags), found {} fields", f.len())));
    }
    let ty = f[1]
        .parse::<u32>()
        .map_err(|_| row.bad(format!("type `{}` is not an integer", f[1])))?;
    let rho = row.num(3, "density")?;
    let radius = 0.5 * row.num(2, "diameter")?;
    check_density(row, rho, radius, density, conventions)?;
    if row.num(6, "z")? != 0.0 {
        return Err(row.bad("z must be 0 (a 2D packing)".into()));
    }
    let (xlo, _) = x_box.ok_or_else(|| row.bad("the header has no `xlo xhi` line".into()))?;
    Ok(ParticleRow {
        line: row.line,
        id: row.id(f[0])?,
        disk: Disk {
            pos: DVec2::new(row.num(4, "x")? - xlo, row.num(5, "y")?),
            vel: DVec2::ZERO,
            omega: 0.0,
            radius,
        },
        fixed: fixed_types.contains(&ty),
    })
}

/// Narrows `conventions` to those in which the row's density column `rho` gives the scene's
/// areal density `density`; none left is an error naming what each convention makes of it.
fn check_density(
    row: &DataLine,
    rho: f64,
    radius: f64,
    density: f64,
    conventions: &mut Vec<Density>,
) -> CliResult<()> {
    let before = conventions.clone();
    conventions.retain(|c| (c.areal(rho, radius) - density).abs() <= 1e-9 * density);
    if !conventions.is_empty() {
        return Ok(());
    }
    let readings = before
        .iter()
        .map(|c| {
            let a = c.areal(rho, radius);
            format!("in {} it is {a} (scene file: density = {a})", c.name())
        })
        .collect::<Vec<_>>()
        .join("; ");
    let earlier = if before.len() == 1 {
        " (the rows before follow this convention)"
    } else {
        ""
    };
    Err(row.bad(format!(
        "density = {rho} (diameter {}) does not give the scene's areal density \
         {density}{earlier}: {readings}; to run the file as written, put that density under \
         [material] in a scene file (grains scene show NAME > s.toml, then --scene s.toml)",
        2.0 * radius
    )))
}

/// A row of the Velocities section (`id vx vy vz wx wy wz`; 2D: vz = 0, ω = wz): the atom id
/// and (line, velocity, ω).
fn velocity_row(row: &DataLine) -> CliResult<(u32, (usize, DVec2, f64))> {
    let f = &row.f;
    if f.len() != 7 {
        return Err(row.bad(format!(
            "expected `id vx vy vz wx wy wz` (atom style sphere), found {} fields",
            f.len()
        )));
    }
    if row.num(3, "vz")? != 0.0 {
        return Err(row.bad("vz must be 0 (a 2D packing)".into()));
    }
    Ok((
        row.id(f[0])?,
        (
            row.line,
            DVec2::new(row.num(1, "vx")?, row.num(2, "vy")?),
            row.num(6, "wz")?,
        ),
    ))
}

/// The box must be as wide as the scene's period, and the header's atom count must match the
/// Atoms section.
fn check_box_and_count(
    path: &Path,
    count: Option<usize>,
    x_box: Option<(f64, f64)>,
    atoms: usize,
    period: f64,
) -> CliResult<()> {
    let (xlo, xhi) =
        x_box.ok_or_else(|| bad(path, 1, "the header has no `xlo xhi` line".into()))?;
    if ((xhi - xlo) - period).abs() > 1e-9 * period {
        return Err(bad(
            path,
            1,
            format!(
                "the box is {} wide in x, the scene's period is {period} (set --set length={})",
                xhi - xlo,
                xhi - xlo
            ),
        ));
    }
    if count != Some(atoms) {
        return Err(bad(
            path,
            1,
            format!(
                "the header says {} atoms, the Atoms section has {}",
                count.map_or("no count of".into(), |n| n.to_string()),
                atoms
            ),
        ));
    }
    Ok(())
}

/// Gives each atom its velocity; a velocity for an atom the Atoms section lacks is an error.
fn attach_velocities(
    path: &Path,
    mut atoms: Vec<ParticleRow>,
    mut velocities: BTreeMap<u32, (usize, DVec2, f64)>,
) -> CliResult<Vec<ParticleRow>> {
    for r in &mut atoms {
        if let Some((_, v, w)) = velocities.remove(&r.id) {
            r.disk.vel = v;
            r.disk.omega = w;
        }
    }
    if let Some((id, (line, _, _))) = velocities.into_iter().next() {
        return Err(bad(
            path,
            line,
            format!("velocity for atom {id}, which the Atoms section does not have"),
        ));
    }
    Ok(atoms)
}
