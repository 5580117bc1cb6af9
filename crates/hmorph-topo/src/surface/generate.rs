//! Deterministic test surfaces: all-quad, outward, closed, with exact coordinates wherever the
//! shape allows (grid shapes are built on integer lattices and scaled once).
//!
//! Genus 0: [`cube`], [`penta`], [`blocky`], [`sphere`], [`star_shaped`], [`twisted_prism`];
//! genus 1: [`torus`]; genus `k`: [`plate_with_holes`]; any genus: [`random_boxes`]. Every one
//! passes [`super::prepare_surface`] unchanged (no merge, no flip); `docs/surface.md` describes the
//! constructions. The seeded ones use their own SplitMix64 stream, so a seed names the same
//! surface on every platform whose `f64` transcendental functions agree.

use super::{Face, SurfaceMesh};
use glam::DVec3;
use rustc_hash::{FxHashMap, FxHashSet};
use std::f64::consts::{FRAC_PI_4, TAU};

/// A generator's parameters are out of its range (the message names the parameter).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{name} must be {expected}, not {value}")]
pub struct GenerateError {
    /// The parameter.
    pub name: &'static str,
    /// Its value, formatted.
    pub value: String,
    /// The accepted range, in words.
    pub expected: &'static str,
}

fn check<T: std::fmt::Display>(
    ok: bool,
    name: &'static str,
    value: T,
    expected: &'static str,
) -> Result<(), GenerateError> {
    if ok {
        Ok(())
    } else {
        Err(GenerateError { name, value: value.to_string(), expected })
    }
}

/// The largest `n` of [`sphere`] and [`star_shaped`] (`6 n^2` quads: 24 million), so that node
/// ids fit `u32` with room to spare and a typo cannot ask for terabytes.
pub const MAX_SPHERE_N: usize = 2000;

/// Collects lattice points into nodes in order of first use, so that equal lattice points are one
/// node and the numbering is deterministic.
struct Lattice {
    index: FxHashMap<[i64; 3], u32>,
    points: Vec<DVec3>,
    scale: f64,
}

impl Lattice {
    fn new(scale: f64) -> Self {
        Lattice { index: FxHashMap::default(), points: Vec::new(), scale }
    }

    fn node(&mut self, p: [i64; 3], divisor: f64) -> u32 {
        let next = self.points.len() as u32;
        let scale = self.scale;
        *self.index.entry(p).or_insert_with(|| {
            self.points.push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64) * scale / divisor);
            next
        })
    }

    /// The outward unit face of lattice cell `cell` on the side `positive` of axis `axis`.
    fn cell_face(&mut self, cell: [i64; 3], axis: usize, positive: bool, divisor: f64) -> Face {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        let corner = |du: i64, dv: i64| {
            let mut p = cell;
            // Saturating: absurd cell coordinates must not panic.
            p[axis] = p[axis].saturating_add(i64::from(positive));
            p[b] = p[b].saturating_add(du);
            p[c] = p[c].saturating_add(dv);
            p
        };
        // (0,0) (1,0) (1,1) (0,1) in (b, c) turns about +axis, since e_b x e_c = e_axis.
        let order = if positive { [(0, 0), (1, 0), (1, 1), (0, 1)] } else { [(0, 0), (0, 1), (1, 1), (1, 0)] };
        Face::Quad(order.map(|(u, v)| self.node(corner(u, v), divisor)))
    }
}

/// The cube `[0, size]^3`, each side meshed `n x n`: `6 n^2` quads and `6 n^2 + 2` nodes, shared
/// edge and corner nodes merged. Coordinates are `i * size / n` (exact when that is representable,
/// e.g. `size` and `n` powers of two). `n = 0` gives the empty surface.
pub fn cube(n: usize, size: f64) -> SurfaceMesh {
    let mut lat = Lattice::new(size);
    let faces = cube_faces(&mut lat, n as i64, n as f64);
    SurfaceMesh { points: lat.points, faces }
}

/// The outward quads of the lattice cube `[0, n]^3`, `n x n` per side, side by side in a fixed
/// order (axis, then negative side before positive, then the two in-plane cell indices); nodes
/// land in `lat` in order of first use.
fn cube_faces(lat: &mut Lattice, n: i64, divisor: f64) -> Vec<Face> {
    let mut faces = Vec::with_capacity((6 * n * n) as usize);
    for axis in 0..3 {
        for positive in [false, true] {
            for u in 0..n {
                for v in 0..n {
                    let mut cell = [0i64; 3];
                    cell[axis] = if positive { n - 1 } else { 0 };
                    cell[(axis + 1) % 3] = u;
                    cell[(axis + 2) % 3] = v;
                    faces.push(lat.cell_face(cell, axis, positive, divisor));
                }
            }
        }
    }
    faces
}

/// The boundary of a set of unit lattice cells (`cell` = `[i, i+1] x [j, j+1] x [k, k+1]`): one
/// outward quad for each cell side facing an empty cell, nodes merged, integer coordinates.
/// Duplicate cells are ignored. The surface is a 2-manifold when no two cells meet only at an edge
/// or a node across empty space (the caller's responsibility; [`super::prepare_surface`] checks it).
pub fn voxel_surface(cells: &[[i64; 3]]) -> SurfaceMesh {
    let mut sorted = cells.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let occupied: FxHashSet<[i64; 3]> = sorted.iter().copied().collect();
    let mut lat = Lattice::new(1.0);
    let mut faces = Vec::new();
    for &c in &sorted {
        for axis in 0..3 {
            for positive in [false, true] {
                let mut nb = c;
                nb[axis] = nb[axis].saturating_add(if positive { 1 } else { -1 });
                if !occupied.contains(&nb) {
                    faces.push(lat.cell_face(c, axis, positive, 1.0));
                }
            }
        }
    }
    SurfaceMesh { points: lat.points, faces }
}

fn boxes(bs: &[([i64; 3], [i64; 3])]) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for &(lo, hi) in bs {
        for i in lo[0]..hi[0] {
            for j in lo[1]..hi[1] {
                for k in lo[2]..hi[2] {
                    out.push([i, j, k]);
                }
            }
        }
    }
    out
}

/// The unit cells of [`blocky`]: a slab `12 x 11 x 3`, a step `6 x 11 x 3` on it, a second step
/// `3 x 11 x 3` on that (a stepped L in the x-z section), a boss `3 x 5 x 3` on the slab beside
/// the steps and a small boss `2 x 3 x 2` on the top step: 750 cells, sorted, no duplicates.
pub fn blocky_cells() -> Vec<[i64; 3]> {
    let mut c = boxes(&[
        ([0, 0, 0], [12, 11, 3]),
        ([0, 0, 3], [6, 11, 6]),
        ([0, 0, 6], [3, 11, 9]),
        ([8, 3, 3], [11, 8, 6]),
        ([1, 4, 9], [3, 7, 11]),
    ]);
    c.sort_unstable();
    c.dedup();
    c
}

