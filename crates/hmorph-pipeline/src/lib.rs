//! The whole H-Morph pipeline (Owen & Saigal, 2000) as a library: one function per stage, each
//! taking the mesh the stage before handed back ([`Snapshot`]) and returning the next.
//!
//! 1. [`read_surface`] / [`check_surface`]: a closed, outward, all-quad (or mixed) surface.
//! 2. [`tetmesh_stage`]: the boundary-constrained tet mesh (paper 3.2-3.3, `hmorph-recover`).
//! 3. [`front_stage`]: the advancing front that turns tets into hexes (3.4-3.13,
//!    `hmorph-front`), to the end or to a [`FrontLimits`] (hex count, deadline).
//! 4. [`pyramid_stage`]: the global smoothing of 3.14 on the front's mesh, then pyramids on the
//!    quads still facing tets (3.15, `hmorph-pyramid`), so the mesh conforms.
//! 5. [`smooth_stage`]: global smoothing of every interior node on one measure for every kind
//!    (3.14, `hmorph_smooth::global`).
//!
//! [`run_tries`] runs stages 2-5 from several tet meshes (the refinement's radius factor around
//! its default) in parallel and keeps the final mesh with the largest hex share: the front's
//! result depends on the exact tet mesh by a few percent either way.
//!
//! Every stage validates the mesh it hands back and fails with a [`PipelineError`] rather than
//! return an invalid one. A [`Snapshot`] writes to and reads from a file (serde + bincode, with a
//! header and a checksum), so any stage can run alone, later or elsewhere; the bytes carry no
//! clock reading, so equal runs give equal files.
//!
//! ```
//! use hmorph_pipeline::{check_surface, front_stage, pyramid_stage, tetmesh_stage, FrontLimits, Stage};
//! use hmorph_topo::surface::generate::cube;
//!
//! // A unit cube with 2 x 2 quads on each face.
//! let surface = check_surface(cube(2, 1.0), "cube")?;
//! let tets = tetmesh_stage(&surface, &Default::default())?;
//! assert_eq!(tets.stage, Stage::Tetmesh);
//! assert_eq!(tets.mesh.hex_count(), 0);
//!
//! let front = front_stage(tets, &Default::default(), &FrontLimits::default(), &mut |_| {})?;
//! let done = pyramid_stage(front, Some(&Default::default()))?;
//! // The 24 input quads are faces of the final mesh, which fills the cube exactly.
//! let volume: f64 = done.to_volume().cells.iter().map(|c| hmorph_topo::quality::cell_volume(c, &done.to_volume().points)).sum();
//! assert!((volume - 1.0).abs() < 1e-9);
//! assert!(done.mesh.hex_count() > 0);
//!
//! // A snapshot goes through its bytes unchanged.
//! let bytes = done.to_bytes().unwrap();
//! let again = hmorph_pipeline::Snapshot::from_bytes(&bytes, "cube.snap")?;
//! assert_eq!(again.to_bytes().unwrap(), bytes);
//! # Ok::<(), hmorph_pipeline::PipelineError>(())
//! ```

pub mod error;
pub mod snapshot;
pub mod stages;
pub mod tries;

pub use error::PipelineError;
pub use snapshot::{FrontEnd, Snapshot};
pub use stages::{
    check_surface, front_stage, front_then_pyramids, pyramid_stage, read_surface, run_stages, run_to, smooth_stage,
    tetmesh_stage, FrontLimits, FrontProgress, FrontThenPyramids, PreSmoothing, Progress, RunOptions, Stage,
    StageSeconds, StagesRun, Surface, HOLE_PASSES, RESUME_PASSES,
};
pub use tries::{hex_volume_pct, run_tries, try_radius_factor, Tries, TryOutcome, TryRun, DEFAULT_TRIES, MAX_TRIES};
