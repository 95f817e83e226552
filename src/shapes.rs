//! Analytic test surfaces: triangle meshes of surfaces whose normals and curvatures are known in
//! closed form, so every measured normal and curvature can be checked against [`exact_at`].
//!
//! Every mesh comes from a parametric `(s, t)` grid with `∂s × ∂t` pointing outward, each quad
//! `a b c d` (counter-clockwise in the parameter plane) split along the same diagonal `a c` into
//! `a b c` and `a c d`, so faces are counter-clockwise seen from outside (see `method.md`).
//! Curvatures are signed so that convex is positive: a unit sphere has `k1 = k2 = 1`.

use std::fmt;
use std::str::FromStr;

use glam::DVec3;
use rayon::prelude::*;

use crate::mesh::Mesh;

/// Torus centre-line radius.
pub const TORUS_R: f64 = 1.0;
/// Torus tube radius.
pub const TORUS_TUBE: f64 = 0.4;
/// Ellipsoid semi-axes along x, y and z.
pub const ELLIPSOID_AXES: DVec3 = DVec3::new(1.0, 0.8, 0.6);
/// Cylinder radius; the tube runs from z = -1 to z = 1.
pub const CYLINDER_RADIUS: f64 = 0.5;
/// The largest face count [`generate`] builds; it keeps every index and corner count in `u32`.
pub const MAX_FACES: usize = 1 << 28;
/// The largest jitter [`generate`] applies (the documented range is `[0, 0.5)`).
pub const MAX_JITTER: f64 = 0.49;
/// The largest noise [`generate`] applies, so that displaced coordinates stay finite.
pub const MAX_NOISE: f64 = 1e6;

/// The analytic surfaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    /// Unit sphere at the origin: a UV sphere with a vertex at each pole (closed).
    Sphere,
    /// Ellipsoid with semi-axes [`ELLIPSOID_AXES`], same topology as the sphere (closed).
    Ellipsoid,
    /// Torus around the z axis, radii [`TORUS_R`] and [`TORUS_TUBE`] (closed, genus 1).
    Torus,
    /// The open patch `z = (x² − y²)/2` over `[−1, 1]²`, normal toward +z.
    Saddle,
    /// Open tube of radius [`CYLINDER_RADIUS`] along z from −1 to 1, normal outward.
    Cylinder,
    /// The square `[−1, 1]²` at z = 0, normal +z.
    Plane,
    /// The open patch `z = f(x, y)` over `[−1, 1]²`, normal toward +z: [`SHOWCASE_BUMPS`] on an
    /// exactly flat plate, so that every class of the method appears (`assets/default.obj`).
    Showcase,
}

/// One bump (positive height) or dimple (negative) of [`Shape::Showcase`]:
/// `height · cos²(π r / (2 · radius))` for `r < radius` and exactly 0 outside, with `r` the
/// distance from `centre` in the xy plane. It is C¹ at the rim; the curvature jumps there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    pub centre: [f64; 2],
    pub radius: f64,
    pub height: f64,
}

/// The features of [`Shape::Showcase`]: two bumps and two dimples of different sizes, with discs
/// that neither overlap nor leave the patch, and slopes below 1.
pub const SHOWCASE_BUMPS: [Bump; 4] = [
    Bump {
        centre: [-0.45, 0.45],
        radius: 0.45,
        height: 0.28,
    },
    Bump {
        centre: [0.55, -0.5],
        radius: 0.35,
        height: 0.18,
    },
    Bump {
        centre: [0.5, 0.5],
        radius: 0.4,
        height: -0.25,
    },
    Bump {
        centre: [-0.5, -0.5],
        radius: 0.3,
        height: -0.15,
    },
];

impl Shape {
    pub const ALL: [Shape; 7] = [
        Shape::Sphere,
        Shape::Ellipsoid,
        Shape::Torus,
        Shape::Saddle,
        Shape::Cylinder,
        Shape::Plane,
        Shape::Showcase,
    ];

