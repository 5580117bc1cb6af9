//! The mesh between two stages, and its file format.
//!
//! A snapshot file is `MAGIC`, the format version (u32, little endian), the payload's length
//! (u64), the payload (the [`Snapshot`] in bincode's standard configuration) and the payload's
//! CRC-32. Reading checks all of them before decoding, then validates the mesh, so a truncated,
//! damaged or foreign file is an error naming the file, never a panic or a mesh that breaks a
//! later stage. The bytes hold no clock reading: the same input and options give the same file.

use crate::error::PipelineError;
use crate::stages::PreSmoothing;
use crate::Stage;
use hmorph_front::FrontReport;
use hmorph_pyramid::PyramidReport;
use hmorph_recover::{TetMeshOptions, TetMeshReport};
use hmorph_smooth::GlobalReport;
use hmorph_topo::Mesh;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The first bytes of every snapshot file.
pub const MAGIC: &[u8; 8] = b"HMORPHSN";

/// The snapshot format this build reads and writes; bumped whenever [`Snapshot`] or a type in it
/// changes shape.
pub const FORMAT_VERSION: u32 = 14;

/// Why the front stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrontEnd {
    /// Every front was processed or failed (the paper's end).
    Finished,
    /// The front reached the hex count it was allowed (`--max-hexes`).
    MaxHexes,
    /// The front ran out of time (`--time-limit`).
    TimeLimit,
}

/// The mesh after a stage, with what the stages so far reported: everything the next stage
/// needs, so any stage can run alone from a snapshot. In files the reports hold counts only
/// (see [`Snapshot::to_bytes`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot {
    /// The last stage that ran.
    pub stage: Stage,
    /// The input surface, as named when it was read.
    pub surface: String,
    /// The volume the input surface encloses.
    pub enclosed_volume: f64,
    /// The tet stage's settings.
    pub tet_options: TetMeshOptions,
    /// The mesh.
    pub mesh: Mesh,
    /// The tet stage's report (seconds zeroed).
    pub tetmesh: TetMeshReport,
    /// The front's report, once it ran.
    pub front: Option<FrontReport>,
    /// Why the front stopped, once it ran.
    pub front_end: Option<FrontEnd>,
    /// The pyramid stage's report, once it ran.
    pub pyramids: Option<PyramidReport>,
    /// Times the front was run again with fewer hexes because the pyramids could not finish the
    /// mesh it left (see `front_then_pyramids`; 0 almost always).
    pub front_retries: usize,
    /// Times the front was resumed where the pyramid stage had given hexes back (or, in the hole
    /// passes, beside the holes of the first layer), in the passes that led to this mesh (see
    /// `front_then_pyramids`): its report counts their work.
    pub front_resumes: usize,
    /// The global smoothing the pyramid stage ran first, if it did.
    pub smoothing_before_pyramids: Option<PreSmoothing>,
    /// The smooth stage's report, once it ran.
    pub smoothing: Option<GlobalReport>,
}

/// [`Snapshot`] as written: the same fields in the same order (bincode is positional), borrowed.
#[derive(Serialize)]
struct Saved<'a> {
    stage: Stage,
    surface: &'a str,
    enclosed_volume: f64,
    tet_options: TetMeshOptions,
    mesh: &'a Mesh,
    tetmesh: TetMeshReport,
    front: Option<&'a FrontReport>,
    front_end: Option<FrontEnd>,
    pyramids: Option<&'a PyramidReport>,
    front_retries: usize,
    front_resumes: usize,
    smoothing_before_pyramids: Option<&'a PreSmoothing>,
    smoothing: Option<&'a GlobalReport>,
}

/// The report with its wall-clock figures zeroed.
fn without_timings(r: &TetMeshReport) -> TetMeshReport {
    TetMeshReport {
        seconds_delaunay: 0.0,
        seconds_recovery: 0.0,
        seconds_exterior: 0.0,
        seconds_refinement: 0.0,
        seconds_improvement: 0.0,
        ..r.clone()
    }
}

impl Snapshot {
    /// The snapshot file's bytes. The tet stage's wall-clock figures are written as 0, so equal
    /// runs give equal bytes (and a snapshot read back has them at 0).
    pub fn to_bytes(&self) -> Result<Vec<u8>, bincode::error::EncodeError> {
        let saved = Saved {
            stage: self.stage,
            surface: &self.surface,
            enclosed_volume: self.enclosed_volume,
            tet_options: self.tet_options,
            mesh: &self.mesh,
            tetmesh: without_timings(&self.tetmesh),
            front: self.front.as_ref(),
            front_end: self.front_end,
            pyramids: self.pyramids.as_ref(),
            front_retries: self.front_retries,
            front_resumes: self.front_resumes,
            smoothing_before_pyramids: self.smoothing_before_pyramids.as_ref(),
            smoothing: self.smoothing.as_ref(),
        };
        let payload = bincode::serde::encode_to_vec(&saved, bincode::config::standard())?;
        let mut out = Vec::with_capacity(payload.len() + 24);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        Ok(out)
    }

    /// A snapshot from a file's bytes (`file` names it in errors). Checks the header, the length
    /// and the checksum, decodes, and validates the mesh for its stage.
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Snapshot, PipelineError> {
        let bad = |what: String| PipelineError::Snapshot { file: file.to_string(), what };
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(bad("it does not start as one (no HMORPHSN header)".into()));
        }
        let rest = &bytes[MAGIC.len()..];
        let (version, rest) = rest.split_first_chunk::<4>().ok_or_else(|| bad("truncated in its header".into()))?;
        let version = u32::from_le_bytes(*version);
        if version != FORMAT_VERSION {
            return Err(bad(format!("format version {version}, this hmorph reads version {FORMAT_VERSION}")));
        }
        let (len, rest) = rest.split_first_chunk::<8>().ok_or_else(|| bad("truncated in its header".into()))?;
        let len = u64::from_le_bytes(*len);
        if rest.len() as u64 != len.saturating_add(4) {
            return Err(bad(format!("{} bytes of payload and checksum, the header says {len} and 4", rest.len())));
        }
        let (payload, crc) = rest.split_at(rest.len() - 4);
        if crc32fast::hash(payload).to_le_bytes() != crc {
            return Err(bad("its checksum does not match (the file is damaged)".into()));
        }
        // The payload is as written (checksum), so the limit only guards against a forged length.
        let config = bincode::config::standard().with_limit::<{ 1 << 34 }>();
        let (snap, used): (Snapshot, usize) =
            bincode::serde::decode_from_slice(payload, config).map_err(|e| bad(format!("cannot decode it: {e}")))?;
        if used != payload.len() {
            return Err(bad(format!("{} bytes after its end", payload.len() - used)));
        }
        let violations = crate::stages::stage_violations(&snap);
        if let Some(first) = violations.first() {
            return Err(bad(format!("its mesh is invalid ({} violations, first {first:?})", violations.len())));
        }
        Ok(snap)
    }

    /// Writes the snapshot to `path` atomically (nothing is left there on error).
    pub fn write(&self, path: &Path) -> Result<(), PipelineError> {
        let bytes = self.to_bytes().map_err(|e| PipelineError::Snapshot {
            file: path.display().to_string(),
            what: format!("cannot encode it: {e}"),
        })?;
        Ok(hmorph_io::write_bytes(path, &bytes)?)
    }

    /// Reads a snapshot file (see [`Snapshot::from_bytes`]).
    pub fn read(path: &Path) -> Result<Snapshot, PipelineError> {
        let bytes = hmorph_io::read_bytes(path)?;
        Snapshot::from_bytes(&bytes, &path.display().to_string())
    }
}
