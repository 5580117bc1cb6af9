//! Why a surface is refused: one variant per problem, each naming the faces, edges and nodes
//! involved by their 0-based index.

use thiserror::Error;

/// A problem that makes a surface unfit for the pipeline. `Display` is one line naming the problem
/// and the ids involved (0-based; node ids are those of the input file, face ids the input order).
/// Node ids after merging are those of the lowest-indexed duplicate, which is an input id too.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SurfaceError {
    /// The surface has no faces at all.
    #[error("no faces")]
    NoFaces,
    /// A node has a NaN or infinite coordinate.
    #[error("node {node} has a non-finite coordinate")]
    NonFiniteCoordinate {
        /// The node.
        node: usize,
    },
    /// A face refers to a node index past the end of the node list.
    #[error("face {face} refers to node {node} but there are {count} nodes")]
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// The offending index.
        node: u64,
        /// How many nodes there are.
        count: usize,
    },
    /// The merge tolerance is negative, zero or not finite.
    #[error("invalid merge tolerance {tolerance}: it must be positive and finite")]
    InvalidTolerance {
        /// The tolerance given.
        tolerance: f64,
    },
    /// A face uses one node twice (after merging duplicates).
    #[error("degenerate face {face}: repeated node {node}")]
    RepeatedNode {
        /// The face.
        face: usize,
        /// The repeated node.
        node: usize,
    },
    /// A face has (a) zero-area triangle: three of its nodes are exactly collinear.
    #[error("degenerate face {face}: zero area (nodes {}, {}, {} are collinear)", .nodes[0], .nodes[1], .nodes[2])]
    ZeroArea {
        /// The face.
        face: usize,
        /// Three collinear nodes of the face.
        nodes: [usize; 3],
    },
    /// A quad is not convex: at one corner it turns against its own (Newell) normal. A hex or
    /// pyramid standing on a planar such quad is inverted at that corner whatever its other nodes;
    /// on a warped one only an element leaning far sideways could avoid it.
    #[error("degenerate face {face}: not convex at node {node} (the corner turns against the face's normal)")]
    ConcaveQuad {
        /// The quad.
        face: usize,
        /// The node at the reflex (or straight) corner.
        node: usize,
    },
    /// Two faces have the same set of nodes.
    #[error("duplicate faces {first} and {second}: same nodes")]
    DuplicateFace {
        /// The lower face id.
        first: usize,
        /// The higher face id.
        second: usize,
    },
    /// An edge is used by a single face: the surface has a hole.
    #[error("open surface: edge {a}-{b} is used by 1 face (face {face})")]
    OpenEdge {
        /// Lower node id of the edge.
        a: usize,
        /// Higher node id of the edge.
        b: usize,
        /// The only face using it.
        face: usize,
    },
    /// An edge is used by three or more faces.
    #[error("non-manifold edge {a}-{b}: used by {} faces ({})", .faces.len(), join(.faces))]
    NonManifoldEdge {
        /// Lower node id of the edge.
        a: usize,
        /// Higher node id of the edge.
        b: usize,
        /// The faces using it, ascending.
        faces: Vec<usize>,
    },
    /// A face's orientation disagrees with its neighbours': an edge runs the same way in both.
    #[error("face {face} is flipped against its neighbours (edge {a}-{b} runs the same way in faces {face} and {neighbour})")]
    FlippedFace {
        /// The face judged flipped (the one with the most such edges, lowest id on ties).
        face: usize,
        /// The edge's first node, in the direction both faces run it.
        a: usize,
        /// The edge's second node.
        b: usize,
        /// The neighbour across that edge.
        neighbour: usize,
    },
    /// The faces around a node form more than one fan (e.g. two solids touching at a node).
    #[error("non-manifold node {node}: its faces form {fans} separate fans (faces {})", join(.faces))]
    NonManifoldNode {
        /// The node.
        node: usize,
        /// How many separate fans.
        fans: usize,
        /// One face of each fan.
        faces: Vec<usize>,
    },
    /// Two faces that share no edge or node legally intersect.
    #[error("self-intersection: faces {first} and {second} intersect")]
    SelfIntersection {
        /// The lower face id.
        first: usize,
        /// The higher face id.
        second: usize,
    },
    /// A quad's two triangles on diagonal 0-2 overlap (a quad folded onto itself).
    #[error("self-intersection: face {face} folds onto itself (its triangles on diagonal 0-2 overlap)")]
    FoldedQuad {
        /// The quad.
        face: usize,
    },
    /// A closed component encloses exactly zero volume in floating point.
    #[error("component {component} (face {face}) encloses zero volume")]
    ZeroVolume {
        /// The component (numbered by lowest face id).
        component: usize,
        /// Its lowest face id.
        face: usize,
    },
    /// No ray from a node of the component avoided every edge and node of the others.
    #[error("cannot decide whether component {component} (node {node}) is nested in another")]
    NestingUndecided {
        /// The component.
        component: usize,
        /// The node rays were cast from.
        node: usize,
    },
}

fn join(v: &[usize]) -> String {
    v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")
}
