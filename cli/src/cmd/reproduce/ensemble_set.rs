//! The shipped ensemble (golden/ensemble/): each case's merged part (every replica, one block
//! each) of an ensemble-profile reproduction, written by `grains reproduce --profile ensemble
//! --replicas … --out OUT --ship golden/ensemble` once every case of OUT has finished, with a
//! manifest of blake3 digests and the commands that make them. Read verified, never rerun:
//! a file whose digest is not the compiled-in manifest's is refused. The manifest names one
//! replica (the cheapest prepared one) whose block CI rebuilds from its recorded command and
//! compares with the shipped bytes (cli/tests/reproduce.rs).

use super::runs::CaseRun;
use crate::error::{CliError, CliResult};
use crate::files;
use grains::cg::filters::FilterOptions;
use grains::cg::Accumulator;
use grains_study::reproduce::claims::Claim;
use grains_study::reproduce::ensemble_verdicts::{
    analyse_ensemble, pair_verdicts, EnsembleFindings, VerdictPair,
};
use grains_study::reproduce::findings::CaseInput;
use grains_study::reproduce::plan::{cases_with, AverageTimes, ReplicaCounts};
use grains_study::reproduce::{Case, Profile, Start};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The shipped manifest, compiled in.
const SHIPPED: &str = include_str!("../../../../golden/ensemble/manifest.toml");

pub const MANIFEST: &str = "manifest.toml";

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// True while the files are a stand-in of another profile (the tiny one's), shipped so
    /// the verification and the rebuild test run before the real ensemble exists.
    pub stand_in: bool,
    pub profile: String,
    /// `--replicas` and `--average` of the runs (`--average` empty: the profile's own).
    pub replicas: String,
    pub average: String,
    /// The command that makes the runs, and the one that writes these files from them.
    pub command: String,
    pub ship: String,
    pub rebuild: Rebuild,
    pub part: Vec<Part>,
}

/// The one replica CI rebuilds: replica `replica` of `case`, alone (`--only CASE --shard
/// K/R`), in OUT/cases/CASE/replicas/rNNNNNN.acc, which must equal that replica's block of the
/// shipped part (with the part's header).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Rebuild {
    pub case: String,
    pub replica: u64,
    pub command: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Part {
    pub case: String,
    pub file: String,
    pub blake3: String,
    pub bytes: u64,
    pub replicas: u64,
    /// Replicas that met the steady criterion before averaging (the others averaged anyway
    /// and count as not steady: never replaced by another seed).
    pub steady_replicas: u64,
}

/// Where the shipped files live in a checkout.
pub fn default_dir() -> PathBuf {
    golden_dir("ensemble")
}

pub fn shipped() -> CliResult<Manifest> {
    compiled_manifest(SHIPPED, "golden/ensemble")
}

/// `golden/NAME` of the checkout this binary was built from.
pub fn golden_dir(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../golden")
        .join(name)
}

/// A manifest compiled into the binary (`include_str!`), parsed; `what` names it in the error.
pub fn compiled_manifest<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> CliResult<T> {
    toml::from_str(text)
        .map_err(|e| CliError::Failure(format!("the compiled-in {what} manifest is corrupt: {e}")))
}

/// The bytes of `path`, if their blake3 is `expected` (else refused, naming both).
pub fn read_verified(path: &Path, expected: &str) -> CliResult<Vec<u8>> {
    let bytes =
        std::fs::read(path).map_err(|e| CliError::Failure(format!("{}: {e}", path.display())))?;
    let digest = blake3::hash(&bytes).to_hex().to_string();
    if digest != expected {
        return Err(CliError::Failure(format!(
            "{}: blake3 {digest} is not the shipped {expected} (restore it with git checkout)",
            path.display()
        )));
    }
    Ok(bytes)
}

