//! Property tests: Delaunay insertion gives Delaunay meshes; long random sequences of
//! transformations keep the mesh valid, its volume and its constrained faces; edge_suppress finds
//! the best ring triangulation.

mod common;

use common::*;
use hmorph_tetops::*;
use hmorph_topo::geom::{insphere, Diagonal};
use hmorph_topo::mesh::*;
use hmorph_topo::surface::Face;
use hmorph_topo::{validate, DVec3, Mesh};
use proptest::prelude::*;

/// A small deterministic generator for the sequences (proptest draws the seed).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Every tet's circumsphere holds no node strictly inside (brute force).
fn assert_delaunay(m: &Mesh) {
    let nodes: Vec<NodeId> = m.node_ids().collect();
    for t in m.tet_ids() {
        let p = m.tet_points(t);
        let v = m.tet(t).v;
        for &n in &nodes {
            if v.contains(&n) {
                continue;
            }
            assert!(insphere(p[0], p[1], p[2], p[3], m.pos(n)) <= 0.0, "node {n} inside the circumsphere of tet {t}");
        }
    }
}

fn delaunay_of(points: &[DVec3]) -> Mesh {
    let (mut m, _) = enclosing_box(points, 0.5);
    let mut c = Counters::default();
    insert_points(&mut m, points, &mut c);
    m
}

fn point() -> impl Strategy<Value = DVec3> {
    (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn random_points_give_a_delaunay_mesh(points in prop::collection::vec(point(), 4..60)) {
        let m = delaunay_of(&points);
        prop_assert_eq!(validate(&m), vec![]);
        assert_delaunay(&m);
    }

    #[test]
    fn grid_points_give_a_delaunay_mesh(cells in prop::collection::btree_set((0..4i32, 0..4i32, 0..4i32), 4..40)) {
        // Grid points are as cospherical as it gets: every cube's eight corners.
        let points: Vec<DVec3> = cells.iter().map(|&(x, y, z)| DVec3::new(x as f64, y as f64, z as f64)).collect();
        let m = delaunay_of(&points);
        prop_assert_eq!(validate(&m), vec![]);
        assert_delaunay(&m);
    }

    #[test]
    fn cospherical_points_give_a_delaunay_mesh(pick in prop::collection::btree_set(0usize..30, 5..30)) {
        // Integer points exactly on the sphere of radius 5: every subset is cospherical.
        let mut sphere = Vec::new();
        for (x, y, z) in [(3.0, 4.0, 0.0), (5.0, 0.0, 0.0), (4.0, 0.0, 3.0), (0.0, 3.0, 4.0), (0.0, 0.0, 5.0)] {
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let p = DVec3::new(sx * x, sy * y, sz * z);
                        if !sphere.contains(&p) {
                            sphere.push(p);
                        }
                    }
                }
            }
        }
        let points: Vec<DVec3> = pick.iter().filter_map(|&i| sphere.get(i).copied()).collect();
        prop_assume!(points.len() >= 4);
        let m = delaunay_of(&points);
        prop_assert_eq!(validate(&m), vec![]);
        assert_delaunay(&m);
    }

    #[test]
    fn the_star_shaped_carve_is_the_first_in_order_one(
        points in prop::collection::vec(point(), 20..60),
        seed in any::<u64>(),
        p in (0.2..0.8f64, 0.2..0.8f64, 0.2..0.8f64),
    ) {
        // A random region of a random mesh, a random point: the carve keeps the tets (in their
        // order) that dropping the first tet in order with an outside face not seeing `p`, again
        // and again, keeps, and refuses exactly where that drops a tet to keep.
        let m = delaunay_of(&points);
        let p = DVec3::new(p.0, p.1, p.2);
        let mut rng = Rng(seed);
        let region: Vec<TetId> = m.tet_ids().filter(|_| rng.below(3) > 0).collect();
        prop_assume!(!region.is_empty());
        let keep = [region[rng.below(region.len())]];
        let reference = |keep: &[TetId]| -> Result<Vec<TetId>, ()> {
            let mut r = region.clone();
            loop {
                let bad = r.iter().copied().find(|&t| {
                    (0..4u8).any(|f| {
                        let outside = m.tet(t).adj[f as usize].tet().is_none_or(|u| !r.contains(&u));
                        let tri = m.tet_face(t, f).map(|n| m.pos(n));
                        outside && hmorph_topo::geom::orient3d(tri[0], tri[1], tri[2], p) >= 0.0
                    })
                });
                match bad {
                    None => return Ok(r),
                    Some(t) if keep.contains(&t) => return Err(()),
                    Some(t) => r.retain(|&x| x != t),
                }
            }
        };
        for keep in [&keep[..], &[]] {
            let got = star_shaped_within(&m, region.clone(), keep, p).map_err(|t| {
                assert!(keep.contains(&t), "the refusal names a tet to keep");
            });
            prop_assert_eq!(got, reference(keep));
        }
    }

    #[test]
    fn edge_suppress_finds_the_best_triangulation(
        n in 3usize..=10,
        jitter in prop::collection::vec((-0.3..0.3f64, -0.3..0.3f64, -0.4..0.4f64), 10),
    ) {
        let ring: Vec<DVec3> = ngon(n)
            .iter()
            .zip(&jitter)
            .map(|(p, &(dr, dt, dz))| {
                let (r, t) = (1.0 + dr, p.y.atan2(p.x) + dt * std::f64::consts::TAU / (2.0 * n as f64));
                DVec3::new(r * t.cos(), r * t.sin(), dz)
            })
            .collect();
        let (m, a, b) = ring_shell(&ring, 1.0);
        let shell = m.shell(a, b).unwrap();
        prop_assume!(shell.closed && shell.len() == n);
        let (tris, worst) = best_ring_triangulation(&m, &shell);
        let brute = brute_force_best(&m, &shell, 0, n - 1);
        prop_assert_eq!(worst, brute);
        if worst > f64::NEG_INFINITY {
            prop_assert_eq!(tris.len(), n - 2);
            let plan = plan_edge_suppress(&m, a, b).unwrap();
            let mut m2 = m.clone();
            plan.apply(&mut m2).unwrap();
            prop_assert_eq!(validate(&m2), vec![]);
            let got = m2.tet_ids().map(|t| hmorph_topo::quality::tet_scaled_jacobian(&m2.tet_points(t))).fold(f64::INFINITY, f64::min);
            prop_assert!((got - worst).abs() < 1e-12, "applied worst {} vs planned {}", got, worst);
        }
    }
}

