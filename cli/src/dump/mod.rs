//! `--dump DT --dump-format vtp|xyz|lammps`: a per-particle time series for ParaView and OVITO.
//! One file per dump in DIR/dump/, named by the step (`particles-STEP.vtp|xyz|lammpstrj`), so a
//! run resumed into the same DIR continues the series; for VTP, DIR/dump/particles.pvd (the
//! collection ParaView opens as one time series) is rewritten after every dump (the files found
//! at the first dump, then each new one), so it is complete after a kill too. Every file is written atomically.
//!
//! Columns, in every format: id (counted from 1, as LAMMPS and OVITO count atoms), radius,
//! position (x wrapped into the periodic cell, z = 0), velocity (z = 0), ω, fixed (1 for a
//! fixed grain), speed |v|. Text floats are written with Rust's shortest round-trip formatting
//! and binary VTP arrays hold the f64 bits: a reader gets the state's exact values.

mod vtp;
pub use vtp::{vtp, VtpEncoding};

use crate::error::CliResult;
use crate::files;
use grains::World;
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DumpFormat {
    /// VTK XML PolyData, one .vtp per dump plus particles.pvd (ParaView, OVITO).
    Vtp,
    /// Extended XYZ (OVITO, ASE).
    Xyz,
    /// LAMMPS dump text, atom style with radius (OVITO, LAMMPS tools).
    Lammps,
}

impl DumpFormat {
    /// The option's value naming this format (`--dump-format NAME`).
    pub fn name(self) -> &'static str {
        match self {
            DumpFormat::Vtp => "vtp",
            DumpFormat::Xyz => "xyz",
            DumpFormat::Lammps => "lammps",
        }
    }

    fn extension(self) -> &'static str {
        match self {
            DumpFormat::Vtp => "vtp",
            DumpFormat::Xyz => "xyz",
            DumpFormat::Lammps => "lammpstrj",
        }
    }
}

/// Writes the dumps of one run.
pub struct Dumper {
    pub stride: u64,
    pub format: DumpFormat,
    pub vtp_encoding: VtpEncoding,
    dir: PathBuf,
    /// The steps of the VTP files in `dir` (read from the directory at the first dump, so a
    /// resumed run's collection keeps the earlier frames; appended after).
    vtp_steps: std::sync::Mutex<Option<Vec<u64>>>,
}

impl Dumper {
    pub fn new(out: &Path, stride: u64, format: DumpFormat, vtp_encoding: VtpEncoding) -> Dumper {
        Dumper {
            stride,
            format,
            vtp_encoding,
            dir: out.join("dump"),
            vtp_steps: std::sync::Mutex::new(None),
        }
    }

    /// Dumps the world if its step falls on the stride.
    pub fn observe(&self, world: &World) -> CliResult<()> {
        if self.stride == 0 || !world.step_number().is_multiple_of(self.stride) {
            return Ok(());
        }
        let (parent, name) = (self.dir.parent().unwrap_or(Path::new(".")), "dump");
        files::create_subdir(parent, name)?;
        let text = match self.format {
            DumpFormat::Vtp => vtp(world, self.vtp_encoding),
            DumpFormat::Xyz => xyz(world),
            DumpFormat::Lammps => lammps(world),
        };
        files::write_atomic(
            &self.dir.join(file_name(world.step_number(), self.format)),
            text.as_bytes(),
        )?;
        if self.format == DumpFormat::Vtp {
            let mut known = self.vtp_steps.lock().expect("not poisoned");
            if known.is_none() {
                *known = Some(vtp::steps_in(&self.dir)?);
            }
            let steps = known.as_mut().expect("just read");
            if let Err(at) = steps.binary_search(&world.step_number()) {
                steps.insert(at, world.step_number());
            }
            files::write_atomic(
                &self.dir.join("particles.pvd"),
                vtp::pvd(steps, world.dt()).as_bytes(),
            )?;
        }
        Ok(())
    }
}

pub fn file_name(step: u64, format: DumpFormat) -> String {
    format!("particles-{step:010}.{}", format.extension())
}

/// One particle's row, in the columns every format writes.
struct Row {
    /// The grain's id as files count it: the engine's id + 1.
    id: u64,
    radius: f64,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    omega: f64,
    fixed: u8,
    speed: f64,
}

fn rows(world: &World) -> impl Iterator<Item = Row> + '_ {
    let p = world.particles();
    (0..p.len()).map(move |k| {
        let b = &p.bodies[k];
        Row {
            id: u64::from(p.ids[k]) + 1,
            radius: b.radius,
            x: world.domain().wrap_x(b.pos.x),
            y: b.pos.y,
            vx: b.vel.x,
            vy: b.vel.y,
            omega: b.omega,
            fixed: u8::from(p.is_fixed(k)),
            speed: b.vel.length(),
        }
    })
}

/// Extended XYZ: the particle count, a comment line with the cell (periodic in x only) and
/// the column list, then one line per grain.
pub fn xyz(world: &World) -> String {
    let n = world.particles().len();
    let (_, y_hi) = world.particles().y_extent();
    let mut s = String::with_capacity(n * 160);
    let _ = writeln!(s, "{n}");
    let _ = writeln!(
        s,
        "Lattice=\"{:?} 0 0 0 {:?} 0 0 0 1\" Origin=\"0 0 -0.5\" pbc=\"T F F\" \
         Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:radius:R:1:omega:R:1:fixed:I:1:speed:R:1 \
         Time={:?} Step={}",
        world.domain().length,
        y_hi.max(1.0),
        world.time(),
        world.step_number()
    );
    for r in rows(world) {
        let _ = writeln!(
            s,
            "{} {:?} {:?} 0 {:?} {:?} 0 {} {:?} {:?} {} {:?}",
            if r.fixed == 1 { "F" } else { "G" },
            r.x,
            r.y,
            r.vx,
            r.vy,
            r.id,
            r.radius,
            r.omega,
            r.fixed,
            r.speed
        );
    }
    s
}

/// LAMMPS dump text (`dump custom` layout, its items in the order LAMMPS writes them: TIME
/// before TIMESTEP, so `read_dump` reads it): x periodic (pp), y and z fixed (ff, a unit slab).
pub fn lammps(world: &World) -> String {
    let n = world.particles().len();
    let (y_lo, y_hi) = world.particles().y_extent();
    let mut s = String::with_capacity(n * 160);
    let _ = write!(
        s,
        "ITEM: TIME\n{:?}\nITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\n\
         ITEM: BOX BOUNDS pp ff ff\n0 {:?}\n{:?} {:?}\n-0.5 0.5\n\
         ITEM: ATOMS id type radius x y z vx vy vz omegaz fixed speed\n",
        world.time(),
        world.step_number(),
        world.domain().length,
        y_lo,
        y_hi
    );
    for r in rows(world) {
        let _ = writeln!(
            s,
            "{} {} {:?} {:?} {:?} 0 {:?} {:?} 0 {:?} {} {:?}",
            r.id,
            1 + r.fixed,
            r.radius,
            r.x,
            r.y,
            r.vx,
            r.vy,
            r.omega,
            r.fixed,
            r.speed
        );
    }
    s
}