    /// The lower-case name, as accepted by [`FromStr`].
    pub fn name(self) -> &'static str {
        match self {
            Shape::Sphere => "sphere",
            Shape::Ellipsoid => "ellipsoid",
            Shape::Torus => "torus",
            Shape::Saddle => "saddle",
            Shape::Cylinder => "cylinder",
            Shape::Plane => "plane",
            Shape::Showcase => "showcase",
        }
    }

    /// How the grid closes up: `(periodic in s, what happens at the ends of t)`.
    fn topology(self) -> (bool, Ends) {
        match self {
            Shape::Sphere | Shape::Ellipsoid => (true, Ends::Poles),
            Shape::Torus => (true, Ends::Periodic),
            Shape::Cylinder => (true, Ends::Open),
            Shape::Saddle | Shape::Plane | Shape::Showcase => (false, Ends::Open),
        }
    }

    /// Cells along s per cell along t that make the cells roughly square on the surface.
    fn aspect(self) -> f64 {
        match self {
            // 2π around, π from pole to pole.
            Shape::Sphere | Shape::Ellipsoid => 2.0,
            Shape::Torus => TORUS_R / TORUS_TUBE,
            // Circumference against height 2.
            Shape::Cylinder => std::f64::consts::TAU * CYLINDER_RADIUS / 2.0,
            Shape::Saddle | Shape::Plane | Shape::Showcase => 1.0,
        }
    }

    /// Position and exact outward unit normal at parameters `s, t` in `[0, 1]`.
    fn eval(self, s: f64, t: f64) -> (DVec3, DVec3) {
        use std::f64::consts::{PI, TAU};
        match self {
            Shape::Sphere | Shape::Ellipsoid => {
                // t = 0 is the south pole, so that ∂s × ∂t points outward.
                let (sin_phi, cos_phi) = (TAU * s).sin_cos();
                let (sin_theta, cos_theta) = (PI * (1.0 - t)).sin_cos();
                let unit = DVec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta);
                if self == Shape::Sphere {
                    (unit, unit)
                } else {
                    let a = ELLIPSOID_AXES;
                    let p = unit * a;
                    (p, (p / (a * a)).normalize())
                }
            }
            Shape::Torus => {
                let (sin_u, cos_u) = (TAU * s).sin_cos();
                let (sin_v, cos_v) = (TAU * t).sin_cos();
                let rho = TORUS_R + TORUS_TUBE * cos_v;
                let n = DVec3::new(cos_v * cos_u, cos_v * sin_u, sin_v);
                (DVec3::new(rho * cos_u, rho * sin_u, TORUS_TUBE * sin_v), n)
            }
            Shape::Cylinder => {
                let (sin_u, cos_u) = (TAU * s).sin_cos();
                let n = DVec3::new(cos_u, sin_u, 0.0);
                let p = DVec3::new(
                    CYLINDER_RADIUS * cos_u,
                    CYLINDER_RADIUS * sin_u,
                    2.0 * t - 1.0,
                );
                (p, n)
            }
            Shape::Saddle => {
                let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
                let p = DVec3::new(x, y, 0.5 * (x * x - y * y));
                (p, DVec3::new(-x, y, 1.0).normalize())
            }
            Shape::Plane => (DVec3::new(2.0 * s - 1.0, 2.0 * t - 1.0, 0.0), DVec3::Z),
            Shape::Showcase => {
                let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
                let m = Monge::showcase(x, y);
                (DVec3::new(x, y, m.f), m.normal())
            }
        }
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of [`Shape::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown shape `{0}` (expected sphere, ellipsoid, torus, saddle, cylinder, plane or showcase)"
)]
pub struct UnknownShape(pub String);

impl FromStr for Shape {
    type Err = UnknownShape;

    /// Parses a name case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Shape::ALL
            .into_iter()
            .find(|shape| shape.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownShape(s.to_owned()))
    }
}

/// How [`generate`] builds a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenerateOptions {
    /// The face count to aim for; the mesh has about this many (clamped to `1..=MAX_FACES`,
    /// never fewer than the shape's smallest grid).
    pub faces: usize,
    /// Moves each free vertex's grid parameters by up to this many cells in each direction,
    /// then evaluates the surface exactly. Range `[0, 0.5)`, clamped to `[0, MAX_JITTER]`.
    /// Below 0.25 no triangle can fold over in the parameter plane (the worst-case signed
    /// area of a unit triangle is `1 − 4·jitter`); above, a few do (about 0.4 % at 0.4 and
    /// 2 % at 0.49), so tests of face normals should stay below 0.25.
    pub jitter: f64,
    /// Displaces each vertex along its exact normal by a normal deviate with standard deviation
    /// `noise` × the mean face side length, after jitter. Clamped to `[0, MAX_NOISE]`.
    pub noise: f64,
    /// Seed of the random jitter and noise; the same seed gives the same mesh.
    pub seed: u64,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            faces: 2000,
            jitter: 0.0,
            noise: 0.0,
            seed: 1,
        }
    }
}

/// What the grid does at the two ends of t.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ends {
    /// Each end collapses to one pole vertex, joined to the nearest ring by a triangle fan.
    Poles,
    /// The last row joins the first (torus).
    Periodic,
    /// The first and last rows are boundary.
    Open,
}

/// A grid of `nu × nv` cells over the parameter square; grid point `(i, j)` has parameters
/// `(i / nu, j / nv)` before jitter.
#[derive(Clone, Copy, Debug)]
struct Grid {
    nu: usize,
    nv: usize,
    s_periodic: bool,
    ends: Ends,
}

impl Grid {
    /// The grid whose face count is nearest to `target` among those whose row count is within
    /// 10 % of the one that makes cells square: nearness to the count comes first, so cells are
    /// up to about 30 % off square past 10k faces, and more on the coarsest grids.
    fn fit(shape: Shape, target: usize) -> Grid {
        let (s_periodic, ends) = shape.topology();
        let (min_nu, min_nv) = match (s_periodic, ends) {
            (_, Ends::Poles) => (3, 2),
            (_, Ends::Periodic) => (3, 3),
            (true, Ends::Open) => (3, 1),
            (false, Ends::Open) => (1, 1),
        };
        let aspect = shape.aspect();
        let t = target as f64;
        // Solve nu · faces_per_nu(nv) = target with nu = aspect · nv.
        let ideal = match ends {
            Ends::Poles => 0.5 * (1.0 + (1.0 + 2.0 * t / aspect).sqrt()),
            _ => (t / (2.0 * aspect)).sqrt(),
        };
        let lo = ((0.9 * ideal).floor() as usize).max(min_nv);
        let hi = ((1.1 * ideal).ceil() as usize).max(lo);
        let grid = |nv: usize| {
            let per_nu = Grid::faces_per_nu(ends, nv);
            let nu = ((t / per_nu as f64).round() as usize).max(min_nu);
            Grid {
                nu,
                nv,
                s_periodic,
                ends,
            }
        };
        (lo..=hi)
            .map(grid)
            .min_by(|a, b| {
                let err = |g: &Grid| g.face_count().abs_diff(target);
                err(a).cmp(&err(b)).then(
                    (a.nv as f64 - ideal)
                        .abs()
                        .total_cmp(&(b.nv as f64 - ideal).abs()),
                )
            })
            .unwrap_or_else(|| grid(lo))
    }

    fn faces_per_nu(ends: Ends, nv: usize) -> usize {
        match ends {
            // The two pole rows hold one triangle per cell.
            Ends::Poles => 2 * (nv - 1),
            _ => 2 * nv,
        }
    }

    fn face_count(&self) -> usize {
        self.nu * Grid::faces_per_nu(self.ends, self.nv)
    }

    /// Vertices per row.
    fn cols(&self) -> usize {
        if self.s_periodic {
            self.nu
        } else {
            self.nu + 1
        }
    }

    /// Rows of grid vertices (without the poles).
    fn rows(&self) -> usize {
        match self.ends {
            Ends::Poles => self.nv - 1,
            Ends::Periodic => self.nv,
            Ends::Open => self.nv + 1,
        }
    }

    fn vertex_count(&self) -> usize {
        let poles = if self.ends == Ends::Poles { 2 } else { 0 };
        self.cols() * self.rows() + poles
    }

    /// The vertex at grid point `(i, j)`, `i ≤ nu`, `j ≤ nv`; periodic points share vertices,
    /// so seams have no cracks.
    fn index(&self, i: usize, j: usize) -> u32 {
        let i = if self.s_periodic { i % self.nu } else { i };
        let cols = self.cols();
        let k = match self.ends {
            Ends::Poles if j == 0 => cols * self.rows(),
            Ends::Poles if j == self.nv => cols * self.rows() + 1,
            Ends::Poles => (j - 1) * cols + i,
            Ends::Periodic => (j % self.nv) * cols + i,
            Ends::Open => j * cols + i,
        };
        // MAX_FACES keeps every index below 2³².
        k as u32
    }

    /// The grid point of vertex `k` (the inverse of [`Grid::index`]; poles give `i = 0`).
    fn point(&self, k: usize) -> (usize, usize) {
        let cols = self.cols();
        let ring = cols * self.rows();
        match self.ends {
            Ends::Poles if k == ring => (0, 0),
            Ends::Poles if k == ring + 1 => (0, self.nv),
            Ends::Poles => (k % cols, k / cols + 1),
            _ => (k % cols, k / cols),
        }
    }

    /// Whether vertex `(i, j)` may move along s and along t: seams and periodic rows move
    /// freely, boundary vertices only along their boundary, poles and corners not at all.
    fn free(&self, i: usize, j: usize) -> (bool, bool) {
        let interior_t = 0 < j && j < self.nv;
        match self.ends {
            Ends::Poles if !interior_t => (false, false),
            _ => {
                let s = self.s_periodic || (0 < i && i < self.nu);
                let t = self.ends == Ends::Periodic || interior_t;
                (s, t)
            }
        }
    }

    /// The three vertices of face `f`, counter-clockwise in the parameter plane.
    fn face(&self, f: usize) -> [u32; 3] {
        let nu = self.nu;
        let (j, cell) = match self.ends {
            Ends::Poles => {
                let fans = self.face_count() - nu;
                if f < nu {
                    // South fan: the quad's `a b` collapsed to the pole, leaving `a c d`.
                    return [self.index(f, 0), self.index(f + 1, 1), self.index(f, 1)];
                }
                if f >= fans {
                    // North fan: `c d` collapsed to the pole, leaving `a b c`.
                    let (i, j) = (f - fans, self.nv - 1);
                    return [
                        self.index(i, j),
                        self.index(i + 1, j),
                        self.index(i, self.nv),
                    ];
                }
                let g = f - nu;
                (1 + g / (2 * nu), g % (2 * nu))
            }
            _ => (f / (2 * nu), f % (2 * nu)),
        };
        let i = cell / 2;
        let a = self.index(i, j);
        let c = self.index(i + 1, j + 1);
        if cell % 2 == 0 {
            [a, self.index(i + 1, j), c]
        } else {
            [a, c, self.index(i, j + 1)]
        }
    }
}

/// Builds a triangle mesh of `shape` with about `opts.faces` faces, outward oriented.
///
/// Deterministic for a given `opts`: each vertex draws from its own random stream, so the
/// result does not depend on how rayon schedules the work.
pub fn generate(shape: Shape, opts: &GenerateOptions) -> Mesh {
    let grid = Grid::fit(shape, opts.faces.clamp(1, MAX_FACES));
    let jitter = clamp_amount(opts.jitter, MAX_JITTER);
    let noise = clamp_amount(opts.noise, MAX_NOISE);
    let (nu, nv) = (grid.nu as f64, grid.nv as f64);

    let mut positions = vec![DVec3::ZERO; grid.vertex_count()];
    let mut normals = vec![DVec3::ZERO; if noise > 0.0 { positions.len() } else { 0 }];
    let place = |k: usize| {
        let (i, j) = grid.point(k);
        let (mut di, mut dj) = (0.0, 0.0);
        if jitter > 0.0 {
            let mut rng = SplitMix64::for_item(opts.seed, Stream::Jitter, k);
            let (free_s, free_t) = grid.free(i, j);
            // Draw both offsets always, so a vertex's stream does not depend on its freedom.
            let (ds, dt) = (rng.symmetric(), rng.symmetric());
            di = if free_s { jitter * ds } else { 0.0 };
            dj = if free_t { jitter * dt } else { 0.0 };
        }
        shape.eval((i as f64 + di) / nu, (j as f64 + dj) / nv)
    };
    if noise > 0.0 {
        positions
            .par_iter_mut()
            .zip(normals.par_iter_mut())
            .enumerate()
            .for_each(|(k, (p, n))| (*p, *n) = place(k));
    } else {
        positions
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, p)| *p = place(k).0);
    }

    let face_count = grid.face_count();
    let mut corners = vec![0u32; 3 * face_count];
    corners
        .par_chunks_mut(3)
        .enumerate()
        .for_each(|(f, out)| out.copy_from_slice(&grid.face(f)));

    if noise > 0.0 {
        // A fixed summation order keeps the mesh identical for a given seed.
        let sides = crate::numeric::ordered_sum(face_count, |f| {
            let [a, b, c] = [0, 1, 2].map(|k| positions[corners[3 * f + k] as usize]);
            a.distance(b) + b.distance(c) + c.distance(a)
        });
        let sigma = noise * sides / (3 * face_count) as f64;
        positions
            .par_iter_mut()
            .zip(normals.par_iter())
            .enumerate()
            .for_each(|(k, (p, n))| {
                let mut rng = SplitMix64::for_item(opts.seed, Stream::Noise, k);
                *p += *n * (sigma * rng.normal());
            });
    }

    let offsets: Vec<u32> = (0..=face_count).map(|f| (3 * f) as u32).collect();
    Mesh::from_flat(positions, offsets, corners)
        .expect("a generated grid has valid triangles, u32 indices and finite positions")
}

/// The same surface with each grid cell's two triangles joined back into one quad (the pole fans
/// stay triangles): a quad-dominant test mesh. Consecutive faces `a b c` and `a c d` are joined
/// into `a b c d`, which is how [`generate`] splits its cells. Takes the mesh, whose positions
/// the quads keep: a copy of them had aborted a count that fit.
pub fn pair_into_quads(mesh: Mesh) -> Mesh {
    // Flat lists, sized by a first pass: a list per face took twice the triangle mesh's memory
    // again.
    let (mut faces, mut count) = (0, 0);
    each_quad(&mesh, |f| {
        faces += 1;
        count += f.len();
    });
    let mut offsets = Vec::with_capacity(faces + 1);
    let mut corners = Vec::with_capacity(count);
    offsets.push(0u32);
    each_quad(&mesh, |f| {
        corners.extend_from_slice(f);
        // No more corners than the triangles had, which fit in u32.
        offsets.push(corners.len() as u32);
    });
    Mesh::from_flat(mesh.into_positions(), offsets, corners)
        .expect("joining two valid triangles along their diagonal gives a valid quad")
}

/// Each face of [`pair_into_quads`], in order.
fn each_quad(mesh: &Mesh, mut face: impl FnMut(&[u32])) {
    let mut faces = mesh.faces().peekable();
    while let Some(f) = faces.next() {
        match (f, faces.peek()) {
            (&[a, b, c], Some(&&[a2, c2, d])) if a == a2 && c == c2 => {
                face(&[a, b, c, d]);
                faces.next();
            }
            _ => face(f),
        }
    }
}

/// `x` clamped to `[0, max]`, with NaN read as 0 (no jitter or noise).
fn clamp_amount(x: f64, max: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, max) }
}

/// The exact differential geometry at a surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exact {
    /// Outward unit normal.
    pub normal: DVec3,
    /// Gaussian curvature `k1 · k2`.
    pub gaussian: f64,
    /// Mean curvature `(k1 + k2) / 2`, convex positive.
    pub mean: f64,
    /// Larger principal curvature.
    pub k1: f64,
    /// Smaller principal curvature.
    pub k2: f64,
}

impl Exact {
    /// From Gaussian and mean curvature; rounding can make `H² − K` slightly negative at
    /// umbilics, which is read as zero.
    fn from_kh(normal: DVec3, gaussian: f64, mean: f64) -> Exact {
        let d = (mean * mean - gaussian).max(0.0).sqrt();
        Exact {
            normal,
            gaussian,
            mean,
            k1: mean + d,
            k2: mean - d,
        }
    }

    fn from_principal(normal: DVec3, k1: f64, k2: f64) -> Exact {
        let (k1, k2) = if k1 >= k2 { (k1, k2) } else { (k2, k1) };
        Exact {
            normal,
            gaussian: k1 * k2,
            mean: 0.5 * (k1 + k2),
            k1,
            k2,
        }
    }
}

/// The exact normal and curvatures of `shape` at the surface point that `p` projects to:
/// the nearest point for the sphere, torus, cylinder and plane; for the ellipsoid the radial
/// projection `p / √(x²/a² + y²/b² + z²/c²)`; for the saddle and the showcase the point above or
/// below `(x, y)`. A point with no unique projection (the centre, the axis) takes an arbitrary
/// one. The saddle, plane and showcase formulas hold beyond their patch `[−1, 1]²`.
pub fn exact_at(shape: Shape, p: DVec3) -> Exact {
    match shape {
        Shape::Sphere => {
            let n = p.try_normalize().unwrap_or(DVec3::Z);
            Exact::from_principal(n, 1.0, 1.0)
        }
        Shape::Ellipsoid => {
            let a = ELLIPSOID_AXES;
            let scale = (p / a).length();
            let q = if scale > 0.0 {
                p / scale
            } else {
                DVec3::new(0.0, 0.0, a.z)
            };
            // Gradient of x²/a² + y²/b² + z²/c², up to a factor 2.
            let g = q / (a * a);
            let h2 = g.length_squared();
            let abc2 = (a.x * a.y * a.z).powi(2);
            let gaussian = 1.0 / (abc2 * h2 * h2);
            let mean = (a.length_squared() - q.length_squared()) / (2.0 * abc2 * h2 * h2.sqrt());
            Exact::from_kh(g / h2.sqrt(), gaussian, mean)
        }
        Shape::Torus => {
            // u is the angle around z, v the tube angle (0 on the outer equator).
            let rho = p.x.hypot(p.y);
            let radial = if rho > 0.0 {
                DVec3::new(p.x / rho, p.y / rho, 0.0)
            } else {
                DVec3::X
            };
            let (sin_v, cos_v) = p.z.atan2(rho - TORUS_R).sin_cos();
            let n = radial * cos_v + DVec3::Z * sin_v;
            // Around the tube 1/r; along the centre line cos v / (R + r cos v), negative on
            // the inner half, where the surface is a saddle.
            let along = cos_v / (TORUS_R + TORUS_TUBE * cos_v);
            Exact::from_principal(n, 1.0 / TORUS_TUBE, along)
        }
        Shape::Saddle => {
            // Monge patch z = f(x, y), f = (x² − y²)/2: fx = x, fy = −y, fxx = 1, fyy = −1.
            let (x, y) = (p.x, p.y);
            let w2 = 1.0 + x * x + y * y;
            let w = w2.sqrt();
            let gaussian = -1.0 / (w2 * w2);
            // The textbook H = ((1 + fy²) fxx + (1 + fx²) fyy) / (2 W³) is positive where the
            // surface bends toward its +z normal; convex positive flips it.
            let mean = -((1.0 + y * y) - (1.0 + x * x)) / (2.0 * w2 * w);
            Exact::from_kh(DVec3::new(-x, y, 1.0) / w, gaussian, mean)
        }
        Shape::Cylinder => {
            let n = DVec3::new(p.x, p.y, 0.0)
                .try_normalize()
                .unwrap_or(DVec3::X);
            Exact::from_principal(n, 1.0 / CYLINDER_RADIUS, 0.0)
        }
        Shape::Plane => Exact::from_principal(DVec3::Z, 0.0, 0.0),
        Shape::Showcase => {
            let m = Monge::showcase(p.x, p.y);
            let w2 = 1.0 + m.fx * m.fx + m.fy * m.fy;
            let gaussian = (m.fxx * m.fyy - m.fxy * m.fxy) / (w2 * w2);
            // Convex positive: the negative of the textbook H for the +z normal, as for the saddle.
            let textbook = ((1.0 + m.fy * m.fy) * m.fxx - 2.0 * m.fx * m.fy * m.fxy
                + (1.0 + m.fx * m.fx) * m.fyy)
                / (2.0 * w2 * w2.sqrt());
            Exact::from_kh(m.normal(), gaussian, -textbook)
        }
    }
}

/// A height `f` and its first and second derivatives at one point of a Monge patch `z = f(x, y)`.
#[derive(Clone, Copy, Debug, Default)]
struct Monge {
    f: f64,
    fx: f64,
    fy: f64,
    fxx: f64,
    fxy: f64,
    fyy: f64,
}

impl Monge {
    /// The sum of the [`SHOWCASE_BUMPS`]; outside every disc all terms stay exactly zero, so the
    /// plate between them is exactly planar.
    fn showcase(x: f64, y: f64) -> Monge {
        let mut m = Monge::default();
        for b in &SHOWCASE_BUMPS {
            let (dx, dy) = (x - b.centre[0], y - b.centre[1]);
            let r = dx.hypot(dy);
            if r >= b.radius {
                continue;
            }
            // g(r) = h cos²(kr/2) = (h/2)(1 + cos kr) with k = π/R.
            let k = std::f64::consts::PI / b.radius;
            let (sin, cos) = (k * r).sin_cos();
            let half = 0.5 * b.height;
            let g1 = -half * k * sin;
            let g2 = -half * k * k * cos;
            // g'/r without the 0/0 at the centre, where it tends to g''(0).
            let g1_r = if r > 0.0 { g1 / r } else { g2 };
            // With u = (dx, dy)/r: ∇f = g' u and ∇²f = g'/r I + (g'' − g'/r) u uᵀ.
            let (ux, uy) = if r > 0.0 {
                (dx / r, dy / r)
            } else {
                (0.0, 0.0)
            };
            let d = g2 - g1_r;
            m.f += half * (1.0 + cos);
            m.fx += g1 * ux;
            m.fy += g1 * uy;
            m.fxx += g1_r + d * ux * ux;
            m.fxy += d * ux * uy;
            m.fyy += g1_r + d * uy * uy;
        }
        m
    }

    /// The unit normal toward +z.
    fn normal(&self) -> DVec3 {
        DVec3::new(-self.fx, -self.fy, 1.0).normalize()
    }
}

/// Which random stream a draw belongs to, so jitter and noise are independent.
#[derive(Clone, Copy)]
enum Stream {
    Jitter = 1,
    Noise = 2,
}

/// SplitMix64 (Steele, Lea and Flood 2014): small, fast and good enough for test geometry.
struct SplitMix64(u64);

impl SplitMix64 {
    const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

    fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// An independent stream for one item (vertex) of one purpose.
    fn for_item(seed: u64, stream: Stream, item: usize) -> Self {
        let base = Self::mix(seed ^ Self::mix(stream as u64));
        SplitMix64(Self::mix(base ^ (item as u64).wrapping_mul(Self::GAMMA)))
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(Self::GAMMA);
        Self::mix(self.0)
    }

    /// Uniform in `[0, 1)`, 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[−1, 1)`.
    fn symmetric(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    /// Standard normal by Box–Muller (one of the pair; the other is not needed).
    fn normal(&mut self) -> f64 {
        // 1 − unit is in (0, 1], so the logarithm is finite.
        let r = (-2.0 * (1.0 - self.unit()).ln()).sqrt();
        r * (std::f64::consts::TAU * self.unit()).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gaussian and convex-positive mean curvature from central differences of the
    /// parametrisation, with the normal `ps × pt` (so this also checks the orientation).
    fn finite_difference(shape: Shape, s: f64, t: f64) -> (DVec3, f64, f64) {
        // The showcase's bumps have third derivatives near 10², which a step of 1e-4 would
        // turn into normal errors above the tolerance; rounding still allows a smaller step.
        let h = if shape == Shape::Showcase { 1e-5 } else { 1e-4 };
        let p = |ds: f64, dt: f64| shape.eval(s + ds, t + dt).0;
        let ps = (p(h, 0.0) - p(-h, 0.0)) / (2.0 * h);
        let pt = (p(0.0, h) - p(0.0, -h)) / (2.0 * h);
        let pss = (p(h, 0.0) - 2.0 * p(0.0, 0.0) + p(-h, 0.0)) / (h * h);
        let ptt = (p(0.0, h) - 2.0 * p(0.0, 0.0) + p(0.0, -h)) / (h * h);
        let pst = (p(h, h) - p(h, -h) - p(-h, h) + p(-h, -h)) / (4.0 * h * h);
        let n = ps.cross(pt).normalize();
        let (e, f, g) = (ps.dot(ps), ps.dot(pt), pt.dot(pt));
        let (l, m, nn) = (pss.dot(n), pst.dot(n), ptt.dot(n));
        let det = e * g - f * f;
        let gaussian = (l * nn - m * m) / det;
        // The textbook mean curvature is positive toward n; convex positive is its negative.
        let mean = -(e * nn - 2.0 * f * m + g * l) / (2.0 * det);
        (n, gaussian, mean)
    }

    #[test]
    fn exact_matches_finite_differences_of_the_parametrisation() {
        let params = [
            (0.1, 0.2),
            (0.37, 0.5),
            (0.8, 0.71),
            (0.55, 0.93),
            (0.0, 0.45),
        ];
        for shape in Shape::ALL {
            for (s, t) in params {
                let (p, n_eval) = shape.eval(s, t);
                let (n_fd, k_fd, h_fd) = finite_difference(shape, s, t);
                let exact = exact_at(shape, p);
                let at = format!("{shape} at s={s} t={t}");
                assert!(
                    n_eval.distance(n_fd) < 1e-7,
                    "{at}: eval normal {n_eval} vs {n_fd}"
                );
                assert!(
                    exact.normal.distance(n_fd) < 1e-7,
                    "{at}: normal {}",
                    exact.normal
                );
                let scale = 1.0 + exact.gaussian.abs();
                assert!(
                    (exact.gaussian - k_fd).abs() < 1e-5 * scale,
                    "{at}: K {exact:?} vs {k_fd}"
                );
                let scale = 1.0 + exact.mean.abs();
                assert!(
                    (exact.mean - h_fd).abs() < 1e-5 * scale,
                    "{at}: H {exact:?} vs {h_fd}"
                );
                assert!(exact.k1 >= exact.k2, "{at}");
                assert!(
                    (exact.k1 * exact.k2 - exact.gaussian).abs() < 1e-9 * scale,
                    "{at}"
                );
                assert!(
                    (exact.k1 + exact.k2 - 2.0 * exact.mean).abs() < 1e-12 * scale,
                    "{at}"
                );
            }
        }
    }

    // The generic points above may miss the bumps: check each one's core, inflection circle
    // and skirt in several directions, and the plate.
    #[test]
    fn showcase_exact_matches_finite_differences_on_every_bump() {
        let mut points = vec![(0.0, -0.95)];
        for b in &SHOWCASE_BUMPS {
            for (fraction, angle) in [
                (0.0, 0.0f64),
                (0.3, 0.4),
                (0.5, 2.0),
                (0.8, 3.5),
                (0.9, 5.5),
            ] {
                let r = fraction * b.radius;
                points.push((b.centre[0] + r * angle.cos(), b.centre[1] + r * angle.sin()));
            }
        }
        for (x, y) in points {
            let (s, t) = (0.5 * (x + 1.0), 0.5 * (y + 1.0));
            let (p, n_eval) = Shape::Showcase.eval(s, t);
            let (n_fd, k_fd, h_fd) = finite_difference(Shape::Showcase, s, t);
            let e = exact_at(Shape::Showcase, p);
            let at = format!("({x}, {y})");
            assert!(n_eval.distance(n_fd) < 1e-7, "{at}: {n_eval} vs {n_fd}");
            assert!(e.normal.distance(n_fd) < 1e-7, "{at}: {e:?}");
            assert!(
                (e.gaussian - k_fd).abs() < 1e-5 * (1.0 + e.gaussian.abs()),
                "{at}: {e:?} K {k_fd}"
            );
            assert!(
                (e.mean - h_fd).abs() < 1e-5 * (1.0 + e.mean.abs()),
                "{at}: {e:?} H {h_fd}"
            );
        }
    }

    #[test]
    fn grid_index_inverts_point() {
        for shape in Shape::ALL {
            for target in [1, 7, 500] {
                let grid = Grid::fit(shape, target);
                for k in 0..grid.vertex_count() {
                    let (i, j) = grid.point(k);
                    assert_eq!(grid.index(i, j) as usize, k, "{shape} {target} {k}");
                }
            }
        }
    }

    #[test]
    fn random_streams_are_uniform_and_normal() {
        let n = 100_000;
        let mut rng = SplitMix64::for_item(7, Stream::Noise, 3);
        let (mut sum, mut sum2, mut lo, mut hi) = (0.0, 0.0, f64::MAX, f64::MIN);
        for _ in 0..n {
            let u = rng.symmetric();
            lo = lo.min(u);
            hi = hi.max(u);
            let g = rng.normal();
            sum += g;
            sum2 += g * g;
        }
        assert!(
            (-1.0..-0.999).contains(&lo) && (0.999..1.0).contains(&hi),
            "{lo} {hi}"
        );
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.02 && (var - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
        let a = SplitMix64::for_item(7, Stream::Jitter, 3).next_u64();
        let b = SplitMix64::for_item(7, Stream::Noise, 3).next_u64();
        let c = SplitMix64::for_item(7, Stream::Jitter, 4).next_u64();
        assert!(a != b && a != c && b != c);
    }
}