/// Every shipped part, by case, each checked against its digest and its replica count.
pub fn load() -> CliResult<(Manifest, Vec<(String, Accumulator)>)> {
    let manifest = shipped()?;
    let dir = default_dir();
    let mut out = Vec::new();
    for p in &manifest.part {
        let path = dir.join(&p.file);
        let acc = Accumulator::decode(&read_verified(&path, &p.blake3)?)?;
        if acc.blocks.len() as u64 != p.replicas || !acc.missing().is_empty() {
            return Err(CliError::Failure(format!(
                "{}: {} replica blocks of {} in the manifest (incomplete part)",
                path.display(),
                acc.blocks.len(),
                p.replicas
            )));
        }
        out.push((p.case.clone(), acc));
    }
    Ok((manifest, out))
}

/// The shipped ensemble as the quick report shows it beside the single runs.
pub struct ShippedEnsemble {
    /// Its analysis under the single runs' filters and under the paper's.
    pub findings: EnsembleFindings,
    /// Per case: replicas and how many met the steady criterion (the manifest's).
    pub replicas: Vec<(String, u64, u64)>,
    /// Where it came from (the manifest's command).
    pub source: String,
}

impl ShippedEnsemble {
    /// A case's replicas and how many met the steady criterion (None: no part for it).
    pub fn replicas_of(&self, case: &str) -> Option<(u64, u64)> {
        self.replicas
            .iter()
            .find(|(name, _, _)| name == case)
            .map(|&(_, n, steady)| (n, steady))
    }

    /// Every single-run claim with the ensemble's verdicts under both filters.
    pub fn verdict_pairs(&self, single: &[Claim]) -> Vec<VerdictPair> {
        let f = &self.findings;
        pair_verdicts(
            single,
            Some(&f.same_filters.claims),
            Some(&f.paper_filters.claims),
        )
    }
}

/// The shipped ensemble analysed as the quick report shows it beside the single runs (analysed
/// with `single_run_filters`). None while only the stand-in is shipped (its tiny scenes are no
/// ensemble of the quick profile's cases).
pub fn findings(single_run_filters: FilterOptions) -> CliResult<Option<ShippedEnsemble>> {
    if shipped()?.stand_in {
        return Ok(None);
    }
    let (manifest, parts) = load()?;
    analyse(&manifest, &parts, single_run_filters).map(Some)
}

/// The parts of `manifest` (its profile's cases, each with its part) analysed beside single
/// runs of `single_run_filters`.
fn analyse(
    manifest: &Manifest,
    parts: &[(String, Accumulator)],
    single_run_filters: FilterOptions,
) -> CliResult<ShippedEnsemble> {
    let profile = Profile::parse(&manifest.profile)?;
    let mut counts = ReplicaCounts::of(profile);
    if !manifest.replicas.is_empty() {
        counts = counts.with_options(&manifest.replicas)?;
    }
    let average = if manifest.average.is_empty() {
        AverageTimes::default()
    } else {
        AverageTimes::parse(&manifest.average)?
    };
    let cases = cases_with(profile, counts, average);
    let mut inputs = Vec::new();
    for case in &cases {
        let Some((_, acc)) = parts.iter().find(|(name, _)| *name == case.name) else {
            return Err(CliError::Failure(format!(
                "{}: no part for case {} of the {} profile",
                default_dir().join(MANIFEST).display(),
                case.name,
                profile.name()
            )));
        };
        inputs.push(CaseInput {
            case,
            acc,
            start_steady: None,
        });
    }
    let findings = analyse_ensemble(single_run_filters, &inputs)?;
    let total: u64 = manifest.part.iter().map(|p| p.replicas).sum();
    let source = format!(
        "golden/ensemble ({} cases, {total} replicas, `{}`)",
        manifest.part.len(),
        manifest.command
    );
    let replicas = manifest
        .part
        .iter()
        .map(|p| (p.case.clone(), p.replicas, p.steady_replicas))
        .collect();
    Ok(ShippedEnsemble {
        findings,
        replicas,
        source,
    })
}