/// The surface of [`blocky_cells`] on the unit grid: encloses exactly 750.
pub fn blocky() -> SurfaceMesh {
    voxel_surface(&blocky_cells())
}

/// [`penta_with`] with height 1 in 4 layers of 0.25.
///
/// The cap's quads are about 0.29-0.40 across, so layers of 0.25 make hexes of comparable sides.
pub fn penta() -> SurfaceMesh {
    penta_with(1.0, 4)
}

/// A prism on the regular pentagon of circumradius 1 centred on the z axis (a vertex on +x),
/// from `z = 0` to `z = height`.
///
/// Each cap is cut into 5 quads (centre, an edge midpoint, the vertex after it, the next edge
/// midpoint), each split 2 x 2: 20 quads and 31 nodes per cap, 20 of them on its boundary. The
/// sides have `layers` rows of 20 quads. With 4 layers: 120 quads, 122 nodes; the hex mesh that
/// sweeps a cap through the layers has 80 hexes and 155 nodes (the paper's Table 2, Penta).
/// `layers = 0` gives the empty surface.
pub fn penta_with(height: f64, layers: usize) -> SurfaceMesh {
    if layers == 0 {
        return SurfaceMesh::default();
    }
    let vert: Vec<DVec3> = (0..5)
        .map(|i| {
            let a = TAU * i as f64 / 5.0;
            DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let mid: Vec<DVec3> = (0..5).map(|i| (vert[i] + vert[(i + 1) % 5]) * 0.5).collect();
    // The 2D cap: nodes and quads (counterclockwise seen from +z) and the boundary ring.
    let mut cap: Vec<DVec3> = vec![DVec3::ZERO];
    let add = |p: DVec3, cap: &mut Vec<DVec3>| {
        cap.push(p);
        (cap.len() - 1) as u32
    };
    let v: Vec<u32> = vert.iter().map(|&p| add(p, &mut cap)).collect();
    let m: Vec<u32> = mid.iter().map(|&p| add(p, &mut cap)).collect();
    let cm: Vec<u32> = mid.iter().map(|&p| add(p * 0.5, &mut cap)).collect();
    // A[i]: midpoint of M[i-1] V[i]; B[i]: midpoint of V[i] M[i].
    let a: Vec<u32> = (0..5).map(|i| add((mid[(i + 4) % 5] + vert[i]) * 0.5, &mut cap)).collect();
    let b: Vec<u32> = (0..5).map(|i| add((vert[i] + mid[i]) * 0.5, &mut cap)).collect();
    let f: Vec<u32> = (0..5).map(|i| add((mid[(i + 4) % 5] + vert[i] + mid[i]) * 0.25, &mut cap)).collect();
    let mut cap_quads: Vec<[u32; 4]> = Vec::with_capacity(20);
    let mut ring: Vec<u32> = Vec::with_capacity(20);
    for i in 0..5 {
        let p = (i + 4) % 5;
        // g[s][t]: s from C toward M[i-1], t from C toward M[i].
        let g = [[0, cm[i], m[i]], [cm[p], f[i], b[i]], [m[p], a[i], v[i]]];
        for s in 0..2 {
            for t in 0..2 {
                cap_quads.push([g[s][t], g[s + 1][t], g[s + 1][t + 1], g[s][t + 1]]);
            }
        }
        ring.extend([m[p], a[i], v[i], b[i]]);
    }
    let nc = cap.len() as u32;
    let mut points: Vec<DVec3> = Vec::with_capacity(2 * cap.len() + 20 * (layers - 1));
    points.extend(cap.iter().copied());
    points.extend(cap.iter().map(|p| DVec3::new(p.x, p.y, height)));
    let z = |k: usize| height * k as f64 / layers as f64;
    let mut ring_at: Vec<Vec<u32>> = vec![ring.clone()];
    for k in 1..layers {
        let first = points.len() as u32;
        points.extend(ring.iter().map(|&r| {
            let p = cap[r as usize];
            DVec3::new(p.x, p.y, z(k))
        }));
        ring_at.push((first..first + 20).collect());
    }
    ring_at.push(ring.iter().map(|&r| r + nc).collect());
    let mut faces: Vec<Face> = Vec::with_capacity(40 + 20 * layers);
    faces.extend(cap_quads.iter().map(|&[p, q, r, s]| Face::Quad([p, s, r, q])));
    faces.extend(cap_quads.iter().map(|q| Face::Quad(q.map(|n| n + nc))));
    for k in 0..layers {
        for j in 0..20 {
            let jn = (j + 1) % 20;
            faces.push(Face::Quad([ring_at[k][j], ring_at[k][jn], ring_at[k + 1][jn], ring_at[k + 1][j]]));
        }
    }
    SurfaceMesh { points, faces }
}

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, well-mixed, seedable stream, ours so that a seed
/// means the same surface whatever crate versions are around.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[0, n)` (`0` for `n = 0`), by the widening multiply (bias below 2^-64 n).
    fn below(&mut self, n: u64) -> u64 {
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }
}

/// `tan(pi/4 (2 i / n - 1))`, the equiangular cube coordinate of lattice index `i` in `[0, n]`:
/// exactly `-1`, `0`, `1` at the ends and the middle, and odd-symmetric (`t(n - i) = -t(i)`
/// bit for bit), so the cube-sphere keeps the cube's mirror symmetries exactly.
fn equiangular(i: i64, n: i64) -> f64 {
    if 2 * i > n {
        -equiangular(n - i, n)
    } else if i == 0 {
        -1.0
    } else if 2 * i == n {
        0.0
    } else {
        (FRAC_PI_4 * (2 * i - n) as f64 / n as f64).tan()
    }
}

/// The cube-sphere: the quads of [`cube`]`(n, ..)` (same faces, same node order) with the
/// lattice node `(i, j, k)` of `[0, n]^3` moved to the unit vector along
/// `(t(i), t(j), t(k))`, `t` = [`equiangular`]. Returns the node directions and the quads.
fn cube_sphere(n: usize) -> Result<(Vec<DVec3>, Vec<Face>), GenerateError> {
    check((1..=MAX_SPHERE_N).contains(&n), "n", n, "between 1 and 2000")?;
    let n = n as i64;
    let mut lat = Lattice::new(1.0);
    let faces = cube_faces(&mut lat, n, 1.0);
    let t = |x: f64| equiangular(x as i64, n);
    let dirs = lat.points.iter().map(|p| DVec3::new(t(p.x), t(p.y), t(p.z)).normalize()).collect();
    Ok((dirs, faces))
}

/// The equiangular cube-sphere of radius 1 centred at the origin: each side of the cube split
/// `n x n` (lattice lines at equal angles, `tan(pi/4 (2 i / n - 1))`) and projected radially onto
/// the unit sphere. `6 n^2` quads, `6 n^2 + 2` nodes, every node on the sphere (to rounding), genus
/// 0. Its volume is below `4 pi / 3` and converges to it like `n^-2`. `n = 130` gives 101,400 quads
/// (the "large model"). Refuses `n` outside `1..=MAX_SPHERE_N`.
pub fn sphere(n: usize) -> Result<SurfaceMesh, GenerateError> {
    let (points, faces) = cube_sphere(n)?;
    Ok(SurfaceMesh { points, faces })
}

/// The number of waves summed by [`star_radius`].
const STAR_WAVES: usize = 8;

/// The seeded radius function of [`star_shaped`], drawn once: waves
/// `a_k sin(w_k |d| . u_k + phi_k)` with `u_k` uniform on the sphere, `w_k` in `[1, 3)`,
/// `phi_k` in `[0, 2 pi)`, `a_k` in `[0.5, 1)`.
struct StarWaves {
    waves: [(DVec3, f64, f64, f64); STAR_WAVES],
    total: f64,
}

impl StarWaves {
    fn new(seed: u64) -> Self {
        let mut rng = SplitMix64(seed);
        let mut waves = [(DVec3::Z, 1.0, 0.0, 1.0); STAR_WAVES];
        for w in &mut waves {
            let z = 2.0 * rng.unit() - 1.0;
            let phi = TAU * rng.unit();
            let s = (1.0 - z * z).max(0.0).sqrt();
            let axis = DVec3::new(s * phi.cos(), s * phi.sin(), z);
            *w = (axis, 1.0 + 2.0 * rng.unit(), TAU * rng.unit(), 0.5 + 0.5 * rng.unit());
        }
        let total = waves.iter().map(|w| w.3).sum();
        StarWaves { waves, total }
    }

    fn radius(&self, d: DVec3) -> f64 {
        let f: f64 = self.waves.iter().map(|&(axis, freq, phase, amp)| amp * (freq * axis.dot(d) + phase).sin()).sum();
        // |f| <= total, so the radius stays in [0.7, 1.3].
        1.0 + 0.3 * f / self.total
    }
}

/// The radius of [`star_shaped`]`(seed, ..)` in the unit direction `d`: `1 + 0.3 f(d)` with `f`
/// a seeded weighted mean of 8 plane waves `sin(w u . d + phi)` (`w` in `[1, 3)`), so it is
/// smooth, lies in `[0.7, 1.3]`, and varies on the scale of a radian.
pub fn star_radius(seed: u64, d: DVec3) -> f64 {
    StarWaves::new(seed).radius(d)
}

/// A random star-shaped closed surface: the [`sphere`]`(n)` cube-sphere with the node in
/// direction `d` moved to radius [`star_radius`]`(seed, d)`. Same quads, counts and node order as
/// `sphere(n)`; genus 0. Always a valid embedded surface: every triangle of either diagonal of a
/// cube-sphere quad has positive `det(a, b, c)` seen from the origin, and scaling its nodes
/// radially by positive factors keeps that sign, so the surface stays a radial graph.
/// Refuses `n` outside `1..=MAX_SPHERE_N`.
pub fn star_shaped(seed: u64, n: usize) -> Result<SurfaceMesh, GenerateError> {
    let (dirs, faces) = cube_sphere(n)?;
    let waves = StarWaves::new(seed);
    let points = dirs.iter().map(|&d| d * waves.radius(d)).collect();
    Ok(SurfaceMesh { points, faces })
}

/// The largest `nu`, `nv` of [`torus`].
pub const MAX_TORUS_N: usize = 4096;

/// The torus of revolution about the z axis, tube centre circle of radius `r_major` in the
/// `z = 0` plane, tube radius `r_minor`: node `(i, j)` (id `i nv + j`) at angles `u = 2 pi i / nu`
/// around the axis and `v = 2 pi j / nv` around the tube, `((R + r cos v) cos u, (R + r cos v)
/// sin u, r sin v)`. `nu nv` quads and nodes, genus 1. Every quad is a planar isosceles
/// trapezoid, so the polyhedron's volume is exactly `nu sin(2 pi / nu) R (nv / 2) r^2
/// sin(2 pi / nv)` (a meridian `nv`-gon of centroid radius `R` swept through `nu` wedges), which
/// tends to `2 pi^2 R r^2`. Refuses `nu`, `nv` outside `3..=MAX_TORUS_N` and radii other than
/// `0 < r_minor < r_major` (finite).
pub fn torus(nu: usize, nv: usize, r_major: f64, r_minor: f64) -> Result<SurfaceMesh, GenerateError> {
    check((3..=MAX_TORUS_N).contains(&nu), "nu", nu, "between 3 and 4096")?;
    check((3..=MAX_TORUS_N).contains(&nv), "nv", nv, "between 3 and 4096")?;
    check(r_minor.is_finite() && r_minor > 0.0, "r_minor", r_minor, "a positive finite length")?;
    check(r_major.is_finite() && r_major > r_minor, "r_major", r_major, "finite and greater than the tube radius")?;
    let mut points = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = TAU * i as f64 / nu as f64;
        for j in 0..nv {
            let v = TAU * j as f64 / nv as f64;
            let rho = r_major + r_minor * v.cos();
            points.push(DVec3::new(rho * u.cos(), rho * u.sin(), r_minor * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + j % nv) as u32;
    let mut faces = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            // d/du x d/dv points away from the tube's centre circle, so (u, then v) is
            // counterclockwise seen from outside.
            faces.push(Face::Quad([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]));
        }
    }
    Ok(SurfaceMesh { points, faces })
}

/// Parameters of [`plate_with_holes`]. The plate is `[0, holes] x [0, 1] x [0, thickness]`: a row
/// of unit square cells, each with a through-hole at its centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate {
    /// Number of holes (and cells), `1..=1000`; the genus.
    pub holes: usize,
    /// Quads along each side of a cell, `1..=64`; each hole is a regular `4 per_side`-gon.
    pub per_side: usize,
    /// Rings of quads between a hole and its cell's square, `1..=64`.
    pub radial: usize,
    /// Quads through the thickness, `1..=256`.
    pub layers: usize,
    /// Circumradius of each hole's polygon, in `(0, 0.4]` (so a ring stays at least 0.1 wide).
    pub radius: f64,
    /// Plate thickness, in `(0, 100]`.
    pub thickness: f64,
}

