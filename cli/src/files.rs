//! File policy: atomic writes (temporary name, fsync, rename), checkpoint and particle-CSV I/O.

use crate::error::{io_failure, CliError, CliResult};
use grains::particles::Disk;
use grains::scene::init::ParticleRow;
use grains::{Checkpoint, SceneSpec, World};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` so that a crash leaves either the old file or the new one, and so
/// that nothing outside the directory can be written through a planted link: the temporary
/// `.NAME.PID-K.tmp` is created new (O_CREAT | O_EXCL, which never follows a link; a name
/// taken by anything, link or file, is skipped), and the rename replaces the directory entry
/// at `path` (a link there is replaced, not followed). Each process has its own temporaries,
/// so writers that share a folder never touch each other's half-written files.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult<()> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| CliError::BadInput(format!("{}: not a file name", path.display())))?
        .to_string_lossy()
        .to_string();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let (tmp, mut f) = loop {
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}-{k}{TEMPORARY}", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && k < 1 << 20 => continue,
            Err(e) => return Err(io_failure(&tmp, e)),
        }
    };
    let written = f
        .write_all(bytes)
        .and_then(|()| f.sync_all())
        .and_then(|()| {
            drop(f);
            std::fs::rename(&tmp, path)
        });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_failure(path, e));
    }
    Ok(())
}

/// The suffix of `write_atomic`'s temporaries.
pub const TEMPORARY: &str = ".tmp";

/// Removes the temporaries left in `dir` by killed writers of the files `owned` accepts (by
/// the final file's name): a kill during a write leaves `.NAME.PID-K.tmp` and an intact NAME.
/// Only the caller's own files are touched, so concurrent shards leave each other alone.
pub fn remove_stale_temporaries(dir: &Path, owned: impl Fn(&str) -> bool) -> CliResult<()> {
    // `.NAME.PID-K.tmp` → NAME
    let target = |file: &str| {
        file.strip_prefix('.')
            .and_then(|f| f.strip_suffix(TEMPORARY))
            .and_then(|inner| inner.rsplit_once('.'))
            .map(|(target, _writer)| target.to_string())
    };
    for path in files_named(dir, |file| target(file).is_some_and(|t| owned(&t)))? {
        std::fs::remove_file(&path).map_err(|e| io_failure(&path, e))?;
    }
    Ok(())
}

/// The files in `dir` (none if it is absent) whose names pass `keep`, in name order.
pub fn files_named(dir: &Path, keep: impl Fn(&str) -> bool) -> CliResult<Vec<PathBuf>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_failure(dir, e)),
    };
    let mut paths = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| io_failure(dir, e))?.path();
        if path.file_name().and_then(|n| n.to_str()).is_some_and(&keep) {
            paths.push(path);
        }
    }
    paths.sort();
    Ok(paths)
}

/// Removes the file at `path` if there is one.
pub fn remove_if_present(path: &Path) -> CliResult<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_failure(path, e)),
        _ => Ok(()),
    }
}

/// Creates an output directory (and its parents); a path that exists and is not a directory
/// is bad input (exit 2), not a failure.
pub fn create_dir(dir: &Path) -> CliResult<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::BadInput(format!(
            "invalid --out = {}: it is a file, allowed a directory (new or existing)",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_failure(dir, e))
}

/// An accumulator part, refused as bad input (naming the file) if unreadable or not one.
pub fn read_accumulator(path: &Path) -> CliResult<grains::cg::Accumulator> {
    let bytes =
        std::fs::read(path).map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    grains::cg::Accumulator::decode(&bytes)
        .map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))
}

pub fn read_checkpoint(path: &Path) -> CliResult<Checkpoint> {
    let bytes =
        std::fs::read(path).map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    Checkpoint::decode(&bytes).map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))
}

pub fn write_checkpoint(
    path: &Path,
    spec: &SceneSpec,
    world: &World,
    attachments: Vec<(String, Vec<u8>)>,
) -> CliResult<()> {
    write_atomic(path, &world.checkpoint(spec, attachments).encode())
}

pub const CSV_HEADER: &str = "id,x,y,vx,vy,omega,radius,fixed";

/// Particles as CSV, mobile then fixed, with `{:?}`-style shortest round-trip floats.
pub fn particles_csv(world: &World) -> String {
    let p = &world.particles();
    let mut s = String::with_capacity(p.len() * 96);
    s.push_str(CSV_HEADER);
    s.push('\n');
    for k in 0..p.len() {
        let b = &p.bodies[k];
        s.push_str(&format!(
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{}\n",
            p.ids[k],
            b.pos.x,
            b.pos.y,
            b.vel.x,
            b.vel.y,
            b.omega,
            b.radius,
            u8::from(p.is_fixed(k))
        ));
    }
    s
}

/// Parses a particle CSV file: a header naming the columns `id,x,y,vx,vy,omega,radius,fixed` in
/// any order (other columns are ignored; fields may be double-quoted), then one row per grain;
/// any malformed row is refused naming its line and field.
pub fn parse_particles_csv(path: &Path, text: &str) -> CliResult<Vec<ParticleRow>> {
    let bad =
        |line: usize, m: String| CliError::BadInput(format!("{}:{line}: {m}", path.display()));
    let split = |raw: &str| -> Vec<String> {
        raw.split(',')
            .map(|f| {
                let f = f.trim();
                f.strip_prefix('"')
                    .and_then(|g| g.strip_suffix('"'))
                    .unwrap_or(f)
                    .to_string()
            })
            .collect()
    };
    let mut lines = text.lines().enumerate();
    let header = match lines.next() {
        Some((_, h)) => split(h),
        None => {
            return Err(bad(
                1,
                format!("empty file: expected a header `{CSV_HEADER}`"),
            ))
        }
    };
    let names: Vec<&str> = CSV_HEADER.split(',').collect();
    let column: Vec<usize> = names
        .iter()
        .map(|n| {
            header.iter().position(|h| h == n).ok_or_else(|| {
                bad(
                    1,
                    format!("the header has no column `{n}` (needs {CSV_HEADER}, any order)"),
                )
            })
        })
        .collect::<CliResult<_>>()?;
    let mut rows = Vec::new();
    for (k, raw) in lines {
        let line = k + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let fields = split(raw);
        if fields.len() != header.len() {
            return Err(bad(
                line,
                format!("expected {} fields, found {}", header.len(), fields.len()),
            ));
        }
        let field = |i: usize| fields[column[i]].as_str();
        let num = |i: usize| {
            field(i).parse::<f64>().map_err(|_| {
                bad(
                    line,
                    format!("{} = `{}` is not a number", names[i], field(i)),
                )
            })
        };
        let id = field(0)
            .parse::<u32>()
            .map_err(|_| bad(line, format!("id = `{}` is not an integer >= 0", field(0))))?;
        let fixed = match field(7) {
            "0" => false,
            "1" => true,
            other => return Err(bad(line, format!("fixed = `{other}`: allowed 0 or 1"))),
        };
        rows.push(ParticleRow {
            line,
            id,
            disk: Disk {
                pos: glam::DVec2::new(num(1)?, num(2)?),
                vel: glam::DVec2::new(num(3)?, num(4)?),
                omega: num(5)?,
                radius: num(6)?,
            },
            fixed,
        });
    }
    Ok(rows)
}
