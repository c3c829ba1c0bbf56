//! Hostile checkpoint bytes: truncations, byte flips, foreign and future files are refused with
//! one clear line each, never a panic and never a silently accepted state.

use grains::checkpoint::{Checkpoint, FORMAT_VERSION, MAGIC};
use grains::rng::Rng;
use grains::{SceneSpec, World};

fn real_checkpoint() -> Vec<u8> {
    let mut spec = SceneSpec::builtin("box").unwrap();
    spec.set("n", "40").unwrap();
    let mut w = spec.build().unwrap();
    w.run(100).unwrap();
    w.checkpoint(&spec, Vec::new()).encode()
}

fn message(bytes: &[u8]) -> String {
    match Checkpoint::decode(bytes) {
        Ok(_) => panic!("damaged checkpoint accepted"),
        Err(e) => e.to_string(),
    }
}

const KNOWN: [&str; 5] = [
    "not a grains checkpoint: wrong magic bytes (foreign file)",
    "checkpoint is truncated",
    "checkpoint is corrupt: checksum mismatch",
    "checkpoint format version",
    "checkpoint is corrupt: ",
];

fn assert_known(m: &str) {
    assert!(!m.contains('\n'), "one line: {m}");
    assert!(
        KNOWN.iter().any(|k| m.starts_with(k)),
        "unexpected message: {m}"
    );
}

#[test]
fn intact_checkpoint_decodes_to_the_same_world() {
    let bytes = real_checkpoint();
    let ck = Checkpoint::decode(&bytes).unwrap();
    let w = World::restore(&ck).unwrap();
    assert_eq!(w.checkpoint(&ck.spec, Vec::new()).encode(), bytes);
}

#[test]
fn every_truncation_is_refused() {
    let bytes = real_checkpoint();
    for len in 0..bytes.len() {
        let m = message(&bytes[..len]);
        let expected = if len < MAGIC.len() {
            KNOWN[0]
        } else {
            KNOWN[1]
        };
        assert_eq!(m, expected, "truncated to {len} bytes");
    }
}

#[test]
fn random_byte_flips_are_refused() {
    let bytes = real_checkpoint();
    let mut rng = Rng::new(99, 0);
    for _ in 0..3000 {
        let mut b = bytes.clone();
        let flips = 1 + (rng.next_u64() % 4) as usize;
        for _ in 0..flips {
            let at = (rng.next_u64() % b.len() as u64) as usize;
            b[at] ^= 1 << (rng.next_u64() % 8);
        }
        if b == bytes {
            continue;
        }
        assert_known(&message(&b));
    }
}

#[test]
fn foreign_and_future_files_are_refused_with_their_own_message() {
    assert_eq!(
        message(b"PK\x03\x04 a zip file, not a checkpoint"),
        KNOWN[0]
    );
    assert_eq!(message(b""), KNOWN[0]);
    let mut future = real_checkpoint();
    future[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    assert_eq!(
        message(&future),
        format!(
            "checkpoint format version {} is newer than this build reads ({FORMAT_VERSION}): upgrade grains",
            FORMAT_VERSION + 1
        )
    );
    let mut extra = real_checkpoint();
    extra.push(0);
    assert!(message(&extra).starts_with("checkpoint is corrupt"));
}
