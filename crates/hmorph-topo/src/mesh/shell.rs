//! The shell of an edge: the tets around it in cyclic order (paper 3.7, Table 1).

use super::elements::{FaceRef, NodeId, TetId, NONE};
use super::Mesh;

/// The tets around an edge `a-b`, in order: tet `i` is `(a, b, ring[i], ring[i+1])` up to an even
/// permutation (so it is positive in that order), with `ring` wrapping around when `closed`.
///
/// A shell is *closed* when the tets go all the way around the edge (an edge inside the tet
/// region), *open* when the walk stops at a face with no tet beyond it (a boundary, a front, a
/// hex): then `ring` has one node more than `tets` and the shell runs from one open face to the other.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Shell {
    /// The edge's first node.
    pub a: NodeId,
    /// The edge's second node.
    pub b: NodeId,
    /// The tets in cyclic order.
    pub tets: Vec<TetId>,
    /// The ring nodes (the tets' other nodes) in the same order.
    pub ring: Vec<NodeId>,
    /// Whether the tets go all the way around.
    pub closed: bool,
}

impl Shell {
    /// Number of tets in the shell.
    pub fn len(&self) -> usize {
        self.tets.len()
    }

    /// Whether the shell has no tets (the edge is not a tet edge).
    pub fn is_empty(&self) -> bool {
        self.tets.is_empty()
    }
}

/// Whether the permutation taking `from` to `to` (same four distinct values) is even.
fn even_permutation(from: [NodeId; 4], to: [NodeId; 4]) -> bool {
    let mut p = [0usize; 4];
    for (i, x) in to.iter().enumerate() {
        p[i] = from.iter().position(|y| y == x).unwrap_or(i);
    }
    let mut inversions = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if p[i] > p[j] {
                inversions += 1;
            }
        }
    }
    inversions % 2 == 0
}

impl Mesh {
    /// The shell of edge `a-b` into `out` (its buffers are reused, so a caller in a loop does not
    /// allocate). Returns `false`, with `out` empty, when `a-b` is not a tet edge.
    pub fn shell_into(&self, a: NodeId, b: NodeId, out: &mut Shell) -> bool {
        out.a = a;
        out.b = b;
        out.tets.clear();
        out.ring.clear();
        out.closed = false;
        let Some(t0) = self.tet_with_edge(a, b) else {
            return false;
        };
        // Orient the first tet as (a, b, c, d) positive, so the ring runs c -> d.
        let (c, d) = self.ring_pair(t0, a, b);
        // Walk forward: from (a, b, c, d) cross the face (a, b, d), opposite c.
        out.tets.push(t0);
        out.ring.push(c);
        out.ring.push(d);
        let mut t = t0;
        let mut far = d;
        let mut near = c;
        loop {
            let next = self.across(t, near);
            match next.tet() {
                None => break,
                Some(n) if n == t0 => {
                    out.closed = true;
                    out.ring.pop();
                    return true;
                }
                Some(n) => {
                    let v = self.tet(n).v;
                    let other = v.iter().copied().find(|&x| x != a && x != b && x != far).unwrap_or(NONE);
                    out.tets.push(n);
                    out.ring.push(other);
                    near = far;
                    far = other;
                    t = n;
                }
            }
        }
        // Open: walk backward from t0 across (a, b, c), opposite d; those tets go in front, in
        // reverse order of the walk (appended, then turned round and rotated to the front, so the
        // buffers are reused).
        let forward = out.tets.len();
        let forward_ring = out.ring.len();
        let mut t = t0;
        let mut far = c;
        let mut near = d;
        loop {
            let next = self.across(t, near);
            let Some(n) = next.tet() else { break };
            let v = self.tet(n).v;
            let other = v.iter().copied().find(|&x| x != a && x != b && x != far).unwrap_or(NONE);
            out.tets.push(n);
            out.ring.push(other);
            near = far;
            far = other;
            t = n;
        }
        let back = out.tets.len() - forward;
        if back > 0 {
            out.tets[forward..].reverse();
            out.tets.rotate_right(back);
            out.ring[forward_ring..].reverse();
            out.ring.rotate_right(back);
        }
        true
    }

    /// The shell of edge `a-b`, or `None` when it is not a tet edge.
    pub fn shell(&self, a: NodeId, b: NodeId) -> Option<Shell> {
        // Room for a typical shell (an interior edge has 4 to 7 tets): one allocation each.
        let mut s = Shell { tets: Vec::with_capacity(12), ring: Vec::with_capacity(13), ..Shell::default() };
        self.shell_into(a, b, &mut s).then_some(s)
    }

    /// For tet `t` with edge `a-b`: its other two nodes `(c, d)` with `(a, b, c, d)` positive.
    pub fn ring_pair(&self, t: TetId, a: NodeId, b: NodeId) -> (NodeId, NodeId) {
        let v = self.tet(t).v;
        let mut rest = v.iter().copied().filter(|&x| x != a && x != b);
        let c = rest.next().unwrap_or(NONE);
        let d = rest.next().unwrap_or(NONE);
        if even_permutation(v, [a, b, c, d]) {
            (c, d)
        } else {
            (d, c)
        }
    }

    /// The neighbour of tet `t` across the face opposite its node `n`.
    #[inline]
    pub fn across(&self, t: TetId, n: NodeId) -> FaceRef {
        let tet = self.tet(t);
        match tet.v.iter().position(|&x| x == n) {
            Some(i) => tet.adj[i],
            None => FaceRef::NONE,
        }
    }
}
