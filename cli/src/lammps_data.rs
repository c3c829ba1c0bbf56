//! `--init FILE` from a LAMMPS data file (`read_data` format, atom style sphere), so packings made
//! with LAMMPS start a grains run. Read: the `N atoms` count and the `xlo xhi` box from the
//! header, the `Atoms` section (`id type diameter density x y z`, optionally three image flags)
//! and, if present, `Velocities` (`id vx vy vz wx wy wz`; ω = wz). Grains of the types named by
//! `--init-fixed-type` are fixed. Every row is checked (2D: z = 0 and vz = 0; the density equal
//! to the scene's areal density; the box as wide as the scene's period); the rows then go
//! through the same validation as a CSV init file. A `Masses` section is skipped (atom style
//! sphere takes masses from diameter and density); any other section is refused.

use crate::error::{CliError, CliResult};
use glam::DVec2;
use grains::particles::Disk;
use grains::scene::init::ParticleRow;
use std::collections::BTreeMap;
use std::path::Path;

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
        s.parse::<u32>().map_err(|_| {
            self.bad(format!(
                "atom id `{s}` is not an integer in 0..={}",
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
                s.atoms.push(atom_row(&row, s.x_box, fixed_types, density)?);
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
/// checked against the scene's density and 2D; x is taken from the box's left edge.
fn atom_row(
    row: &DataLine,
    x_box: Option<(f64, f64)>,
    fixed_types: &[u32],
    density: f64,
) -> CliResult<ParticleRow> {
    let f = &row.f;
    if f.len() != 7 && f.len() != 10 {
        return Err(row.bad(format!("expected `id type diameter density x y z` (atom style sphere, optionally 3 image flags), found {} fields", f.len())));
    }
    let ty = f[1]
        .parse::<u32>()
        .map_err(|_| row.bad(format!("type `{}` is not an integer", f[1])))?;
    let rho = row.num(3, "density")?;
    if (rho - density).abs() > 1e-9 * density {
        return Err(row.bad(format!("density = {rho} differs from the scene's areal density {density} (set --set density={rho} if the grains are meant to be that dense)")));
    }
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
            radius: 0.5 * row.num(2, "diameter")?,
        },
        fixed: fixed_types.contains(&ty),
    })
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