impl Default for Plate {
    /// Three holes of radius 0.25 in a plate 0.5 thick; 4 quads per cell side (16-gon holes),
    /// 2 rings, 2 layers: 352 quads, smallest quad beta 0.52.
    fn default() -> Self {
        Plate { holes: 3, per_side: 4, radial: 2, layers: 2, radius: 0.25, thickness: 0.5 }
    }
}

/// Node keys of [`plate_with_holes`]: points on the cells' squares (shared by neighbouring cells,
/// the caps and the outer walls) by their lattice position in units of `1 / per_side` and their
/// layer; the others by cell, ring (0 = the hole), angular index and layer.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum PlateKey {
    Grid(i64, i64, usize),
    Ring(usize, usize, usize, usize),
}

/// A thick plate with `holes` cylindrical (polygonal) through-holes in a row, all quads, genus
/// `holes`.
///
/// Each unit cell `[c, c + 1] x [0, 1]` carries an O-grid on both caps: node `(l, a)`, ring `l`
/// in `0..=radial`, angular index `a` in `0..4 per_side`, is the blend `(1 - l / radial) C + (l /
/// radial) S` of the hole point `C` at angle `pi/4 + 2 pi a / (4 per_side)` on the circle of
/// `radius` about the cell centre and the point `S` of the cell's square boundary (corners at
/// `a = 0, per_side, ...`, uniform along each side), so ring `radial` is the square and
/// neighbouring cells share their common side's nodes. The hole walls and the plate's outer
/// walls have `layers` rows of quads. Quads: `holes (8 per_side radial + 4 per_side layers) +
/// 2 (holes + 1) per_side layers`. Every face is planar, so the volume is exactly
/// `thickness holes (1 - (N / 2) radius^2 sin(2 pi / N))`, `N = 4 per_side`. Refuses parameters
/// outside the ranges documented on [`Plate`].
pub fn plate_with_holes(p: &Plate) -> Result<SurfaceMesh, GenerateError> {
    check((1..=1000).contains(&p.holes), "holes", p.holes, "between 1 and 1000")?;
    check((1..=64).contains(&p.per_side), "per_side", p.per_side, "between 1 and 64")?;
    check((1..=64).contains(&p.radial), "radial", p.radial, "between 1 and 64")?;
    check((1..=256).contains(&p.layers), "layers", p.layers, "between 1 and 256")?;
    check(p.radius > 0.0 && p.radius <= 0.4, "radius", p.radius, "in (0, 0.4]")?;
    check(p.thickness > 0.0 && p.thickness <= 100.0, "thickness", p.thickness, "in (0, 100]")?;
    let (ns, nr, nz) = (p.per_side, p.radial, p.layers);
    let ring_len = 4 * ns;
    let nsi = ns as i64;
    let z = |iz: usize| p.thickness * iz as f64 / nz as f64;
    // The square boundary point of cell c at angular index a, in lattice units of 1 / per_side.
    let square = |c: usize, a: usize| -> (i64, i64) {
        let c = c as i64;
        let corners = [(nsi * (c + 1), nsi), (nsi * c, nsi), (nsi * c, 0), (nsi * (c + 1), 0)];
        let a = a % ring_len;
        let (q, s) = (a / ns, (a % ns) as i64);
        let (g0, g1) = (corners[q % 4], corners[(q + 1) % 4]);
        (g0.0 + (g1.0 - g0.0) / nsi * s, g0.1 + (g1.1 - g0.1) / nsi * s)
    };
    let grid_point = |gx: i64, gy: i64, iz: usize| DVec3::new(gx as f64 / ns as f64, gy as f64 / ns as f64, z(iz));
    let ring_point = |c: usize, l: usize, a: usize, iz: usize| {
        let theta = FRAC_PI_4 + TAU * (a % ring_len) as f64 / ring_len as f64;
        let centre = DVec3::new(c as f64 + 0.5, 0.5, 0.0);
        let hole = centre + p.radius * DVec3::new(theta.cos(), theta.sin(), 0.0);
        let (gx, gy) = square(c, a);
        let sq = grid_point(gx, gy, 0);
        let w = l as f64 / nr as f64;
        let xy = hole + (sq - hole) * w;
        DVec3::new(xy.x, xy.y, z(iz))
    };
    let mut index: FxHashMap<PlateKey, u32> = FxHashMap::default();
    let mut points: Vec<DVec3> = Vec::new();
    let mut node = |key: PlateKey| -> u32 {
        let next = points.len() as u32;
        *index.entry(key).or_insert_with(|| {
            points.push(match key {
                PlateKey::Grid(gx, gy, iz) => grid_point(gx, gy, iz),
                PlateKey::Ring(c, l, a, iz) => ring_point(c, l, a, iz),
            });
            next
        })
    };
    let cap_key = |c: usize, l: usize, a: usize, iz: usize| {
        if l == nr {
            let (gx, gy) = square(c, a);
            PlateKey::Grid(gx, gy, iz)
        } else {
            PlateKey::Ring(c, l, a % ring_len, iz)
        }
    };
    let mut faces = Vec::new();
    for c in 0..p.holes {
        for l in 0..nr {
            for a in 0..ring_len {
                // Top: outward along the ring index then counterclockwise: r x phi = +z.
                let q = [(l, a), (l + 1, a), (l + 1, a + 1), (l, a + 1)];
                faces.push(Face::Quad(q.map(|(l, a)| node(cap_key(c, l, a, nz)))));
                let q = [(l, a), (l, a + 1), (l + 1, a + 1), (l + 1, a)];
                faces.push(Face::Quad(q.map(|(l, a)| node(cap_key(c, l, a, 0)))));
            }
        }
        for a in 0..ring_len {
            for iz in 0..nz {
                // Up then counterclockwise: z x phi points at the hole's axis, out of the solid.
                let q = [(a, iz), (a, iz + 1), (a + 1, iz + 1), (a + 1, iz)];
                faces.push(Face::Quad(q.map(|(a, iz)| node(cap_key(c, 0, a, iz)))));
            }
        }
    }
    // The outer boundary, counterclockwise seen from +z, in lattice units.
    let (w, h) = (nsi * p.holes as i64, nsi);
    let mut ring: Vec<(i64, i64)> = Vec::new();
    ring.extend((0..w).map(|x| (x, 0)));
    ring.extend((0..h).map(|y| (w, y)));
    ring.extend((0..w).map(|x| (w - x, h)));
    ring.extend((0..h).map(|y| (0, h - y)));
    for k in 0..ring.len() {
        let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
        for iz in 0..nz {
            // Along the boundary then up: t x z is the outward normal.
            faces.push(Face::Quad([
                node(PlateKey::Grid(a.0, a.1, iz)),
                node(PlateKey::Grid(b.0, b.1, iz)),
                node(PlateKey::Grid(b.0, b.1, iz + 1)),
                node(PlateKey::Grid(a.0, a.1, iz + 1)),
            ]));
        }
    }
    Ok(SurfaceMesh { points, faces })
}

