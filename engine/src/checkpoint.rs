//! Versioned, self-checking checkpoint encoding (bytes in, bytes out; the CLI does the file I/O
//! with write-to-temporary-then-rename).
//!
//! Layout: magic b"GRAINSCK" | format version u32 LE | engine version (u16 LE length + UTF-8) |
//! scene spec TOML (u32 LE length + UTF-8) | body (u64 LE length + bincode, standard config) |
//! blake3 of all preceding bytes (32). The body holds the `WorldState` and named attachments
//! (e.g. a running coarse-graining accumulator) so that everything the next step reads is inside.

use crate::error::EngineError;
use crate::scene::SceneSpec;
use crate::world::WorldState;
use serde::{Deserialize, Serialize};

/// First bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"GRAINSCK";
/// 2: scene format 2 inside (friction law `gamma_t`), pair entries by sqrt(m_eff). Format 1
/// files were made under the old friction law and cannot continue under this one. 3: the state
/// gains the moving wall (`WorldState::wall`, plane shear). A state without one is still written
/// as format 2, byte for byte as before (so every older file and every older build reads it);
/// only a state with a moving wall is written as format 3. Both are read.
pub const FORMAT_VERSION: u32 = 3;
/// The format a state without a moving wall is written in (`WorldState` without `wall`).
pub const FORMAT_WITHOUT_WALL: u32 = 2;
/// Version of the engine crate that writes checkpoints (recorded in each; informational).
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// What a checkpoint carries besides the spec: the world's state and the attachments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// The world's dynamic state.
    pub state: WorldState,
    /// Extra named payloads that travel with the state (bincode-encoded by their owners).
    pub attachments: Vec<(String, Vec<u8>)>,
}

/// A decoded checkpoint: a world's state, the spec it is a world of, and the attachments the
/// run's next step needs (`World::checkpoint` makes one, `World::restore` continues it).
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// Version of the engine that wrote it.
    pub engine_version: String,
    /// The scene the state is a world of.
    pub spec: SceneSpec,
    /// The state and the attachments.
    pub body: Body,
}

/// Format 2's state: `WorldState` without the moving wall, field for field in the same order.
#[derive(Serialize)]
struct StateV2Ref<'a> {
    step: u64,
    particles: &'a crate::particles::Particles,
    ref_pos: &'a Vec<glam::DVec2>,
    rebuilds: u64,
    rng: &'a crate::rng::RngState,
    discharged: u64,
}

#[derive(Serialize)]
struct BodyV2Ref<'a> {
    state: StateV2Ref<'a>,
    attachments: &'a Vec<(String, Vec<u8>)>,
}

#[derive(Deserialize)]
struct StateV2 {
    step: u64,
    particles: crate::particles::Particles,
    ref_pos: Vec<glam::DVec2>,
    rebuilds: u64,
    rng: crate::rng::RngState,
    discharged: u64,
}

#[derive(Deserialize)]
struct BodyV2 {
    state: StateV2,
    attachments: Vec<(String, Vec<u8>)>,
}

impl From<BodyV2> for Body {
    fn from(b: BodyV2) -> Body {
        let s = b.state;
        Body {
            state: WorldState {
                step: s.step,
                particles: s.particles,
                ref_pos: s.ref_pos,
                rebuilds: s.rebuilds,
                rng: s.rng,
                discharged: s.discharged,
                wall: None,
            },
            attachments: b.attachments,
        }
    }
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

impl Checkpoint {
    /// A checkpoint of this build: `state` of a world of `spec`, with what the run's next step
    /// reads besides the world (`attachments`: averaging, detectors, records).
    pub fn new(
        spec: &SceneSpec,
        state: WorldState,
        attachments: Vec<(String, Vec<u8>)>,
    ) -> Checkpoint {
        Checkpoint {
            engine_version: ENGINE_VERSION.to_string(),
            spec: spec.clone(),
            body: Body { state, attachments },
        }
    }

    /// The attachment of that name, if the checkpoint has one.
    pub fn attachment(&self, name: &str) -> Option<&[u8]> {
        self.body
            .attachments
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b.as_slice())
    }

