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

pub fn parse(
    path: &Path,
    text: &str,
    fixed_types: &[u32],
    period: f64,
    density: f64,
) -> CliResult<Vec<ParticleRow>> {
    let bad = |line: usize, m: String| {
        CliError::BadInput(format!("{}:{line}: {m} (LAMMPS data file)", path.display()))
    };
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .skip(1) // the first line of a data file is its title
        .map(|(k, l)| (k + 1, strip_comment(l)))
        .collect();
    let mut count = None;
    let mut x_box = None;
    let mut section = "";
    let mut atoms: Vec<ParticleRow> = Vec::new();
    let mut velocities: BTreeMap<u32, (usize, DVec2, f64)> = BTreeMap::new();
    for &(line, l) in &lines {
        if l.is_empty() {
            continue;
        }
        if is_section(l) {
            section = if matches!(l, "Atoms" | "Velocities" | "Masses") {
                l
            } else {
                return Err(bad(line, format!("section `{l}` is not read: atom style sphere has Atoms and Velocities only")));
            };
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        let num = |i: usize, name: &str| {
            f[i].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(line, format!("{name} = `{}` is not a finite number", f[i])))
        };
        let id = |s: &str| {
            s.parse::<u32>()
                .map_err(|_| bad(line, format!("atom id `{s}` is not an integer >= 0")))
        };
        match section {
            "" => match f.as_slice() {
                [n, "atoms"] => {
                    count =
                        Some(n.parse::<usize>().map_err(|_| {
                            bad(line, format!("atom count `{n}` is not an integer"))
                        })?)
                }
                [_, _, "xlo", "xhi"] => x_box = Some((num(0, "xlo")?, num(1, "xhi")?)),
                _ => {} // other header lines (atom types, ylo yhi, zlo zhi) say nothing we use
            },
            "Atoms" => {
                if f.len() != 7 && f.len() != 10 {
                    return Err(bad(line, format!("expected `id type diameter density x y z` (atom style sphere, optionally 3 image flags), found {} fields", f.len())));
                }
                let ty = f[1]
                    .parse::<u32>()
                    .map_err(|_| bad(line, format!("type `{}` is not an integer", f[1])))?;
                let rho = num(3, "density")?;
                if (rho - density).abs() > 1e-9 * density {
                    return Err(bad(line, format!("density = {rho} differs from the scene's areal density {density} (set --set density={rho} if the grains are meant to be that dense)")));
                }
                if num(6, "z")? != 0.0 {
                    return Err(bad(line, "z must be 0 (a 2D packing)".into()));
                }
                let (xlo, _) =
                    x_box.ok_or_else(|| bad(line, "the header has no `xlo xhi` line".into()))?;
                atoms.push(ParticleRow {
                    line,
                    id: id(f[0])?,
                    disk: Disk {
                        pos: DVec2::new(num(4, "x")? - xlo, num(5, "y")?),
                        vel: DVec2::ZERO,
                        omega: 0.0,
                        radius: 0.5 * num(2, "diameter")?,
                    },
                    fixed: fixed_types.contains(&ty),
                });
            }
            // Masses come from the diameters and densities in atom style sphere.
            "Masses" => {}
            _ => {
                if f.len() != 7 {
                    return Err(bad(
                        line,
                        format!(
                            "expected `id vx vy vz wx wy wz` (atom style sphere), found {} fields",
                            f.len()
                        ),
                    ));
                }
                if num(3, "vz")? != 0.0 {
                    return Err(bad(line, "vz must be 0 (a 2D packing)".into()));
                }
                velocities.insert(
                    id(f[0])?,
                    (
                        line,
                        DVec2::new(num(1, "vx")?, num(2, "vy")?),
                        num(6, "wz")?,
                    ),
                );
            }
        }
    }
    let (xlo, xhi) = x_box.ok_or_else(|| bad(1, "the header has no `xlo xhi` line".into()))?;
    if ((xhi - xlo) - period).abs() > 1e-9 * period {
        return Err(bad(
            1,
            format!(
                "the box is {} wide in x, the scene's period is {period} (set --set length={})",
                xhi - xlo,
                xhi - xlo
            ),
        ));
    }
    if count != Some(atoms.len()) {
        return Err(bad(
            1,
            format!(
                "the header says {} atoms, the Atoms section has {}",
                count.map_or("no count of".into(), |n| n.to_string()),
                atoms.len()
            ),
        ));
    }
    for r in &mut atoms {
        if let Some((_, v, w)) = velocities.remove(&r.id) {
            r.disk.vel = v;
            r.disk.omega = w;
        }
    }
    if let Some((id, (line, _, _))) = velocities.into_iter().next() {
        return Err(bad(
            line,
            format!("velocity for atom {id}, which the Atoms section does not have"),
        ));
    }
    Ok(atoms)
}
