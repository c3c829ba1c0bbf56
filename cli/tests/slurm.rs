//! The SLURM example for real: a one-node cluster of this machine
//! (`examples/slurm/local-cluster.sh`), a sharded ensemble through `sbatch --array` and the
//! dependent merge; the merged bytes must equal the one-machine run. Needs root and Debian's
//! slurm-wlm + munge (the script installs them with apt-get), so it is `--ignored`:
//! `cargo test --release -p grains-cli --test slurm -- --ignored`. Where the cluster cannot run
//! (not root, no apt-get, no package source) it says so and passes.

use std::path::PathBuf;
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

#[test]
#[ignore]
fn slurm_array_then_merge_equals_one_machine() {
    let cluster = repo().join("examples/slurm/local-cluster.sh");
    let work = std::env::temp_dir().join(format!("grains-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let dir = work.join("cluster");
    let start = Command::new(&cluster)
        .args(["start", dir.to_str().unwrap()])
        .output()
        .unwrap();
    if start.status.code() == Some(3) {
        eprintln!("skipped: {}", String::from_utf8_lossy(&start.stderr).trim());
        return;
    }
    assert!(
        start.status.success(),
        "cluster did not start: {}",
        String::from_utf8_lossy(&start.stderr)
    );
    let dir = String::from_utf8(start.stdout).unwrap().trim().to_string();
    let conf = format!("{dir}/slurm.conf");
    let stop = || {
        let _ = Command::new(&cluster).args(["stop", &dir]).output();
    };
    let grains = env!("CARGO_BIN_EXE_grains");
    let args = [
        "--scene",
        "box",
        "--set",
        "n=150",
        "--replicas",
        "6",
        "--settle",
        "0.1",
        "--average",
        "0.2",
        "--sample-every",
        "0.05",
    ];
    let local = work.join("local");
    let o = Command::new(grains)
        .arg("ensemble")
        .args(args)
        .args(["--out", local.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let sub = Command::new(repo().join("examples/slurm/submit-ensemble.sh"))
        .env("SLURM_CONF", &conf)
        .current_dir(&work)
        .args(["--cpus", "1", "--time", "00:10:00", "--mem", "200M"])
        .args([grains, work.join("slurm").to_str().unwrap(), "3"])
        .args(args)
        .output()
        .unwrap();
    if !sub.status.success() {
        stop();
        panic!("submit failed: {}", String::from_utf8_lossy(&sub.stderr));
    }
    let jobs = String::from_utf8(sub.stdout).unwrap();
    let ids: Vec<&str> = jobs.split_whitespace().collect();
    let mut finished = false;
    for _ in 0..600 {
        let q = Command::new("squeue")
            .env("SLURM_CONF", &conf)
            .args(["-h", "-j", &ids.join(","), "-o", "%A"])
            .output()
            .unwrap();
        if q.stdout.iter().all(|b| b.is_ascii_whitespace()) {
            finished = true;
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(500));
    }
    let merged = std::fs::read(work.join("slurm/merged.acc"));
    stop();
    assert!(finished, "jobs did not finish in 5 minutes");
    assert_eq!(
        merged.expect("merge job wrote merged.acc"),
        std::fs::read(local.join("part-1-of-1.acc")).unwrap()
    );
}