    /// The checkpoint's bytes (layout above; `decode` reads them back). Equal checkpoints give
    /// equal bytes.
    pub fn encode(&self) -> Vec<u8> {
        let spec = self.spec.to_toml();
        let (version, body) = if self.body.state.wall.is_some() {
            let body = bincode::serde::encode_to_vec(&self.body, config()).expect("state encodes");
            (FORMAT_VERSION, body)
        } else {
            let s = &self.body.state;
            let legacy = BodyV2Ref {
                state: StateV2Ref {
                    step: s.step,
                    particles: &s.particles,
                    ref_pos: &s.ref_pos,
                    rebuilds: s.rebuilds,
                    rng: &s.rng,
                    discharged: s.discharged,
                },
                attachments: &self.body.attachments,
            };
            let body = bincode::serde::encode_to_vec(&legacy, config()).expect("state encodes");
            (FORMAT_WITHOUT_WALL, body)
        };
        let mut out = Vec::with_capacity(body.len() + spec.len() + 128);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&version.to_le_bytes());
        let ev = self.engine_version.as_bytes();
        out.extend_from_slice(&(ev.len() as u16).to_le_bytes());
        out.extend_from_slice(ev);
        out.extend_from_slice(&(spec.len() as u32).to_le_bytes());
        out.extend_from_slice(spec.as_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&body);
        let sum = blake3::hash(&out);
        out.extend_from_slice(sum.as_bytes());
        out
    }

    /// Decodes and verifies a checkpoint; every failure is one line saying what is wrong.
    pub fn decode(bytes: &[u8]) -> Result<Checkpoint, EngineError> {
        let err = |m: String| Err(EngineError::File(m));
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return err("not a grains checkpoint: wrong magic bytes (foreign file)".into());
        }
        let mut r = Reader {
            bytes,
            at: MAGIC.len(),
        };
        let version = u32::from_le_bytes(r.take::<4>()?);
        if version > FORMAT_VERSION {
            return err(format!(
                "checkpoint format version {version} is newer than this build reads ({FORMAT_VERSION}): \
                 upgrade grains"
            ));
        }
        if version < FORMAT_WITHOUT_WALL {
            return err(format!(
                "checkpoint format version {version} is older than this build reads \
                 ({FORMAT_WITHOUT_WALL}): it was made under the format-1 friction law (c_t = \
                 tangential_damping · c_n), which this build no longer runs; make the state anew \
                 (`grains export` of an older build and `--init` keep the positions)"
            ));
        }
        let ev_len = u16::from_le_bytes(r.take::<2>()?) as usize;
        let ev = r.slice(ev_len)?;
        let spec_len = u32::from_le_bytes(r.take::<4>()?) as usize;
        let spec_bytes = r.slice(spec_len)?;
        let body_len = u64::from_le_bytes(r.take::<8>()?);
        let body_len = usize::try_from(body_len).map_err(|_| truncated())?;
        let body_bytes = r.slice(body_len)?;
        let payload_end = r.at;
        let sum = r.slice(32)?;
        if r.at != bytes.len() {
            return err(format!(
                "checkpoint is corrupt: {} unexpected bytes after the checksum",
                bytes.len() - r.at
            ));
        }
        if blake3::hash(&bytes[..payload_end]).as_bytes() != sum {
            return err("checkpoint is corrupt: checksum mismatch".into());
        }
        let corrupt = |what: &str| EngineError::File(format!("checkpoint is corrupt: {what}"));
        let engine_version = std::str::from_utf8(ev)
            .map_err(|_| corrupt("engine version is not UTF-8"))?
            .to_string();
        let spec_text =
            std::str::from_utf8(spec_bytes).map_err(|_| corrupt("scene spec is not UTF-8"))?;
        let spec = SceneSpec::from_toml(spec_text).map_err(|e| {
            EngineError::File(format!("checkpoint holds an invalid scene spec: {e}"))
        })?;
        let decoded = if version == FORMAT_WITHOUT_WALL {
            decode_bounded::<BodyV2>(body_bytes).map(|(b, used)| (Body::from(b), used))
        } else {
            decode_bounded::<Body>(body_bytes)
        };
        let (body, used) = decoded.map_err(|e| corrupt(&format!("state does not decode ({e})")))?;
        if used != body_bytes.len() {
            return Err(corrupt("state has trailing bytes"));
        }
        let p = &body.state.particles;
        let n = p.bodies.len();
        if p.loads.len() != n || p.ids.len() != n || p.mass.len() != n || p.n_mobile > n {
            return Err(corrupt("particle arrays have inconsistent lengths"));
        }
        // The checksum proves only that the bytes are the ones written, not that a run wrote
        // them: the state must be one of a world of its spec (every reader, `digest` too).
        crate::state_check::validate_state(&spec, &body.state, "checkpoint")?;
        Ok(Checkpoint {
            engine_version,
            spec,
            body,
        })
    }
}

/// Decodes a bincode value (standard config) from `bytes`, refusing any container whose
/// claimed length would take more than 8 bytes of memory per byte of input (no element is
/// encoded in less than one byte nor takes more than 8 in memory but a disk's 64-byte body,
/// encoded in 64): a resealed file's length field of 2^62 is an error, not an allocation that
/// aborts. The limit is a type parameter of bincode's config, so it is chosen by size class.
pub fn decode_bounded<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
) -> Result<(T, usize), bincode::error::DecodeError> {
    let s = bincode::config::standard();
    let n = bytes.len();
    macro_rules! within {
        ($($bits:literal),*) => {
            $( if n <= (1usize << $bits) {
                return bincode::serde::decode_from_slice(bytes, s.with_limit::<{ 1usize << ($bits + 3) }>());
            } )*
        };
    }
    within!(12, 16, 20, 24, 28, 32, 36, 40);
    bincode::serde::decode_from_slice(bytes, s)
}

fn truncated() -> EngineError {
    EngineError::File("checkpoint is truncated".into())
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn slice(&mut self, n: usize) -> Result<&'a [u8], EngineError> {
        let end = self.at.checked_add(n).ok_or_else(truncated)?;
        if end > self.bytes.len() {
            return Err(truncated());
        }
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], EngineError> {
        Ok(self.slice(N)?.try_into().expect("length checked"))
    }
}