/// The best worst-quality over every triangulation of ring i..=j, by enumeration.
fn brute_force_best(m: &Mesh, s: &Shell, i: usize, j: usize) -> f64 {
    fn all(m: &Mesh, s: &Shell, i: usize, j: usize) -> Vec<f64> {
        if j < i + 2 {
            return vec![f64::INFINITY];
        }
        let mut out = Vec::new();
        for k in i + 1..j {
            let q = ring_triangle_quality(m, s, [i, k, j]);
            for l in all(m, s, i, k) {
                for r in all(m, s, k, j) {
                    out.push(q.min(l).min(r));
                }
            }
        }
        out
    }
    all(m, s, i, j).into_iter().fold(f64::NEG_INFINITY, f64::max)
}

/// One random transformation attempt; true if it was applied.
fn random_op(m: &mut Mesh, ops: &mut TetOps, rng: &mut Rng, max_tets: usize) -> bool {
    let tets: Vec<TetId> = m.tet_ids().collect();
    let t = tets[rng.below(tets.len())];
    let v = m.tet(t).v;
    let e = TET_EDGES[rng.below(6)];
    let (a, b) = (v[e[0]], v[e[1]]);
    let f = rng.below(4) as u8;
    let grow = m.tet_count() < max_tets;
    let r = match rng.below(12) {
        0 | 1 => ops.swap23(m, t, f).map(|_| ()),
        2 | 3 => ops.swap32(m, a, b).map(|_| ()),
        4 => ops.swap44(m, a, b, rng.below(2)).map(|_| ()),
        5 => ops.swap22(m, a, b).map(|_| ()),
        6 => ops.edge_suppress(m, a, b).map(|_| ()),
        7 => ops.edge_collapse(m, a, b).map(|_| ()),
        8 => {
            let target = m.pos(a) + DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * 0.3;
            ops.relocate(m, a, target).map(|_| ())
        }
        9 if grow => {
            let [x, y, z] = m.tet_face(t, f).map(|n| m.pos(n));
            let (u, w) = (rng.unit() * 0.8 + 0.1, rng.unit() * 0.8 + 0.1);
            let (u, w) = if u + w > 0.95 { (1.0 - u, 1.0 - w) } else { (u, w) };
            ops.face_split(m, t, f, x + (y - x) * u + (z - x) * w).map(|_| ())
        }
        10 if grow => ops.edge_split(m, a, b, 0.2 + 0.6 * rng.unit()).map(|_| ()),
        11 if grow => {
            let p = m.tet_points(t);
            let w = [rng.unit() + 0.1, rng.unit() + 0.1, rng.unit() + 0.1, rng.unit() + 0.1];
            let s: f64 = w.iter().sum();
            let c = (p[0] * w[0] + p[1] * w[1] + p[2] * w[2] + p[3] * w[3]) / s;
            if rng.below(2) == 0 {
                ops.tet_split(m, t, c).map(|_| ())
            } else {
                ops.insert(m, c, t).map(|_| ())
            }
        }
        _ => Err(Refusal::NotApplicable("no growth")),
    };
    r.is_ok()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2, ..ProptestConfig::default() })]

    #[test]
    fn ten_thousand_random_transformations_keep_the_mesh_valid(
        seed in any::<u64>(),
        points in prop::collection::vec(point(), 20..40),
    ) {
        let mut m = delaunay_of(&points);
        let volume = total_volume(&m);
        let mut rng = Rng(seed);
        // Constrain a few interior faces: no transformation may lose them.
        let mut constrained = Vec::new();
        for _ in 0..6 {
            let tets: Vec<TetId> = m.tet_ids().collect();
            let t = tets[rng.below(tets.len())];
            let f = rng.below(4) as u8;
            let tri = m.tet_face(t, f);
            if m.tet(t).adj[f as usize].tet().is_some() && m.constraint_of_triangle(tri).is_none() {
                constrained.push(m.add_constraint(ConstrainedFace { face: Face::Tri(tri), diagonal: Diagonal::D02, kind: ConstraintKind::Front }));
            }
        }
        let max_tets = 2 * m.tet_count();
        let mut ops = TetOps::default();
        let mut applied = 0;
        let mut attempts = 0;
        while applied < 10_000 && attempts < 200_000 {
            attempts += 1;
            if random_op(&mut m, &mut ops, &mut rng, max_tets) {
                applied += 1;
                let v = validate(&m);
                prop_assert!(v.is_empty(), "after {} transformations ({:?}): {:?}", applied, ops.counters, &v[..v.len().min(3)]);
                let vol = total_volume(&m);
                prop_assert!((vol - volume).abs() <= 1e-12 * volume, "volume {} -> {}", volume, vol);
            }
        }
        prop_assert!(applied >= 10_000, "only {} of {} attempts applied: {:?}", applied, attempts, ops.counters);
        for id in constrained {
            let (t, _) = m.constraint(id).triangles();
            prop_assert!(m.triangle_exists(t));
        }
        prop_assert_eq!(ops.counters.total(), applied as u64);
        // Every kind of transformation took part.
        let c = ops.counters;
        for (name, n) in [("swap23", c.swap23), ("swap32", c.swap32), ("edge_suppress", c.edge_suppress), ("edge_collapse", c.edge_collapse),
                          ("relocate", c.relocate), ("face_split", c.face_split), ("edge_split", c.edge_split), ("tet_split", c.tet_split), ("insert", c.insert)] {
            prop_assert!(n > 0, "{} never applied: {:?}", name, c);
        }
        eprintln!("{applied} applied in {attempts} attempts: {c:?}");
    }
}