/// What the ensemble was run with: the profile and its options.
pub struct Made<'a> {
    pub profile: Profile,
    pub replicas: ReplicaCounts,
    pub average: AverageTimes,
    pub cases: &'a [Case],
}

impl Made<'_> {
    /// `grains reproduce --profile P --replicas … [--average …] --out OUT` and `extra`.
    fn command(&self, extra: &str) -> String {
        let average = self.average.option_text();
        let average = if average.is_empty() {
            String::new()
        } else {
            format!(" --average {average}")
        };
        format!(
            "grains reproduce --profile {} --replicas {}{average} --out OUT{extra}",
            self.profile.name(),
            self.replicas.option_text()
        )
    }
}

/// `--ship DEST`: every case's merged part as DEST/CASE.acc and DEST/manifest.toml.
pub fn ship(made: &Made, runs: &[CaseRun], dest: &Path) -> CliResult<()> {
    files::create_dir(dest)?;
    let mut parts = Vec::new();
    for (case, run) in made.cases.iter().zip(runs) {
        let bytes = run.acc.encode();
        let file = format!("{}.acc", case.name);
        files::write_atomic(&dest.join(&file), &bytes)?;
        parts.push(Part {
            case: case.name.clone(),
            file,
            blake3: blake3::hash(&bytes).to_hex().to_string(),
            bytes: bytes.len() as u64,
            replicas: run.acc.blocks.len() as u64,
            steady_replicas: run
                .acc
                .blocks
                .iter()
                .filter(|b| b.steady != Some(false))
                .count() as u64,
        });
    }
    let (case, replica) = cheapest_prepared(made, runs)?;
    let manifest = Manifest {
        stand_in: made.profile != Profile::Ensemble,
        profile: made.profile.name().into(),
        replicas: made.replicas.option_text(),
        average: made.average.option_text(),
        command: made.command(""),
        ship: made.command(&format!(" --ship {}", dest.display())),
        rebuild: Rebuild {
            command: made.command(&format!(
                " --only {} --shard {}/{}",
                case.name,
                replica + 1,
                case.replicas
            )),
            case: case.name.clone(),
            replica,
        },
        part: parts,
    };
    let text = toml::to_string(&manifest)
        .map_err(|e| CliError::Failure(format!("the ensemble manifest: {e}")))?;
    let note = if manifest.stand_in {
        "# STAND-IN: these parts are the tiny profile's (meaningless numbers), shipped so that the\n\
         # verification and the rebuild test run; the ensemble profile's parts replace them.\n"
    } else {
        ""
    };
    files::write_atomic(
        &dest.join(MANIFEST),
        format!(
            "# The shipped ensemble (docs/reproduce.md, \"The ensemble profile\"): each case's \
             merged part,\n# made by `command`, written here by `ship`; CI rebuilds `rebuild`.\n\
             {note}\n{text}"
        )
        .as_bytes(),
    )?;
    let total: u64 = manifest.part.iter().map(|p| p.bytes).sum();
    println!(
        "shipped {} parts ({:.1} MB) and {} in {}",
        manifest.part.len(),
        total as f64 / 1e6,
        MANIFEST,
        dest.display()
    );
    Ok(())
}

/// The prepared replica (no mother run before it) with the fewest particle-steps: the one a
/// rebuild test can afford.
fn cheapest_prepared<'a>(made: &Made<'a>, runs: &[CaseRun]) -> CliResult<(&'a Case, u64)> {
    let mut best: Option<(f64, &Case, u64)> = None;
    for (case, run) in made.cases.iter().zip(runs) {
        if case.start != Start::Scratch {
            continue;
        }
        let spec = case.spec(made.profile)?;
        let dt = spec.build()?.dt();
        for b in &run.acc.blocks {
            let cost = spec.n as f64 * (b.settled_at + case.averaging.average_time) / dt;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, case, b.index));
            }
        }
    }
    best.map(|(_, c, k)| (c, k)).ok_or_else(|| {
        CliError::Failure("--ship: no case prepares its replicas, none to rebuild".into())
    })
}

