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

/// An output file's path (`--out FILE`): a directory there is bad input (exit 2).
pub fn file_out(path: &Path) -> CliResult<()> {
    if path.is_dir() {
        return Err(CliError::BadInput(format!(
            "invalid --out = {}: it is a directory, allowed a file name",
            path.display()
        )));
    }
    Ok(())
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
            u64::from(p.ids[k]) + 1,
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
    // A byte-order mark (spreadsheets write one) is not part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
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
        // Ids count from 1 (as LAMMPS's and OVITO's do); a 0 is most likely an old export's.
        let id = field(0)
            .parse::<u32>()
            .ok()
            .filter(|&id| id > 0)
            .ok_or_else(|| {
                bad(
                    line,
                    format!(
                        "id = `{}` is not an integer in 1..={} (ids count from 1: a file of \
                         an export that counted from 0 needs 1 added to every id)",
                        field(0),
                        u32::MAX
                    ),
                )
            })?;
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

/// Creates `parent/name`, a folder the program owns inside an output directory (dump/,
/// frames/, replicas/), refusing one that is a link: nothing is written through a link
/// planted there into a folder outside the output directory.
pub fn create_subdir(parent: &Path, name: &str) -> CliResult<PathBuf> {
    let dir = parent.join(name);
    if let Ok(m) = std::fs::symlink_metadata(&dir) {
        if m.file_type().is_symlink() {
            return Err(CliError::BadInput(format!(
                "{} is a link: refused (a run writes nothing through links); remove it",
                dir.display()
            )));
        }
    }
    create_dir(&dir)?;
    Ok(dir)
}

/// The name of this machine (as the kernel knows it; "unknown" if it cannot be read).
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// The start time of process `pid` in clock ticks since boot (field 22 of /proc/PID/stat), if
/// it runs: with the PID it names one process, even after its PID is reused.
fn process_start(pid: u32) -> Option<u64> {
    proc_stat_field(pid, 19)?.parse().ok()
}

/// Whether process `pid` has ended but is not yet reaped (state Z or X, field 3): a killed
/// run whose parent died with it waits for init, which reaps late (seconds) in some VMs.
fn is_unreaped(pid: u32) -> bool {
    matches!(proc_stat_field(pid, 0).as_deref(), Some("Z" | "X"))
}

/// Field `k` after the command name of /proc/PID/stat (0: the state, 19: the start time).
fn proc_stat_field(pid: u32, k: usize) -> Option<String> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces and parentheses: fields after its last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(k).map(String::from)
}

/// Who holds a writer lock: what its file says.
#[derive(Clone, Debug, PartialEq)]
struct Holder {
    host: String,
    pid: u32,
    /// The process's start in ticks since boot (0: unknown).
    start: u64,
    /// Wall-clock start, seconds since the Unix epoch.
    since: u64,
}

impl Holder {
    fn me() -> Holder {
        let pid = std::process::id();
        Holder {
            host: host_name(),
            pid,
            start: process_start(pid).unwrap_or(0),
            since: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        }
    }

    fn text(&self) -> String {
        format!(
            "host {}\npid {}\nprocess_start {}\nstarted_unix {}\n",
            self.host, self.pid, self.start, self.since
        )
    }

    fn parse(text: &str) -> Option<Holder> {
        let field = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key)?.strip_prefix(' '))
                .map(str::trim)
        };
        Some(Holder {
            host: field("host")?.to_string(),
            pid: field("pid")?.parse().ok()?,
            start: field("process_start")?.parse().ok()?,
            since: field("started_unix")?.parse().ok()?,
        })
    }

    /// Whether the holder is known to have ended: a process of this host that no longer runs,
    /// has ended unreaped, or whose PID now names a process started at another time.
    fn is_dead_here(&self) -> bool {
        self.host == host_name()
            && (is_unreaped(self.pid)
                || match process_start(self.pid) {
                    None => !Path::new(&format!("/proc/{}", self.pid)).exists(),
                    Some(s) => self.start != 0 && s != self.start,
                })
    }
}

/// The one writer of an output folder (or of one ensemble shard in it): held while the
/// command runs, released (its file removed) when dropped — at the end, on an error and on
/// SIGINT/SIGTERM, which end a run by returning. A lock left by a killed process of this host
/// is taken over; one of another host (a shared filesystem) is refused with how to clear it.
#[derive(Debug)]
pub struct WriterLock {
    path: PathBuf,
    text: String,
}

impl WriterLock {
    /// Takes `dir/name` (creating `dir`), or refuses (exit 2) naming the holder.
    pub fn take(dir: &Path, name: &str) -> CliResult<WriterLock> {
        if dir.to_str().is_none() {
            return Err(CliError::BadInput(format!(
                "invalid --out = {}: allowed a UTF-8 path (manifests and printed commands name it)",
                dir.display()
            )));
        }
        create_dir(dir)?;
        let path = dir.join(name);
        let me = Holder::me();
        let text = me.text();
        for _ in 0..8 {
            // Written whole under a temporary name, then linked to the lock's name: the link
            // is atomic and fails if the name exists (also on NFS), so a reader never sees a
            // half-written lock and two writers never both succeed.
            let tmp = dir.join(format!(".{name}.{}{TEMPORARY}", me.pid));
            std::fs::write(&tmp, &text).map_err(|e| io_failure(&tmp, e))?;
            let linked = std::fs::hard_link(&tmp, &path);
            let _ = std::fs::remove_file(&tmp);
            match linked {
                Ok(()) => return Ok(WriterLock { path, text }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(io_failure(&path, e)),
            }
            let held = match std::fs::read_to_string(&path) {
                Ok(t) => t,
                // Released meanwhile: try again.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(io_failure(&path, e)),
            };
            let Some(holder) = Holder::parse(&held) else {
                return Err(CliError::BadInput(format!(
                    "{} is not a lock of this program: remove it if no run writes into {}",
                    path.display(),
                    dir.display()
                )));
            };
            if holder.is_dead_here() {
                // Its process ended without releasing it (killed): taken over.
                remove_if_present(&path)?;
                continue;
            }
            let what = if holder.host == me.host {
                "this host".to_string()
            } else {
                format!(
                    "host {} (another machine; if no run of it writes here any more, remove {})",
                    holder.host,
                    path.display()
                )
            };
            return Err(CliError::BadInput(format!(
                "{} is being written by PID {} on {what}, started at {} (Unix seconds): \
                 one writer per output folder; wait for it, or use another --out",
                dir.display(),
                holder.pid,
                holder.since
            )));
        }
        Err(CliError::Failure(format!(
            "{}: could not take the lock (others kept taking it)",
            path.display()
        )))
    }
}

impl Drop for WriterLock {
    fn drop(&mut self) {
        // Only our own lock: a lock taken over by another writer is theirs.
        if std::fs::read_to_string(&self.path).is_ok_and(|t| t == self.text) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// The writer lock of a run's output folder.
pub const LOCK: &str = "grains.lock";
