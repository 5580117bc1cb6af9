//! A bounding-volume hierarchy over boxes, for finding the pairs of triangles close enough to be
//! tested exactly. Built by median splits on the longest axis; deterministic.

use glam::DVec3;

/// An axis-aligned box, closed: boxes that touch overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box (the identity of [`Aabb::union`]).
    pub const EMPTY: Aabb = Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) };

    /// The smallest box holding all `pts`.
    pub fn of(pts: &[DVec3]) -> Aabb {
        pts.iter().fold(Aabb::EMPTY, |b, &p| Aabb { min: b.min.min(p), max: b.max.max(p) })
    }

    /// The smallest box holding both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// True when the closed boxes share a point.
    #[inline]
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x
            && o.min.x <= self.max.x
            && self.min.y <= o.max.y
            && o.min.y <= self.max.y
            && self.min.z <= o.max.z
            && o.min.z <= self.max.z
    }

    fn centre(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }
}

const LEAF: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    bb: Aabb,
    /// Leaf: range `start..start + count` of `order`. Inner (count 0): children `start`, `start + 1`.
    start: u32,
    count: u32,
}

/// A BVH over a list of boxes, answering "which boxes overlap this one".
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    boxes: Vec<Aabb>,
}

impl Bvh {
    /// Build over `boxes` (indexed by position).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF + 1),
            order: (0..boxes.len() as u32).collect(),
            boxes: boxes.to_vec(),
        };
        let centres: Vec<DVec3> = boxes.iter().map(Aabb::centre).collect();
        bvh.nodes.push(Node { bb: Aabb::EMPTY, start: 0, count: 0 });
        bvh.split(0, 0, boxes.len(), boxes, &centres);
        bvh
    }

    fn split(&mut self, node: usize, lo: usize, hi: usize, boxes: &[Aabb], centres: &[DVec3]) {
        let items = &mut self.order[lo..hi];
        let bb = items.iter().fold(Aabb::EMPTY, |b, &i| b.union(boxes[i as usize]));
        if hi - lo <= LEAF {
            self.nodes[node] = Node { bb, start: lo as u32, count: (hi - lo) as u32 };
            return;
        }
        let cb = items.iter().fold(Aabb::EMPTY, |b, &i| {
            let c = centres[i as usize];
            Aabb { min: b.min.min(c), max: b.max.max(c) }
        });
        let ext = cb.max - cb.min;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = (hi - lo) / 2;
        // Ties broken by index so that the split is a total order: deterministic.
        items.select_nth_unstable_by(mid, |&a, &b| {
            centres[a as usize][axis].total_cmp(&centres[b as usize][axis]).then(a.cmp(&b))
        });
        let left = self.nodes.len();
        let blank = Node { bb: Aabb::EMPTY, start: 0, count: 0 };
        self.nodes.push(blank);
        self.nodes.push(blank);
        self.nodes[node] = Node { bb, start: left as u32, count: 0 };
        self.split(left, lo, lo + mid, boxes, centres);
        self.split(left + 1, lo + mid, hi, boxes, centres);
    }

    /// Push onto `out` the index of every box overlapping `q` (in no particular order).
    pub fn query(&self, q: &Aabb, out: &mut Vec<u32>) {
        if self.order.is_empty() {
            return;
        }
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let Some(node) = self.nodes.get(n) else {
                continue;
            };
            if !node.bb.overlaps(q) {
                continue;
            }
            let s = node.start as usize;
            if node.count == 0 {
                stack.push(s);
                stack.push(s + 1);
            } else {
                for &i in self.order.get(s..s + node.count as usize).unwrap_or(&[]) {
                    if self.boxes.get(i as usize).is_some_and(|b| b.overlaps(q)) {
                        out.push(i);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_matches_brute_force() {
        // A deterministic scatter of small boxes.
        let mut s = 12345u64;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let boxes: Vec<Aabb> = (0..500)
            .map(|_| {
                let p = DVec3::new(r(), r(), r()) * 10.0;
                Aabb { min: p, max: p + DVec3::new(r(), r(), r()) }
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        for q in &boxes {
            let mut got = Vec::new();
            bvh.query(q, &mut got);
            got.sort_unstable();
            let want: Vec<u32> = (0..boxes.len() as u32).filter(|&i| boxes[i as usize].overlaps(q)).collect();
            assert_eq!(got, want);
        }
    }
}