/// A Schönhardt-like twisted hexagonal prism that cannot be split into tetrahedra without an
/// interior (Steiner) point.
///
/// Bottom hexagon `a_i = (cos 60 i deg, sin 60 i deg, 0)` (nodes 0-5), top hexagon `c_i` the same
/// turned by `twist_degrees` counterclockwise and lifted to `z = 1` (nodes 6-11). Caps: two
/// trapezoids each (`a0 a3 a2 a1`, `a3 a0 a5 a4`; `c0 c1 c2 c3`, `c3 c4 c5 c0`). Sides: six quads
/// `[a_i, c_(i+1), c_i, a_(i-1)]`, each spanning two sides of the untwisted prism and folded along
/// its diagonal 0-2, `a_i c_i`. Their edges `a_i c_(i+1)` are the long diagonals of the twisted
/// side quadrilaterals `a_i a_(i+1) c_(i+1) c_i`, which the twist makes reflex: the triangles
/// `(a_i, a_(i+1), c_(i+1))` and `(a_i, c_(i+1), c_i)` bound Rambau's twisted prism over the
/// hexagon (the generalisation of Schönhardt's), which has no triangulation without new vertices.
/// The reflex edges are quad edges, not diagonals, so no diagonal rule can undo them: diagonal
/// 0-2 of each side quad is the short one and has the larger minimum angle.
///
/// 12 nodes, 10 quads, genus 0. Refuses a twist outside `(0, 60)` degrees.
pub fn twisted_prism(twist_degrees: f64) -> Result<SurfaceMesh, GenerateError> {
    check(twist_degrees > 0.0 && twist_degrees < 60.0, "twist", twist_degrees, "strictly between 0 and 60 degrees")?;
    let t = twist_degrees.to_radians();
    let step = TAU / 6.0;
    let mut points: Vec<DVec3> = (0..6)
        .map(|i| {
            let u = step * f64::from(i);
            DVec3::new(u.cos(), u.sin(), 0.0)
        })
        .collect();
    points.extend((0..6).map(|i| {
        let u = step * f64::from(i) + t;
        DVec3::new(u.cos(), u.sin(), 1.0)
    }));
    let a = |i: u32| i % 6;
    let c = |i: u32| 6 + i % 6;
    let mut faces = vec![
        Face::Quad([a(0), a(3), a(2), a(1)]),
        Face::Quad([a(3), a(0), a(5), a(4)]),
        Face::Quad([c(0), c(1), c(2), c(3)]),
        Face::Quad([c(3), c(4), c(5), c(0)]),
    ];
    faces.extend((0..6).map(|i| Face::Quad([a(i), c(i + 1), c(i), a(i + 5)])));
    Ok(SurfaceMesh { points, faces })
}

