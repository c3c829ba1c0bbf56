//! `grains fuzz`: a bounded mutational fuzz run of the hostile-input decoders — the checkpoint
//! decoder, the accumulator-part decoder and the scene TOML parser — from seeds made in-process
//! (a real checkpoint, a real part, every built-in scene's TOML), and the checkpoint again with
//! every mutant resealed (a fresh checksum) so the decoding and validation behind the checksum
//! are fuzzed too. Resealed the same way: accumulator parts (`accumulator-resealed`, with a fresh
//! length field too) and a checkpoint's averaging, steady-detector and steady-reference
//! attachments (`attachments-resealed`), each read back as its command reads it and used (fields
//! and a merge of the part; a few observed steps of the attachment). Mutations: bit flips, random
//! bytes, random 8-byte words (to hit length fields), truncations, splices; for TOML also value
//! and line edits. Counts inputs, rejections and acceptances; any panic or an input taking over
//! a second fails the run.

use crate::args;
use crate::error::{CliError, CliResult};
use clap::Args;
use grains::cg::averaging::AveragingPlan;
use grains::cg::bracket::Reference;
use grains::cg::steady::{SteadyCriterion, SteadyDetector};
use grains::cg::{Accumulator, Averaging};
use grains::rng::Rng;
use grains::scene::Setting;
use grains::{Checkpoint, SceneKind, SceneSpec};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct FuzzArgs {
    /// checkpoint | checkpoint-resealed (mutants get a fresh checksum, so the decoding and
    /// validation behind it are fuzzed) | attachments-resealed (a checkpoint's averaging,
    /// steady-detector and steady-reference attachments mutated, the checkpoint resealed) |
    /// accumulator | accumulator-resealed (mutants get a fresh length and checksum) | scene.
    #[arg(long)]
    target: String,
    /// Wall seconds to fuzz for.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    seconds: f64,
    /// Seed of the mutations (a run is reproducible from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(Default)]
struct Stats {
    inputs: u64,
    rejected: u64,
    accepted: u64,
    /// Accepted inputs that differ from every seed (a decoder that accepts damage).
    accepted_changed: u64,
    panics: u64,
    slow: u64,
}

fn seeds(target: &str) -> CliResult<Vec<Vec<u8>>> {
    let mut spec = SceneSpec::builtin("box")?;
    spec.apply(Setting::N(30))?;
    let mut w = spec.build()?;
    Ok(match target {
        "checkpoint" => {
            w.run(50)?;
            vec![w.checkpoint(&spec, Vec::new()).encode()]
        }
        // The checkpoint without its checksum: every mutant is resealed (`reseal`), so the
        // decoding and validation behind the checksum are what is fuzzed.
        "checkpoint-resealed" => {
            w.run(50)?;
            let bytes = w.checkpoint(&spec, Vec::new()).encode();
            vec![bytes[..bytes.len() - 32].to_vec()]
        }
        "accumulator" => vec![averaged(&spec, &mut w, None)?.acc.encode()],
        // The part without its checksum: every mutant gets a fresh length field and checksum.
        "accumulator-resealed" => {
            let bytes = averaged(&spec, &mut w, None)?.acc.encode();
            vec![bytes[..bytes.len() - 32].to_vec()]
        }
        // One seed per attachment, tagged by its first byte (`ATTACHMENTS`): the averaging
        // state (with its steady detector still deciding), a detector, a reference.
        "attachments-resealed" => {
            let criterion = SteadyCriterion {
                window: 0.01,
                windows: 2,
                tolerance: 0.5,
                max_settle: 1.0,
            };
            let avg = averaged(&spec, &mut w, Some(criterion))?;
            let detector = SteadyDetector::new(&criterion, w.dt(), w.step_number(), 0, 1)?;
            let reference = Reference {
                speed: 1.0,
                error: 0.1,
            };
            [avg.encode(), detector.encode(), reference.encode()]
                .into_iter()
                .enumerate()
                .map(|(k, b)| [vec![k as u8], b].concat())
                .collect()
        }
        "scene" => SceneKind::ALL
            .iter()
            .map(|k| SceneSpec::builtin(k.name()).map(|s| s.to_toml().into_bytes()))
            .collect::<Result<_, _>>()?,
        other => {
            return Err(CliError::BadInput(format!(
                "invalid --target = {other}: allowed checkpoint | checkpoint-resealed | \
                 attachments-resealed | accumulator | accumulator-resealed | scene"
            )))
        }
    })
}

/// A short averaging run of `w` (time blocks; with `steady`, stopped while the detector is
/// still deciding, so the state carries one).
fn averaged(
    spec: &SceneSpec,
    w: &mut grains::World,
    steady: Option<SteadyCriterion>,
) -> CliResult<Averaging> {
    let plan = AveragingPlan {
        settle_time: 0.0,
        average_time: 0.01,
        sample_every: 0.002,
        cg_width: 1.0,
        kernel: grains::cg::kernel::KernelShape::Box,
        spacing: None,
        time_blocks: 2,
        steady,
        steady_reference: None,
    };
    let mut a = Averaging::new(spec, w, &plan)?;
    let left = match steady {
        Some(_) => 3,
        None => a.remaining_steps(w),
    };
    a.run(w, left)?;
    Ok(a)
}

/// The attachments the `attachments-resealed` target mutates, by the tag in a seed's first
/// byte.
const ATTACHMENTS: [&str; 3] = [
    grains::cg::averaging::ATTACHMENT,
    grains::cg::steady::ATTACHMENT,
    grains::cg::bracket::ATTACHMENT,
];

/// An accumulator part's bytes without their checksum, with a fresh length field and
/// checksum (as anyone can rewrite both).
fn reseal_accumulator(bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    if b.len() >= 20 {
        let len = (b.len() - 20) as u64;
        b[12..20].copy_from_slice(&len.to_le_bytes());
    }
    reseal(&b)
}

/// The checkpoint of a small box world with one mutated attachment (tag byte, then its
/// bytes), resealed, read back as `resume` reads it and stepped a few steps.
fn attachment_resealed(base: &Checkpoint, input: &[u8]) -> bool {
    let Some((&tag, bytes)) = input.split_first() else {
        return false;
    };
    let name = ATTACHMENTS[tag as usize % ATTACHMENTS.len()];
    let mut ck = base.clone();
    ck.body.attachments = vec![(name.to_string(), bytes.to_vec())];
    let Ok(ck) = Checkpoint::decode(&ck.encode()) else {
        return false;
    };
    let Ok(mut w) = grains::World::restore(&ck) else {
        return false;
    };
    let bytes = ck.attachment(name).unwrap_or_default();
    match tag as usize % ATTACHMENTS.len() {
        0 => Averaging::decode(bytes)
            .and_then(|a| a.validate_for(&ck.spec).map(|_| a))
            .is_ok_and(|mut a| {
                let _ = a.run(&mut w, 5);
                let _ = grains::cg::fields::Fields::from_accumulator(&a.acc, 1.0);
                true
            }),
        1 => SteadyDetector::decode(bytes).is_ok_and(|mut d| {
            for _ in 0..5 {
                if w.step().is_err() {
                    break;
                }
                let _ = d.observe(&w);
            }
            true
        }),
        _ => Reference::decode(bytes).is_ok(),
    }
}

fn mutate(rng: &mut Rng, seed: &[u8], pool: &[Vec<u8>], text: bool) -> Vec<u8> {
    let mut b = seed.to_vec();
    let edits = 1 + rng.next_u64() % 4;
    for _ in 0..edits {
        let len = b.len().max(1) as u64;
        let at = (rng.next_u64() % len) as usize;
        match rng.next_u64() % if text { 7 } else { 5 } {
            0 if !b.is_empty() => b[at] ^= 1 << (rng.next_u64() % 8),
            1 if !b.is_empty() => b[at] = rng.next_u64() as u8,
            2 if b.len() >= 8 => {
                let at = at.min(b.len() - 8);
                b[at..at + 8].copy_from_slice(&rng.next_u64().to_le_bytes());
            }
            3 => b.truncate(at),
            4 => {
                let other = &pool[(rng.next_u64() % pool.len() as u64) as usize];
                let from = (rng.next_u64() % other.len().max(1) as u64) as usize;
                let tail: Vec<u8> = other[from..].to_vec();
                b.truncate(at);
                b.extend(tail);
            }
            5 => {
                // Replace a number-like run with an extreme token.
                let tokens: [&[u8]; 8] = [
                    b"nan",
                    b"inf",
                    b"-1",
                    b"1e308",
                    b"0",
                    b"18446744073709551616",
                    b"\"x\"",
                    b"[]",
                ];
                let t = tokens[(rng.next_u64() % 8) as usize];
                let end = (at + 1 + (rng.next_u64() % 6) as usize).min(b.len());
                b.splice(at..end, t.iter().copied());
            }
            _ => {
                // Drop or duplicate a line.
                let lines: Vec<&[u8]> = b.split(|&c| c == b'\n').collect();
                let k = (rng.next_u64() % lines.len() as u64) as usize;
                let mut out: Vec<u8> = Vec::new();
                for (i, l) in lines.iter().enumerate() {
                    if i == k && rng.next_u64().is_multiple_of(2) {
                        continue;
                    }
                    out.extend_from_slice(l);
                    out.push(b'\n');
                    if i == k {
                        out.extend_from_slice(l);
                        out.push(b'\n');
                    }
                }
                b = out;
            }
        }
    }
    b
}

/// `bytes` with a fresh blake3 appended, as anyone can reseal a file.
fn reseal(bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    out.extend_from_slice(blake3::hash(bytes).as_bytes());
    out
}

fn decode(target: &str, bytes: &[u8], base: Option<&Checkpoint>) -> bool {
    match target {
        // Restored, the state must also step (a fault is an answer; a panic is not).
        "checkpoint-resealed" => Checkpoint::decode(&reseal(bytes))
            .and_then(|ck| grains::World::restore(&ck))
            .is_ok_and(|mut w| {
                let _ = w.run(5);
                true
            }),
        "checkpoint" => Checkpoint::decode(bytes)
            .and_then(|ck| grains::World::restore(&ck))
            .is_ok(),
        "accumulator" => Accumulator::decode(bytes).is_ok(),
        // Read back, the part must also give fields and merge (a refusal is an answer).
        "accumulator-resealed" => Accumulator::decode(&reseal_accumulator(bytes)).is_ok_and(|a| {
            let _ = grains::cg::fields::Fields::from_accumulator(&a, 1.0);
            let _ = a.missing();
            let _ = Accumulator::merge(vec![a.clone(), a]);
            true
        }),
        "attachments-resealed" => base.is_some_and(|b| attachment_resealed(b, bytes)),
        // Parse and validate; build (the preparation) only for small scenes, so that a valid
        // but huge scene (n = 10 million) does not turn the fuzz run into a benchmark.
        _ => std::str::from_utf8(bytes).ok().is_some_and(|t| {
            SceneSpec::from_toml(t).is_ok_and(|s| s.n > 5000 || s.build().is_ok())
        }),
    }
}

pub fn run(a: FuzzArgs) -> CliResult<()> {
    let (target, seconds, seed) = (a.target.as_str(), a.seconds, a.seed);
    let pool = seeds(target)?;
    // The checkpoint the attachments ride in: the world they were made on.
    let carrier = match target {
        "attachments-resealed" => {
            let mut spec = SceneSpec::builtin("box")?;
            spec.apply(Setting::N(30))?;
            let mut w = spec.build()?;
            w.run(50)?;
            Some(w.checkpoint(&spec, Vec::new()))
        }
        _ => None,
    };
    let mut rng = Rng::new(seed, 99);
    let mut stats = Stats::default();
    let start = Instant::now();
    std::panic::set_hook(Box::new(|_| {}));
    while start.elapsed().as_secs_f64() < seconds {
        let base = &pool[(rng.next_u64() % pool.len() as u64) as usize];
        let input = mutate(&mut rng, base, &pool, target == "scene");
        let t = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            decode(target, &input, carrier.as_ref())
        }));
        stats.inputs += 1;
        if t.elapsed() > Duration::from_secs(1) {
            stats.slow += 1;
        }
        match outcome {
            Ok(true) => {
                stats.accepted += 1;
                stats.accepted_changed += u64::from(!pool.contains(&input));
            }
            Ok(false) => stats.rejected += 1,
            Err(_) => stats.panics += 1,
        }
    }
    let _ = std::panic::take_hook();
    println!(
        "fuzz {target}: {} inputs, {} rejected, {} accepted ({} differing from a seed), {} panics, {} over 1 s ({:.0} s)",
        stats.inputs, stats.rejected, stats.accepted, stats.accepted_changed, stats.panics, stats.slow, seconds
    );
    // A resealed mutant may be a valid state (a velocity changed a little): accepting it is
    // right; only panics and slow inputs fail.
    let binary = target == "checkpoint" || target == "accumulator";
    if stats.panics > 0 || stats.slow > 0 || (binary && stats.accepted_changed > 0) {
        return Err(CliError::Failure(format!(
            "fuzz {target}: {} panics, {} slow inputs",
            stats.panics, stats.slow
        )));
    }
    Ok(())
}