/// The quick profile's check of the shipped ensemble before it runs: every part verified,
/// or refused (a stand-in is verified and said to be one).
pub fn verify_for_quick() -> CliResult<()> {
    let (manifest, parts) = load()?;
    let what = if manifest.stand_in {
        format!(
            "a {} stand-in: the ensemble profile's parts are not shipped yet",
            manifest.profile
        )
    } else {
        format!(
            "--profile {} --replicas {}",
            manifest.profile, manifest.replicas
        )
    };
    eprintln!(
        "golden/ensemble: {} parts verified by blake3, never rerun ({what})",
        parts.len()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    /// Every shipped part is the file its compiled-in manifest names, whole.
    #[test]
    fn the_shipped_parts_match_their_manifest() {
        let (manifest, parts) = super::load().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(parts.len(), manifest.part.len());
        assert!(manifest
            .part
            .iter()
            .any(|p| p.case == manifest.rebuild.case));
    }

    /// The stand-in analysed as a real ensemble is (its own tiny cases): every case with the
    /// manifest's replicas, both filters' cells, and the paper's 1.5 % cap keeping no more
    /// cells than the single runs' looser filters would.
    #[test]
    fn a_shipped_ensemble_is_analysed_under_both_filters_with_its_replicas() {
        use grains_study::reproduce::Profile;
        let (manifest, parts) = super::load().unwrap_or_else(|e| panic!("{e}"));
        let quick = Profile::Quick.filters();
        let e = super::analyse(&manifest, &parts, quick).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            e.findings.same_filters.filters.max_relative_error,
            quick.max_relative_error
        );
        assert_eq!(e.findings.cases.len(), manifest.part.len());
        for (c, p) in e.findings.cases.iter().zip(&manifest.part) {
            assert_eq!(c.name, p.case);
            assert!(c.kept_paper_filters <= c.kept_same_filters, "{c:?}");
        }
        assert_eq!(e.replicas.len(), manifest.part.len());
        assert!(e.replicas.iter().all(|(_, n, s)| *n >= 2 && s <= n));
        assert_eq!(
            e.findings.same_filters.claims.len(),
            e.findings.paper_filters.claims.len()
        );
        // Set beside itself under the same filters, the replicas turn nothing; every claim
        // gets a row with both ensemble columns.
        use super::super::report::Block;
        let single = &e.findings.same_filters.claims;
        let blocks = super::super::ensemble_blocks::verdict_pair_blocks(single, Some(&e));
        let turned = blocks.iter().any(|b| {
            matches!(b, Block::Para(p) if p.starts_with(&format!(
                "Of {} verdicts, the replicas turn 0;", single.len())))
        });
        assert!(turned, "the count of turned verdicts");
        let tables: Vec<usize> = blocks
            .iter()
            .filter_map(|b| match b {
                Block::Table { head, rows } => {
                    assert!(rows.iter().all(|r| r.len() == head.len()));
                    Some(rows.len())
                }
                _ => None,
            })
            .collect();
        assert_eq!(tables, vec![manifest.part.len(), single.len()]);
        // fits.json carries the same: each case's replicas, each claim's three verdicts.
        let json = super::super::summary::ensemble_json(single, &e);
        let cases = json["cases"].as_array().unwrap();
        assert_eq!(cases.len(), manifest.part.len());
        assert_eq!(cases[0]["replicas"], manifest.part[0].replicas);
        let claims = json["claims"].as_array().unwrap();
        assert_eq!(claims.len(), single.len());
        for c in claims {
            assert_eq!(
                c["single_runs"],
                c["ensemble_single_run_filters"]["verdict"]
            );
            assert!(c["ensemble_paper_filters"]["verdict"].is_string(), "{c}");
        }
    }
}