/// The largest box count of [`random_boxes`].
pub const MAX_BOXES: usize = 10_000;

/// The cells of [`random_boxes`]`(seed, count)`, sorted: box 0 has its low corner at the origin;
/// box `i > 0` contains a random cell of a random earlier box; each box's sides are random in
/// `1..=4`. The union is then made a solid whose boundary is a closed 2-manifold: enclosed empty
/// cells are filled, and wherever the 8 cells around a lattice node have their occupied cells, or
/// their empty ones, not face-connected among themselves (two cells meeting at an edge or a node
/// only), an empty one of them that touches an occupied one is filled (within the union's bounding
/// box), until nothing changes. Cells are only added, so this terminates; the union stays
/// face-connected. Refuses `count` outside `1..=MAX_BOXES`.
pub fn random_box_cells(seed: u64, count: usize) -> Result<Vec<[i64; 3]>, GenerateError> {
    check((1..=MAX_BOXES).contains(&count), "count", count, "between 1 and 10000")?;
    let mut rng = SplitMix64(seed);
    let mut boxes: Vec<([i64; 3], [i64; 3])> = Vec::with_capacity(count);
    for i in 0..count {
        let size = [0; 3].map(|_: i64| 1 + rng.below(4) as i64);
        let lo = if i == 0 {
            [0; 3]
        } else {
            let (blo, bhi) = boxes[rng.below(i as u64) as usize];
            let mut lo = [0i64; 3];
            for d in 0..3 {
                let anchor = blo[d] + rng.below((bhi[d] - blo[d]) as u64) as i64;
                lo[d] = anchor - rng.below(size[d] as u64) as i64;
            }
            lo
        };
        boxes.push((lo, [lo[0] + size[0], lo[1] + size[1], lo[2] + size[2]]));
    }
    let mut grid = VoxelGrid::of_boxes(&boxes);
    while grid.fill_cavities() | grid.repair_nodes() {}
    Ok(grid.cells())
}

/// A union of `count` random boxes on the unit grid, repaired to a closed 2-manifold (see
/// [`random_box_cells`]): all quads, integer coordinates, one component, encloses exactly as many
/// unit cells as it has; its genus is whatever the tunnels through it make it.
pub fn random_boxes(seed: u64, count: usize) -> Result<SurfaceMesh, GenerateError> {
    Ok(voxel_surface(&random_box_cells(seed, count)?))
}

/// Occupancy of the cells of a box `lo..hi` padded by one empty layer on every side.
struct VoxelGrid {
    lo: [i64; 3],
    dims: [usize; 3],
    filled: Vec<bool>,
}

impl VoxelGrid {
    fn of_boxes(boxes: &[([i64; 3], [i64; 3])]) -> Self {
        let mut lo = [i64::MAX; 3];
        let mut hi = [i64::MIN; 3];
        for (blo, bhi) in boxes {
            for d in 0..3 {
                lo[d] = lo[d].min(blo[d]);
                hi[d] = hi[d].max(bhi[d]);
            }
        }
        let lo = lo.map(|x| x - 1);
        let dims = [0, 1, 2].map(|d| (hi[d] + 1 - lo[d]) as usize);
        let mut g = VoxelGrid { lo, dims, filled: vec![false; dims[0] * dims[1] * dims[2]] };
        for (blo, bhi) in boxes {
            for i in blo[0]..bhi[0] {
                for j in blo[1]..bhi[1] {
                    for k in blo[2]..bhi[2] {
                        if let Some(at) = g.at([i, j, k]) {
                            g.filled[at] = true;
                        }
                    }
                }
            }
        }
        g
    }

    /// Flat index of a cell, `None` outside the padded box.
    fn at(&self, c: [i64; 3]) -> Option<usize> {
        let mut idx = 0usize;
        for d in (0..3).rev() {
            let x = usize::try_from(c[d] - self.lo[d]).ok()?;
            if x >= self.dims[d] {
                return None;
            }
            idx = idx * self.dims[d] + x;
        }
        Some(idx)
    }

    fn is_filled(&self, c: [i64; 3]) -> bool {
        self.at(c).is_some_and(|i| self.filled[i])
    }

