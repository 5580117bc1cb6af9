//! The pipeline's one error type. Display is one line that names the file and what is wrong.

use hmorph_topo::Violation;

/// Why a stage could not run or its mesh could not be handed back.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// Reading or writing a file failed (the io crate's message names the file).
    #[error(transparent)]
    Io(#[from] hmorph_io::IoError),
    /// The surface was read but is not one the pipeline accepts (open, non-manifold, inward,
    /// degenerate, self-intersecting).
    #[error("{file}: {source}")]
    Surface {
        /// The surface file.
        file: String,
        /// What is wrong with it.
        source: hmorph_topo::surface::SurfaceError,
    },
    /// The surface has a triangle and the run goes past the tet mesh: H-Morph's front starts from
    /// an all-quad surface (3.4). Checked before any stage runs.
    #[error(
        "{file}: face {face} is a triangle: the front needs an all-quad surface (`hmorph tetmesh` takes triangles)"
    )]
    NotAllQuads {
        /// The surface file.
        file: String,
        /// The first triangle (input position).
        face: usize,
    },
    /// The boundary-constrained tet mesh could not be built.
    #[error("{file}: {source}")]
    TetMesh {
        /// The surface file.
        file: String,
        /// What failed.
        source: hmorph_recover::TetMeshError,
    },
    /// The advancing front could not start (the tet mesh has no boundary fronts).
    #[error("{file}: advancing front: {source}")]
    Front {
        /// The surface file.
        file: String,
        /// What failed.
        source: hmorph_front::FrontError,
    },
    /// Some input quads take no pyramid even on the tet mesh with no hex at all, so no run of
    /// the front can finish the mesh: the surface is too thin, warped or folded there (gmsh's
    /// quasi-structured quads of a bored cube at 0.15 have quads 0.0012 by 0.07 whose nodes lie
    /// 1e-5 off the face they are on). Found after one such run instead of a dozen reruns.
    #[error(
        "{file}: no pyramid fits on {count} input quads, even with no hex (the first near ({:.4}, {:.4}, {:.4})): the surface is too thin, warped or folded there",
        at[0], at[1], at[2]
    )]
    NoPyramidFits {
        /// The surface file.
        file: String,
        /// How many input quads were left open.
        count: usize,
        /// The centroid of the first.
        at: [f64; 3],
    },
    /// A stage left a mesh that fails validation: a bug of hmorph, never a property of the
    /// input (the mesh is not handed back, so nothing invalid is written).
    #[error(
        "{file}: internal error: the mesh after the {stage} stage is invalid ({count} violations, first {first:?})"
    )]
    Invalid {
        /// The surface file.
        file: String,
        /// The stage that left it.
        stage: crate::Stage,
        /// How many violations.
        count: usize,
        /// The first one.
        first: Violation,
        /// The quads left facing tets among them (`Violation::SplitQuad`; after the pyramid
        /// stage, the quads no pyramid closed).
        open_quads: Vec<[hmorph_topo::mesh::NodeId; 4]>,
    },
    /// A snapshot file is not one this version of hmorph wrote, or is damaged.
    #[error("{file}: not a usable hmorph snapshot: {what}")]
    Snapshot {
        /// The snapshot file.
        file: String,
        /// What is wrong.
        what: String,
    },
}