    /// Inside the bounding box of the union (not in the padding layer).
    fn is_inner(&self, c: [i64; 3]) -> bool {
        (0..3).all(|d| c[d] > self.lo[d] && c[d] < self.lo[d] + self.dims[d] as i64 - 1)
    }

    fn cell(&self, idx: usize) -> [i64; 3] {
        // The first axis varies fastest (see `at`).
        let [nx, ny, _] = self.dims;
        let x = [idx % nx, idx / nx % ny, idx / (nx * ny)];
        [0, 1, 2].map(|d| self.lo[d] + x[d] as i64)
    }

    /// Fill every empty cell not face-connected to the padding layer; whether any was.
    fn fill_cavities(&mut self) -> bool {
        let mut outside = vec![false; self.filled.len()];
        let mut stack = vec![self.lo];
        if let Some(i) = self.at(self.lo) {
            outside[i] = true;
        }
        while let Some(c) = stack.pop() {
            for d in 0..3 {
                for s in [-1, 1] {
                    let mut nb = c;
                    nb[d] += s;
                    if let Some(i) = self.at(nb) {
                        if !outside[i] && !self.filled[i] {
                            outside[i] = true;
                            stack.push(nb);
                        }
                    }
                }
            }
        }
        let mut changed = false;
        for (f, o) in self.filled.iter_mut().zip(&outside) {
            if !*f && !*o {
                *f = true;
                changed = true;
            }
        }
        changed
    }

    /// One sweep over the lattice nodes, filling one cell at each node whose 8 cells are not
    /// well composed; whether any was filled.
    fn repair_nodes(&mut self) -> bool {
        let mut changed = false;
        // Node (x, y, z) is the common corner of cells (x - 1..=x, ...); nodes on the padding's
        // outer faces see only padding, which is empty.
        for z in 1..self.dims[2] as i64 {
            for y in 1..self.dims[1] as i64 {
                for x in 1..self.dims[0] as i64 {
                    let base = [self.lo[0] + x - 1, self.lo[1] + y - 1, self.lo[2] + z - 1];
                    let block: [[i64; 3]; 8] = std::array::from_fn(|b| {
                        [base[0] + (b & 1) as i64, base[1] + ((b >> 1) & 1) as i64, base[2] + ((b >> 2) & 1) as i64]
                    });
                    let mask = (0..8).fold(0u8, |m, b| m | (u8::from(self.is_filled(block[b])) << b));
                    if well_composed(mask) {
                        continue;
                    }
                    // An empty inner cell of the block beside an occupied one (one exists when
                    // the block is not well composed: see `well_composed`).
                    let pick = (0..8).find(|&b| {
                        mask & (1 << b) == 0
                            && self.is_inner(block[b])
                            && [1, 2, 4].iter().any(|&f| mask & (1 << (b ^ f)) != 0)
                    });
                    if let Some(i) = pick.and_then(|b| self.at(block[b])) {
                        self.filled[i] = true;
                        changed = true;
                    }
                }
            }
        }
        changed
    }

    fn cells(&self) -> Vec<[i64; 3]> {
        // Flat order is z-major; sort for the documented order.
        let mut out: Vec<[i64; 3]> = (0..self.filled.len()).filter(|&i| self.filled[i]).map(|i| self.cell(i)).collect();
        out.sort_unstable();
        out
    }
}

/// Whether the boundary of the occupied cells among the 8 cells around a lattice node (bit
/// `b` = cell `(b & 1, b >> 1 & 1, b >> 2 & 1)`) is a single disc there: the occupied cells are
/// face-connected among themselves and so are the empty ones (trivially so when either set is
/// empty). This excludes both cells meeting only at an edge and cells meeting only at the node.
fn well_composed(mask: u8) -> bool {
    let connected = |set: u8| -> bool {
        if set == 0 {
            return true;
        }
        let mut seen = set & set.wrapping_neg();
        loop {
            let mut grow = seen;
            for b in 0..8 {
                if seen & (1 << b) != 0 {
                    for f in [1, 2, 4] {
                        grow |= set & (1 << (b ^ f));
                    }
                }
            }
            if grow == seen {
                return seen == set;
            }
            seen = grow;
        }
    };
    connected(mask) && connected(!mask)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::orient3d;
    use crate::surface::{prepare_surface, CheckOptions, SurfaceReport};
    use std::f64::consts::PI;

    /// Runs the checks and asserts the generator's promises: accepted unchanged (no merge, no
    /// unused node, no flip), all quads, one component.
    fn accepted(mesh: &SurfaceMesh) -> SurfaceReport {
        let prepared = match prepare_surface(mesh.clone(), &CheckOptions::default()) {
            Ok(p) => p,
            Err(e) => panic!("refused: {e}"),
        };
        let r = prepared.report;
        assert_eq!(&prepared.mesh, mesh, "the checks changed the surface");
        assert!(!r.flipped, "generated inward");
        assert_eq!(r.merged_nodes, 0);
        assert_eq!(r.unused_nodes_removed, 0);
        assert_eq!(r.triangles, 0);
        assert_eq!(r.quads, mesh.faces.len());
        assert_eq!(r.components, 1);
        r
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn cube_counts() {
        let c = cube(3, 1.0);
        assert_eq!(c.faces.len(), 54);
        assert_eq!(c.points.len(), 6 * 9 + 2);
    }

    #[test]
    fn blocky_has_750_cells() {
        assert_eq!(blocky_cells().len(), 750);
    }

    #[test]
    fn penta_counts() {
        let p = penta();
        assert_eq!(p.faces.len(), 120);
        assert_eq!(p.points.len(), 122);
    }

    #[test]
    fn cube_and_fixtures_pass_the_checks() {
        for m in [cube(4, 1.0), cube(3, 2.0), penta(), blocky()] {
            assert_eq!(accepted(&m).genus, 0);
        }
        assert_eq!(accepted(&cube(4, 1.0)).enclosed_volume, 1.0);
    }

    #[test]
    fn sphere_counts_genus_and_converging_volume() {
        let ball = 4.0 * PI / 3.0;
        let mut errors = Vec::new();
        for n in [1, 2, 3, 8, 16] {
            let s = sphere(n).unwrap();
            assert_eq!(s.faces.len(), 6 * n * n);
            assert_eq!(s.points.len(), 6 * n * n + 2);
            assert!(s.points.iter().all(|p| (p.length() - 1.0).abs() < 1e-15));
            let r = accepted(&s);
            assert_eq!((r.genus, r.euler_characteristic), (0, 2));
            // Inscribed: every triangle lies in the ball.
            assert!(r.enclosed_volume < ball, "n = {n}: {}", r.enclosed_volume);
            errors.push(rel(r.enclosed_volume, ball));
        }
        // n = 1 is the inscribed cube, volume (2 / sqrt 3)^3.
        assert!(rel(ball * (1.0 - errors[0]), (2.0 / 3f64.sqrt()).powi(3)) < 1e-12);
        assert!(errors[4] < 0.005, "{errors:?}");
        // Second order: doubling n quarters the error.
        let ratio = errors[3] / errors[4];
        assert!((3.7..4.3).contains(&ratio), "{errors:?}");
    }

    #[test]
    fn sphere_nodes_are_mirror_symmetric_bit_for_bit() {
        let s = sphere(7).unwrap();
        let key = |p: DVec3| [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits());
        let mut fwd: Vec<_> = s.points.iter().map(|&p| key(p)).collect();
        fwd.sort_unstable();
        for m in [DVec3::new(-1.0, 1.0, 1.0), DVec3::new(1.0, -1.0, 1.0), DVec3::NEG_ONE] {
            let mut mirrored: Vec<_> = s.points.iter().map(|&p| key(p * m)).collect();
            mirrored.sort_unstable();
            assert_eq!(fwd, mirrored);
        }
    }

    #[test]
    fn star_shaped_radii_and_volume_match_the_radius_function() {
        for seed in [0, 1, 7, 12345] {
            let n = 24;
            let s = star_shaped(seed, n).unwrap();
            assert_eq!(s.faces, sphere(n).unwrap().faces);
            let waves = StarWaves::new(seed);
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for p in &s.points {
                let r = p.length();
                assert!((r - waves.radius(*p / r)).abs() < 1e-12);
                assert!((0.7..=1.3).contains(&r));
                lo = lo.min(r);
                hi = hi.max(r);
            }
            // The perturbation is real: radii spread over a good part of [0.7, 1.3].
            assert!(hi - lo > 0.2, "seed {seed}: radii {lo}..{hi}");
            let r = accepted(&s);
            assert_eq!(r.genus, 0);
            // Independently: the smooth body's volume, the integral of r^3 / 3 over the sphere
            // by the midpoint rule in latitude and longitude.
            let (nt, np) = (300, 600);
            let mut smooth = 0.0;
            for i in 0..nt {
                let th = PI * (i as f64 + 0.5) / nt as f64;
                for j in 0..np {
                    let ph = TAU * (j as f64 + 0.5) / np as f64;
                    let d = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                    smooth += waves.radius(d).powi(3) / 3.0 * th.sin();
                }
            }
            smooth *= (PI / nt as f64) * (TAU / np as f64);
            assert!(rel(r.enclosed_volume, smooth) < 0.005, "seed {seed}: {} vs {smooth}", r.enclosed_volume);
            assert!(rel(smooth, 4.0 * PI / 3.0) > 0.01, "seed {seed}: too close to the sphere");
        }
        assert_ne!(star_shaped(1, 4).unwrap(), star_shaped(2, 4).unwrap());
        assert_eq!(star_shaped(3, 4).unwrap(), star_shaped(3, 4).unwrap());
    }

    #[test]
    fn torus_counts_genus_and_exact_volume() {
        for (nu, nv, big, small) in [(3, 3, 1.0, 0.5), (32, 16, 1.0, 0.35), (64, 24, 2.0, 0.5), (5, 7, 1.0, 0.99)] {
            let t = torus(nu, nv, big, small).unwrap();
            assert_eq!(t.faces.len(), nu * nv);
            assert_eq!(t.points.len(), nu * nv);
            let r = accepted(&t);
            assert_eq!((r.genus, r.euler_characteristic), (1, 0));
            let exact =
                nu as f64 * (TAU / nu as f64).sin() * big * (nv as f64 / 2.0) * small * small * (TAU / nv as f64).sin();
            assert!(rel(r.enclosed_volume, exact) < 1e-12, "{nu} x {nv}: {} vs {exact}", r.enclosed_volume);
        }
        let fine = accepted(&torus(128, 64, 1.0, 0.25).unwrap()).enclosed_volume;
        assert!(rel(fine, 2.0 * PI * PI * 0.0625) < 0.003);
    }

    #[test]
    fn plate_counts_genus_exact_volume_and_shape() {
        let d = Plate::default();
        // With the smallest quad beta each must reach: the default is well shaped; the last has
        // small holes in a thick plate (tall, thin wall quads), valid but not pretty.
        let cases = [
            (d, 0.5),
            (Plate { holes: 1, ..d }, 0.5),
            (Plate { holes: 5, per_side: 2, radial: 1, layers: 1, ..d }, 0.45),
            (Plate { holes: 2, per_side: 1, radial: 1, layers: 3, radius: 0.4, ..d }, 0.25),
            (Plate { holes: 4, per_side: 6, radial: 3, layers: 4, radius: 0.1, thickness: 2.0 }, 0.05),
        ];
        for (p, beta) in cases {
            let m = plate_with_holes(&p).unwrap();
            let (k, ns, nr, nz) = (p.holes, p.per_side, p.radial, p.layers);
            assert_eq!(m.faces.len(), k * (8 * ns * nr + 4 * ns * nz) + 2 * (k + 1) * ns * nz);
            let r = accepted(&m);
            assert_eq!(r.genus, k as i64, "{p:?}");
            let big_n = 4.0 * ns as f64;
            let hole = big_n / 2.0 * p.radius * p.radius * (TAU / big_n).sin();
            let exact = p.thickness * k as f64 * (1.0 - hole);
            assert!(rel(r.enclosed_volume, exact) < 1e-12, "{p:?}: {} vs {exact}", r.enclosed_volume);
            assert!(r.quad_beta_min.unwrap() > beta, "{p:?}: {:?}", r.quad_beta_min);
        }
        assert_eq!(plate_with_holes(&d).unwrap().faces.len(), 352);
    }

    fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let at = |p: DVec3, q: DVec3, r: DVec3| (q - p).angle_between(r - p);
        at(a, b, c).min(at(b, c, a)).min(at(c, a, b))
    }

    #[test]
    fn twisted_prism_is_schonhardt_like() {
        for twist in [1.0, 10.0, 30.0, 45.0, 59.0] {
            let m = twisted_prism(twist).unwrap();
            assert_eq!((m.points.len(), m.faces.len()), (12, 10));
            let r = accepted(&m);
            assert_eq!(r.genus, 0);
            let p = |i: usize| m.points[i];
            let (a, c) = (|i: usize| p(i % 6), |i: usize| p(6 + i % 6));
            // Prismatoid formula, independent of the divergence theorem: V = h/6 (B + 4 M + T)
            // with M the mid-height section through the midpoints of the side edges a_i c_i and
            // a_i c_(i+1) in order.
            let shoelace = |poly: &[DVec3]| {
                (0..poly.len()).map(|i| poly[i].truncate().perp_dot(poly[(i + 1) % poly.len()].truncate())).sum::<f64>()
                    / 2.0
            };
            let hexagon: Vec<DVec3> = (0..6).map(a).collect();
            let mid: Vec<DVec3> = (0..6).flat_map(|i| [(a(i) + c(i)) / 2.0, (a(i) + c(i + 1)) / 2.0]).collect();
            let area = shoelace(&hexagon);
            let exact = (area + 4.0 * shoelace(&mid) + area) / 6.0;
            assert!(rel(r.enclosed_volume, exact) < 1e-12, "{twist}: {} vs {exact}", r.enclosed_volume);
            let tris: Vec<[DVec3; 3]> = m
                .faces
                .iter()
                .flat_map(|f| {
                    let q = f.nodes();
                    [[q[0], q[1], q[2]], [q[0], q[2], q[3]]].map(|t| t.map(|i| p(i as usize)))
                })
                .collect();
            for i in 0..6 {
                // The side edge a_i c_(i+1) is reflex: c_i lies outside the plane of the
                // neighbouring side triangle (a_(i+1), c_(i+1), a_i).
                assert!(orient3d(a(i + 1), c(i + 1), a(i), c(i)) > 0.0, "{twist}: edge {i}");
                // The max-min-angle rule keeps diagonal 0-2 of every side quad.
                let q = m.faces[4 + i].nodes();
                let [q0, q1, q2, q3] = [q[0], q[1], q[2], q[3]].map(|n| p(n as usize));
                let d02 = min_angle(q0, q1, q2).min(min_angle(q0, q2, q3));
                let d13 = min_angle(q0, q1, q3).min(min_angle(q1, q2, q3));
                assert!(d02 > d13, "{twist}: side {i}");
            }
            // No node sees every face: the obvious Steiner-free tetrahedralization (a cone from
            // one node over all faces) does not exist.
            for v in 0..12 {
                let pv = p(v);
                assert!(
                    tris.iter().any(|t| !t.contains(&pv) && orient3d(t[0], t[1], t[2], pv) > 0.0),
                    "{twist}: node {v} sees everything"
                );
            }
        }
    }

    /// `V - E + F - C` of the closed union of unit cells (a cubical complex).
    fn solid_euler(cells: &[[i64; 3]]) -> i64 {
        let mut sets: [FxHashSet<[i64; 6]>; 4] = Default::default();
        for c in cells {
            for b in 0..8u32 {
                // Each face of the cell: which axes it spans (bits of `span`) and its low corner.
                for span in 0..8u32 {
                    if span & b != 0 {
                        continue;
                    }
                    let mut key = [0i64; 6];
                    for d in 0..3 {
                        key[d] = c[d] + i64::from((b >> d) & 1);
                        key[3 + d] = i64::from((span >> d) & 1);
                    }
                    sets[span.count_ones() as usize].insert(key);
                }
            }
        }
        sets[0].len() as i64 - sets[1].len() as i64 + sets[2].len() as i64 - sets[3].len() as i64
    }

    #[test]
    fn random_boxes_are_manifold_solids_of_the_right_genus_and_volume() {
        let mut max_genus = 0;
        for seed in 0..160u64 {
            let count = 1 + (seed % 12) as usize;
            let cells = random_box_cells(seed, count).unwrap();
            let m = random_boxes(seed, count).unwrap();
            let r = accepted(&m);
            assert_eq!(r.enclosed_volume, cells.len() as f64, "seed {seed}");
            // A solid bounded by a closed surface: chi(surface) = 2 chi(solid).
            assert_eq!(r.euler_characteristic, 2 * solid_euler(&cells), "seed {seed}");
            max_genus = max_genus.max(r.genus);
        }
        assert!(max_genus >= 1, "no seed made a handle");
        assert_eq!(random_boxes(5, 7).unwrap(), random_boxes(5, 7).unwrap());
        assert_ne!(random_boxes(5, 7).unwrap(), random_boxes(6, 7).unwrap());
        assert_eq!(random_box_cells(9, 1).unwrap().len() as i64, {
            let mut rng = SplitMix64(9);
            (0..3).map(|_| 1 + rng.below(4) as i64).product::<i64>()
        });
    }

    #[test]
    fn repair_fills_edge_and_node_contacts() {
        // Two cubes meeting at an edge, two meeting at a node: repaired, then manifold.
        for other in [[1, 1, 0], [1, 1, 1]] {
            let mut g = VoxelGrid::of_boxes(&[([0; 3], [1; 3]), (other, other.map(|x| x + 1))]);
            while g.fill_cavities() | g.repair_nodes() {}
            let cells = g.cells();
            assert!(cells.len() > 2);
            accepted(&voxel_surface(&cells));
        }
    }

    #[test]
    fn well_composed_blocks() {
        assert!(well_composed(0) && well_composed(0xFF) && well_composed(1) && well_composed(0b11));
        // Edge contact (cells 000 and 110), node contact (000 and 111), and their complements.
        for bad in [0b1001u8, 0b1000_0001] {
            assert!(!well_composed(bad) && !well_composed(!bad));
        }
        // An L of three cells and a full layer are fine.
        assert!(well_composed(0b1011) && well_composed(0x0F));
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let e = |r: Result<SurfaceMesh, GenerateError>| r.err().map(|e| e.to_string());
        assert_eq!(e(sphere(0)).as_deref(), Some("n must be between 1 and 2000, not 0"));
        assert!(e(sphere(MAX_SPHERE_N + 1)).is_some());
        assert!(e(star_shaped(1, 0)).is_some());
        assert!(e(torus(2, 8, 1.0, 0.5)).unwrap().starts_with("nu "));
        assert!(e(torus(8, 2, 1.0, 0.5)).unwrap().starts_with("nv "));
        assert!(e(torus(8, 8, 0.5, 0.5)).unwrap().starts_with("r_major "));
        assert!(e(torus(8, 8, 1.0, f64::NAN)).unwrap().starts_with("r_minor "));
        let d = Plate::default();
        for (p, name) in [
            (Plate { holes: 0, ..d }, "holes"),
            (Plate { per_side: 0, ..d }, "per_side"),
            (Plate { radial: 0, ..d }, "radial"),
            (Plate { layers: 0, ..d }, "layers"),
            (Plate { radius: 0.5, ..d }, "radius"),
            (Plate { radius: f64::NAN, ..d }, "radius"),
            (Plate { thickness: 0.0, ..d }, "thickness"),
        ] {
            assert!(e(plate_with_holes(&p)).unwrap().starts_with(name), "{name}");
        }
        for t in [0.0, 60.0, -5.0, f64::NAN, f64::INFINITY] {
            assert!(e(twisted_prism(t)).unwrap().starts_with("twist "));
        }
        assert!(e(random_boxes(0, 0)).unwrap().starts_with("count "));
        assert!(e(random_boxes(0, MAX_BOXES + 1)).is_some());
    }
}
