//! The rigid femoral surface: a triangle mesh in the femur's own frame with a BVH for ray casts.

use arthro_geometry::TriMesh;
use std::sync::OnceLock;

use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector as GVec;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation, Ray};
use parry3d_f64::shape::{Segment, TriMesh as ParryMesh};

use crate::ContactError;
use crate::bvh::{Bvh4, Item};
use crate::distance_grid::DistanceGrid;

/// Sentinel of "no triangle" in the contact cache.
pub(crate) const NO_TRIANGLE: u32 = u32::MAX;

/// The rigid femoral component's articular surface (mm, femoral frame), with a `parry3d-f64`
/// bounding-volume hierarchy for ray casts and, per triangle, the triangles sharing a vertex
/// with it (used to follow a contact from one pose to the next without the BVH).
///
/// Rays are cast in the femur's own frame: the pose moves the ray, never the mesh, so the BVH is
/// built once.
///
/// ```
/// use arthro_contact::FemoralSurface;
/// use arthro_geometry::{CapSize, Facing, SphereCap, primitives::sphere_cap};
/// use nalgebra::{Point3, Vector3};
///
/// let cap = SphereCap {
///     centre: Point3::new(0.0, 0.0, 20.0),
///     radius: 20.0,
///     pole: -Vector3::z(),
///     size: CapSize::PlanarRadius(8.0),
/// };
/// let surface = FemoralSurface::new(&sphere_cap(&cap, 1.0, Facing::Outward).unwrap()).unwrap();
/// let (lo, hi) = surface.bounding_box();
/// assert!(lo.z.abs() < 1e-12 && hi.z > 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct FemoralSurface {
    mesh: ParryMesh,
    /// Per triangle, what parry's ray-triangle test derives from its vertices, computed once.
    facets: Vec<Facet>,
    /// The hierarchy the contact pass's ray casts search ([`Self::bvh_cast`]).
    bvh: Bvh4,
    ring_offsets: Vec<u32>,
    ring: Vec<u32>,
    /// Per triangle, the triangle across each edge (`[a b]`, `[b c]`, `[c a]`), or `NO_TRIANGLE`.
    edge_neighbours: Vec<[u32; 3]>,
    lo: Point3<f64>,
    hi: Point3<f64>,
    /// Bounds on the distance to the surface, made on first use (the rigid-on-layer pass's
    /// clearance certificates; [`Self::distance_lower_bound`]).
    grid: OnceLock<DistanceGrid>,
}

/// A ray hit on the femoral surface, in the femoral frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SurfaceHit {
    /// Ray parameter of the hit (mm along the unit direction).
    pub toi: f64,
    /// Index of the triangle hit.
    pub triangle: u32,
    /// Whether the ray met the triangle from the side its winding normal points to (parry's
    /// test then reports the reversed normal); see [`FemoralSurface::hit_normal`].
    pub reversed: bool,
}

/// One femoral triangle as parry's ray-triangle test
/// (`local_ray_intersection_with_triangle`) sees it: the first vertex, the two edges from it
/// and their cross product, with parry's own vector type and operations, so that a test on a
/// facet gives parry's result to the bit.
#[derive(Debug, Clone, Copy)]
struct Facet {
    a: GVec,
    ab: GVec,
    ac: GVec,
    /// `ab x ac`, unnormalised.
    n: GVec,
}

impl Facet {
    fn new(a: GVec, b: GVec, c: GVec) -> Self {
        let (ab, ac) = (b - a, c - a);
        Self {
            a,
            ab,
            ac,
            n: ab.cross(ac),
        }
    }
}

/// What one step of the walk found on a facet.
enum Step {
    /// Parry's ray-triangle test accepts the facet: the hit, with `toi` not yet compared with
    /// the segment's end, and whether parry reports the reversed normal.
    Hit { toi: f64, reversed: bool },
    /// The line meets the facet's plane outside it: cross the edge with this index.
    Cross(usize),
    /// Neither (edge-on, behind the ray's origin, or inside only by the walk's own rounding).
    Stop,
}

fn g(v: &Vector3<f64>) -> GVec {
    GVec::new(v.x, v.y, v.z)
}

fn na(v: GVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

impl FemoralSurface {
    /// Builds the surface from the femoral component's mesh in its own frame (mm).
    ///
    /// # Errors
    /// [`ContactError::InvalidMesh`] for an empty mesh or one parry refuses.
    pub fn new(mesh: &TriMesh) -> Result<Self, ContactError> {
        if mesh.is_empty() {
            return Err(ContactError::InvalidMesh(
                "the femoral mesh has no triangles".into(),
            ));
        }
        let (lo, hi) = mesh
            .bounding_box()
            .ok_or_else(|| ContactError::InvalidMesh("the femoral mesh has no vertices".into()))?;
        let vertices: Vec<GVec> = mesh.vertices().iter().map(|p| g(&p.coords)).collect();
        let triangles = mesh.triangles().to_vec();
        let (ring_offsets, ring) = vertex_rings(vertices.len(), &triangles);
        let edge_neighbours = edge_neighbours(&triangles);
        let parry = ParryMesh::new(vertices, triangles)
            .map_err(|e| ContactError::InvalidMesh(format!("femoral mesh: {e:?}")))?;
        let facets = (0..parry.num_triangles() as u32)
            .map(|t| {
                let tri = parry.triangle(t);
                Facet::new(tri.a, tri.b, tri.c)
            })
            .collect();
        let items: Vec<Item> = (0..parry.num_triangles() as u32)
            .map(|t| {
                let tri = parry.triangle(t);
                let (lo, hi) = (tri.a.min(tri.b).min(tri.c), tri.a.max(tri.b).max(tri.c));
                let centroid = (tri.a + tri.b + tri.c) / 3.0;
                Item {
                    lo: lo.to_array(),
                    hi: hi.to_array(),
                    centroid: centroid.to_array(),
                }
            })
            .collect();
        Ok(Self {
            mesh: parry,
            facets,
            bvh: Bvh4::new(&items),
            ring_offsets,
            ring,
            edge_neighbours,
            lo,
            hi,
            grid: OnceLock::new(),
        })
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.mesh.num_triangles()
    }

    /// Whether the surface has no triangles (never true for a constructed surface).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The axis-aligned bounding box `(min, max)` in the femoral frame (mm).
    pub fn bounding_box(&self) -> (Point3<f64>, Point3<f64>) {
        (self.lo, self.hi)
    }

    /// Memory held by the mesh, its BVH and the neighbour lists (bytes).
    pub fn memory_bytes(&self) -> usize {
        self.mesh.total_memory_size()
            + std::mem::size_of::<Facet>() * self.facets.len()
            + self.bvh.memory_bytes()
            + 4 * (self.ring_offsets.len() + self.ring.len() + 3 * self.edge_neighbours.len())
            + self.grid.get().map_or(0, DistanceGrid::memory_bytes)
    }

    /// The triangles sharing a vertex with triangle `t` (excluding `t`).
    pub(crate) fn neighbours(&self, t: u32) -> &[u32] {
        let a = self.ring_offsets[t as usize] as usize;
        let b = self.ring_offsets[t as usize + 1] as usize;
        &self.ring[a..b]
    }

    fn cast_triangle(&self, t: u32, ray: &Ray, max_toi: f64) -> Option<SurfaceHit> {
        match self.step(t, ray) {
            Step::Hit { toi, reversed } if toi <= max_toi => Some(SurfaceHit {
                toi,
                triangle: t,
                reversed,
            }),
            _ => None,
        }
    }

    /// The unit normal of a hit's triangle as parry's ray-triangle test reports it
    /// (femoral frame): `n / |n|` of the facet's `n = ab x ac`, reversed where the ray met its
    /// winding side ([`SurfaceHit::reversed`]). Its sign is irrelevant to the callers.
    pub(crate) fn hit_normal(&self, hit: &SurfaceHit) -> Vector3<f64> {
        let n = self.facets[hit.triangle as usize].n;
        na(if hit.reversed {
            -n.normalize()
        } else {
            n.normalize()
        })
    }

    /// One step of the walk on facet `t`: parry's ray-triangle test
    /// (`local_ray_intersection_with_triangle`, the same operations in the same order on the
    /// same values, so an accepted hit has parry's bits), and where it rejects, the edge
    /// opposite the most negative barycentric coordinate of the line's meeting point with the
    /// facet's plane (coordinates of `a`, `b`, `c` scaled by the same positive `|n . dir|`).
    #[inline(always)]
    fn step(&self, t: u32, ray: &Ray) -> Step {
        let f = &self.facets[t as usize];
        let d = f.n.dot(ray.dir);
        if d == 0.0 {
            return Step::Stop;
        }
        let ap = ray.origin - f.a;
        let t_plane = ap.dot(f.n);
        let e = -ray.dir.cross(ap);
        let (ace, abe) = (f.ac.dot(e), f.ab.dot(e));
        let dd = d.abs();
        // Parry rejects a plane behind the origin; otherwise its coordinates of b and c are
        // (v, w), signed by the side of the plane the origin lies on.
        let behind = (t_plane < 0.0 && d < 0.0) || (t_plane > 0.0 && d > 0.0);
        if !behind {
            let (v, w) = if t_plane < 0.0 {
                (-ace, abe)
            } else {
                (ace, -abe)
            };
            if !(v < 0.0 || v > dd || w < 0.0 || v + w > dd) {
                let invd = 1.0 / dd;
                // Parry's normal is -n / |n| for t_plane < 0, else n / |n|
                // ([`Self::hit_normal`] forms it when it is needed).
                return if t_plane < 0.0 {
                    Step::Hit {
                        toi: -t_plane * invd,
                        reversed: true,
                    }
                } else {
                    Step::Hit {
                        toi: t_plane * invd,
                        reversed: false,
                    }
                };
            }
        }
        // The coordinates of b and c signed by the direction (valid behind the origin too),
        // and a's from the three summing to |d|.
        let (vb, wc) = if d > 0.0 { (-ace, abe) } else { (ace, -abe) };
        let ua = dd - vb - wc;
        // The edge opposite a is [b c] (index 1), the one opposite b is [c a] (2), the one
        // opposite c is [a b] (0).
        let (_, edge) =
            [(ua, 1), (vb, 2), (wc, 0)]
                .into_iter()
                .fold(
                    (0.0, usize::MAX),
                    |acc, (x, e)| if x < acc.0 { (x, e) } else { acc },
                );
        if edge == usize::MAX {
            Step::Stop
        } else {
            Step::Cross(edge)
        }
    }

    /// The first step of [`Self::walk`] for `N` rays side by side: for each lane `l` with
    /// `active[l]`, whether parry's ray-triangle test on triangle `start[l]` (a valid triangle
    /// index) accepts the ray `origin + s dir` (femoral frame, `dir` unit; coordinates by
    /// axis) with `toi <= max_toi`, and if so the time of impact and whether parry reports the
    /// reversed normal. The same operations as [`Self::step`] in the same order on the same
    /// values (glam's `dot` is `(x x' + y y') + z z'`, its `cross` the usual one), so a lane's
    /// hit is the hit `walk` returns from `start[l]` bit for bit; a lane without one says
    /// nothing (the walk may still go on to another triangle).
    #[inline(always)]
    pub(crate) fn first_steps<const N: usize>(
        &self,
        origin: &[[f64; N]; 3],
        dir: &[[f64; N]; 3],
        max_toi: f64,
        start: &[u32; N],
        active: &[bool; N],
    ) -> ([bool; N], [f64; N], [bool; N]) {
        // The facets, gathered by coordinate (lane l's from triangle 0 when inactive).
        let mut fa = [[0.0; N]; 3];
        let mut fab = [[0.0; N]; 3];
        let mut fac = [[0.0; N]; 3];
        let mut fnn = [[0.0; N]; 3];
        for l in 0..N {
            let f = &self.facets[if active[l] { start[l] as usize } else { 0 }];
            for (k, (a, (ab, (ac, n)))) in [
                (f.a.x, (f.ab.x, (f.ac.x, f.n.x))),
                (f.a.y, (f.ab.y, (f.ac.y, f.n.y))),
                (f.a.z, (f.ab.z, (f.ac.z, f.n.z))),
            ]
            .into_iter()
            .enumerate()
            {
                fa[k][l] = a;
                fab[k][l] = ab;
                fac[k][l] = ac;
                fnn[k][l] = n;
            }
        }
        let mut hit = [false; N];
        let mut toi = [0.0; N];
        let mut reversed = [false; N];
        for l in 0..N {
            let (o, r) = (
                [origin[0][l], origin[1][l], origin[2][l]],
                [dir[0][l], dir[1][l], dir[2][l]],
            );
            let n = [fnn[0][l], fnn[1][l], fnn[2][l]];
            let d = n[0] * r[0] + n[1] * r[1] + n[2] * r[2];
            let ap = [o[0] - fa[0][l], o[1] - fa[1][l], o[2] - fa[2][l]];
            let t_plane = ap[0] * n[0] + ap[1] * n[1] + ap[2] * n[2];
            let e = [
                -(r[1] * ap[2] - ap[1] * r[2]),
                -(r[2] * ap[0] - ap[2] * r[0]),
                -(r[0] * ap[1] - ap[0] * r[1]),
            ];
            let ace = fac[0][l] * e[0] + fac[1][l] * e[1] + fac[2][l] * e[2];
            let abe = fab[0][l] * e[0] + fab[1][l] * e[1] + fab[2][l] * e[2];
            let dd = d.abs();
            let behind = ((t_plane < 0.0) & (d < 0.0)) | ((t_plane > 0.0) & (d > 0.0));
            let below = t_plane < 0.0;
            let (v, w) = if below { (-ace, abe) } else { (ace, -abe) };
            let inside = !((v < 0.0) | (v > dd) | (w < 0.0) | (v + w > dd));
            let invd = 1.0 / dd;
            let t = if below {
                -t_plane * invd
            } else {
                t_plane * invd
            };
            hit[l] = active[l] & (d != 0.0) & !behind & inside & (t <= max_toi);
            toi[l] = t;
            reversed[l] = below;
        }
        (hit, toi, reversed)
    }

    /// The hit of the ray (`0 <= toi <= max_toi`) on the triangle found by walking from
    /// `start` across triangle edges, at most `MAX_WALK` steps; `None` when the walk leaves the
    /// mesh, meets a triangle edge-on or behind the ray, runs out of steps, or ends on a
    /// triangle hit beyond `max_toi`. Each step is parry's own ray-triangle test
    /// ([`Self::step`]), so a hit is the one parry's test gives on that triangle. Written here
    /// because parry's BVH has no walk from a known triangle, and from the last hit the walk
    /// costs one or two triangle tests where the ring search costs a dozen.
    fn walk(&self, start: u32, ray: &Ray, max_toi: f64) -> Option<SurfaceHit> {
        const MAX_WALK: usize = 8;
        let mut t = start;
        for _ in 0..MAX_WALK {
            match self.step(t, ray) {
                Step::Hit { toi, reversed } => {
                    return (toi <= max_toi).then_some(SurfaceHit {
                        toi,
                        triangle: t,
                        reversed,
                    });
                }
                Step::Cross(edge) => {
                    t = self.edge_neighbours[t as usize][edge];
                    if t == NO_TRIANGLE {
                        return None;
                    }
                }
                Step::Stop => return None,
            }
        }
        None
    }

    /// The distance (mm) from `point` (femoral frame) to the surface, or `max` if the surface
    /// lies farther than `max`.
    pub(crate) fn distance_capped(&self, point: &Vector3<f64>, max: f64) -> f64 {
        match self
            .mesh
            .project_local_point_with_max_dist(g(point), false, max)
        {
            Some(proj) => na(proj.point - g(point)).norm().min(max),
            None => max,
        }
    }

    /// A lower bound on the distance (mm) from `point` (femoral frame) to the surface, at most
    /// `max`: from the distance grid (the tightest of the bounds of the eight nodes around
    /// `point`), or where `point` lies outside the grid the distance itself, as
    /// [`Self::distance_capped`].
    pub(crate) fn distance_lower_bound(&self, point: &Vector3<f64>, max: f64) -> f64 {
        let grid = self
            .grid
            .get_or_init(|| DistanceGrid::new(&self.lo, &self.hi));
        match grid.bounds(point, |v, cap| self.distance_capped(v, cap)) {
            Some((lo, _)) => lo.clamp(0.0, max),
            None => self.distance_capped(point, max),
        }
    }

    /// A lower bound (mm) on the distance from the segment `centre + s dir`, `|s| <= half`
    /// (femoral frame, `dir` unit), to the surface; `<= 0` where the bound cannot show the
    /// segment clear. The segment is cut into pieces of about the grid's node spacing; each
    /// piece lies within its half-length of its midpoint, whose distance the grid bounds from
    /// below (the distance to the femur's bounding box where the midpoint lies outside the
    /// grid).
    pub(crate) fn segment_clearance(
        &self,
        centre: &Vector3<f64>,
        dir: &Vector3<f64>,
        half: f64,
    ) -> f64 {
        /// Length of a piece (mm).
        const PIECE_MM: f64 = 1.0;
        let grid = self
            .grid
            .get_or_init(|| DistanceGrid::new(&self.lo, &self.hi));
        let pieces = (2.0 * half / PIECE_MM).ceil().max(1.0);
        let h = half / pieces;
        let mut clearance = f64::INFINITY;
        for k in 0..pieces as usize {
            let p = centre + dir * (-half + (2 * k + 1) as f64 * h);
            let lo = match grid.bounds(&p, |v, cap| self.distance_capped(v, cap)) {
                Some((lo, _)) => lo,
                None => (p - p.inf(&self.hi.coords).sup(&self.lo.coords)).norm(),
            };
            clearance = clearance.min(lo - h);
            if clearance <= 0.0 {
                break;
            }
        }
        clearance
    }

    /// The distance (mm) from the segment `centre + s dir`, `|s| <= half` (femoral frame,
    /// `dir` unit), to the surface: parry's segment-mesh distance (0 where they meet).
    pub(crate) fn segment_distance(
        &self,
        centre: &Vector3<f64>,
        dir: &Vector3<f64>,
        half: f64,
    ) -> f64 {
        let segment = Segment::new(g(&(centre - dir * half)), g(&(centre + dir * half)));
        let identity = parry3d_f64::math::Pose::IDENTITY;
        parry3d_f64::query::distance(&identity, &segment, &identity, &self.mesh)
            .map_or(0.0, |d| d.distance)
    }

    /// The depth (mm) at which the line `point - s dir`, `s > window`, first meets the surface
    /// from its inside (the hit triangle's winding normal has a negative component along
    /// `dir`) while `point` lies on the inner side of its nearest surface point and farther than
    /// `window` from it, or `None`. For an element at `point` with normal `dir` (femoral frame), a hit
    /// means the femur covers the element deeper than the search window.
    pub(crate) fn overlap_below(
        &self,
        point: &Vector3<f64>,
        dir: &Vector3<f64>,
        window: f64,
    ) -> Option<f64> {
        let reach = (self.hi - self.lo).norm() + window;
        let ray = Ray::new(g(&(point - dir * window)), g(&-dir));
        let hit = self.bvh_cast(&ray, reach)?;
        if self.winding_normal(hit.triangle).dot(dir) >= 0.0 {
            return None;
        }
        // The point must also lie on the inner side of its nearest surface point, farther than
        // the window: an open surface can be entered through its rim without a crossing, and
        // an element at a grazing angle to the surface (a steep rim) meets it far along its
        // normal while it is only a little inside; such an element is within the window's
        // reach and not a deep overlap.
        let (proj, (t, _)) = self
            .mesh
            .project_local_point_and_get_location_with_max_dist(g(point), false, reach)?;
        let offset = point - na(proj.point);
        let deep = offset.dot(&self.winding_normal(t)) < 0.0 && offset.norm() > window;
        deep.then_some(window + hit.toi)
    }

    /// The (unnormalised) normal of triangle `t` by its winding, femoral frame.
    fn winding_normal(&self, t: u32) -> Vector3<f64> {
        let tri = self.mesh.triangle(t);
        na(tri.b - tri.a).cross(&na(tri.c - tri.a))
    }

    /// Casts the ray `origin + s dir`, `0 <= s <= max_toi` (femoral frame, `dir` unit), and
    /// returns the first hit. With a `hint` (the triangle hit at the previous pose), tries that
    /// triangle and then its vertex neighbours with direct ray-triangle tests before the BVH.
    pub(crate) fn cast(
        &self,
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        max_toi: f64,
        hint: u32,
    ) -> Option<SurfaceHit> {
        let ray = Ray::new(g(origin), g(dir));
        if hint != NO_TRIANGLE && (hint as usize) < self.len() {
            if let Some(hit) = self.walk(hint, &ray, max_toi) {
                return Some(hit);
            }
            let mut best: Option<SurfaceHit> = None;
            for &t in self.neighbours(hint) {
                if let Some(hit) = self.cast_triangle(t, &ray, max_toi)
                    && best.is_none_or(|b| hit.toi < b.toi)
                {
                    best = Some(hit);
                }
            }
            if best.is_some() {
                return best;
            }
        }
        self.bvh_cast(&ray, max_toi)
    }

    /// The first hit of the ray on the surface with `0 <= toi < max_toi`, through the
    /// surface's own hierarchy ([`Bvh4`]): every triangle whose box the segment meets gets
    /// parry's ray-triangle test ([`Self::step`]), and the smallest time of impact wins (the
    /// first found among equal ones). This is the hit parry's `cast_local_ray_and_get_normal`
    /// on the mesh returns: its best-first search takes the same minimum of the same test
    /// under the same strict comparison (test `bvh_casts_are_parrys_casts_to_the_bit`).
    fn bvh_cast(&self, ray: &Ray, max_toi: f64) -> Option<SurfaceHit> {
        let mut best: Option<SurfaceHit> = None;
        self.bvh.cast(
            ray.origin.to_array(),
            ray.dir.to_array(),
            max_toi,
            |t, best_toi| match self.step(t, ray) {
                Step::Hit { toi, reversed } if toi < best_toi => {
                    best = Some(SurfaceHit {
                        toi,
                        triangle: t,
                        reversed,
                    });
                    Some(toi)
                }
                _ => None,
            },
        );
        best
    }
}

/// Per triangle, the other triangles that share at least one vertex with it, in CSR form
/// (`offsets[t]..offsets[t + 1]` indexes `ring`), sorted and without duplicates.
fn vertex_rings(n_vertices: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut per_vertex: Vec<Vec<u32>> = vec![Vec::new(); n_vertices];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            per_vertex[v as usize].push(t as u32);
        }
    }
    let mut offsets = Vec::with_capacity(triangles.len() + 1);
    let mut ring = Vec::new();
    offsets.push(0u32);
    let mut scratch = Vec::new();
    for (t, tri) in triangles.iter().enumerate() {
        scratch.clear();
        for &v in tri {
            scratch.extend(
                per_vertex[v as usize]
                    .iter()
                    .copied()
                    .filter(|&o| o as usize != t),
            );
        }
        scratch.sort_unstable();
        scratch.dedup();
        ring.extend_from_slice(&scratch);
        offsets.push(ring.len() as u32);
    }
    (offsets, ring)
}

/// Per triangle, the triangle across each of its edges `[a b]`, `[b c]`, `[c a]`, or
/// `NO_TRIANGLE` on the boundary (or where more than two triangles share the edge).
fn edge_neighbours(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut by_edge: foldhash::HashMap<(u32, u32), Vec<u32>> = foldhash::HashMap::default();
    for (t, tri) in triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            by_edge
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(t as u32);
        }
    }
    triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            std::array::from_fn(|e| {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                match by_edge[&(a.min(b), a.max(b))].as_slice() {
                    [x, y] if *x as usize == t => *y,
                    [x, y] if *y as usize == t => *x,
                    _ => NO_TRIANGLE,
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use arthro_geometry::primitives::{plane_patch, sphere_cap};
    use arthro_geometry::{CapSize, Facing, PlanePatch, SphereCap};
    use parry3d_f64::query::RayCast;

    #[test]
    fn edge_neighbours_of_two_triangles_sharing_an_edge() {
        // A unit square split along [1 2]: each triangle sees the other across that edge only.
        let n = edge_neighbours(&[[0, 1, 2], [2, 1, 3]]);
        assert_eq!(n[0], [NO_TRIANGLE, 1, NO_TRIANGLE]);
        assert_eq!(n[1], [0, NO_TRIANGLE, NO_TRIANGLE]);
    }

    #[test]
    fn the_walk_finds_the_triangle_the_bvh_finds() {
        // A 20 mm square patch of 0.5 mm elements in z = 0; vertical rays at scattered points,
        // each walk started from triangle 0 (up to MAX_WALK edges away) or from the BVH's own
        // answer. The BVH's triangle is the reference: the walk must agree wherever it succeeds,
        // and from the right triangle it must succeed.
        let patch = plane_patch(
            &PlanePatch {
                centre: Point3::origin(),
                normal: Vector3::z(),
                half_extents: [10.0, 10.0],
            },
            0.5,
        )
        .unwrap();
        let s = FemoralSurface::new(&patch).unwrap();
        let first = s.mesh.triangle(0);
        let c0 = (first.a + first.b + first.c) / 3.0;
        for k in 0..50 {
            let (x, y) = (c0.x + 0.037 * k as f64, c0.y + 0.029 * k as f64);
            let ray = Ray::new(g(&Vector3::new(x, y, -1.0)), g(&Vector3::z()));
            let reference = s
                .mesh
                .cast_local_ray_and_get_normal(&ray, 2.0, false)
                .unwrap();
            let t = reference.subshape;
            let walked = |from| s.walk(from, &ray, 2.0).map(|h| h.triangle);
            assert_eq!(walked(t), Some(t), "ray {k} from its own triangle");
            if let Some(w) = walked(0) {
                assert_eq!(w, t, "ray {k} walked from triangle 0");
            }
        }
        // A ray beside the patch walks off its boundary.
        let outside = Ray::new(g(&Vector3::new(11.0, 0.0, -1.0)), g(&Vector3::z()));
        assert!(s.walk(0, &outside, 2.0).is_none());
    }

    /// The spherical cap of these tests: R 20 mm, centred 20 mm above the origin, its pole
    /// facing down, rim radius 8 mm.
    fn test_cap() -> SphereCap {
        SphereCap {
            centre: Point3::new(0.0, 0.0, 20.0),
            radius: 20.0,
            pole: -Vector3::z(),
            size: CapSize::PlanarRadius(8.0),
        }
    }

    #[test]
    fn bvh_casts_are_parrys_casts_to_the_bit() {
        // Parry's own `cast_local_ray_and_get_normal` is the reference: on a spherical cap
        // wound either way and on a flat patch, rays in scattered directions (axis-aligned ones
        // among them, whose zero direction components take the slab test's other branch),
        // starting below, inside and beside the surface, with short, long and unbounded
        // segments, must give the same hit or none, bit for bit.
        let cap = test_cap();
        let patch = PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [5.0, 5.0],
        };
        let surfaces = [
            FemoralSurface::new(&sphere_cap(&cap, 0.5, Facing::Outward).unwrap()).unwrap(),
            FemoralSurface::new(&sphere_cap(&cap, 0.7, Facing::Inward).unwrap()).unwrap(),
            FemoralSurface::new(&plane_patch(&patch, 0.5).unwrap()).unwrap(),
        ];
        let (mut hits, mut misses) = (0, 0);
        for s in &surfaces {
            for k in 0..600 {
                let t = k as f64;
                let origin = Vector3::new(
                    9.0 * (0.37 * t).sin(),
                    9.0 * (0.23 * t).cos(),
                    -2.0 + 3.0 * (0.13 * t).sin(),
                );
                let dir = match k % 4 {
                    0 => Vector3::z(),
                    1 => -Vector3::x(),
                    _ => Vector3::new((0.11 * t).sin(), 0.6 * (0.17 * t).cos(), 1.0).normalize(),
                };
                let max_toi = [0.5, 6.0, 40.0, f64::INFINITY][k % 4];
                let ray = Ray::new(g(&origin), g(&dir));
                let reference = s.mesh.cast_local_ray_and_get_normal(&ray, max_toi, false);
                let ours = s.bvh_cast(&ray, max_toi);
                match (reference, ours) {
                    (Some(r), Some(h)) => {
                        assert_eq!(h.triangle, r.subshape, "ray {k}");
                        assert_eq!(h.toi.to_bits(), r.time_of_impact.to_bits(), "ray {k}");
                        assert_eq!(s.hit_normal(&h), na(r.normal), "ray {k}");
                        hits += 1;
                    }
                    (None, None) => misses += 1,
                    (r, h) => panic!("ray {k}: parry {r:?}, ours {h:?}"),
                }
            }
        }
        assert!(hits > 200 && misses > 200, "{hits} hits, {misses} misses");
    }

    #[test]
    fn distance_bounds_hold_against_parrys_distances() {
        // A spherical cap (R 20 mm, rim radius 8 mm): at scattered points around it, the
        // grid's lower bound must not exceed parry's exact point distance, and the segment
        // clearance must not exceed parry's exact segment-mesh distance; where the segment is
        // 2 mm or more clear, the bound must see it clear (it is no use otherwise).
        let cap = test_cap();
        let s = FemoralSurface::new(&sphere_cap(&cap, 0.5, Facing::Outward).unwrap()).unwrap();
        let (mut cleared, mut clear) = (0, 0);
        for k in 0..400 {
            let t = k as f64;
            let p = Vector3::new(
                11.0 * (0.37 * t).sin(),
                11.0 * (0.23 * t).cos(),
                -3.0 + 8.0 * (0.5 + 0.5 * (0.13 * t).sin()),
            );
            let exact = s.distance_capped(&p, f64::INFINITY);
            let lo = s.distance_lower_bound(&p, 12.0);
            assert!(
                lo <= exact,
                "point {k}: bound {lo} above the distance {exact}"
            );
            let dir = Vector3::new(0.3 * (0.11 * t).sin(), 0.2, 1.0).normalize();
            let seg = parry3d_f64::shape::Segment::new(g(&(p - dir * 3.0)), g(&(p + dir * 3.0)));
            let identity = parry3d_f64::math::Pose::IDENTITY;
            let exact = parry3d_f64::query::distance(&identity, &seg, &identity, &s.mesh)
                .unwrap()
                .distance;
            let bound = s.segment_clearance(&p, &dir, 3.0);
            assert!(
                bound <= exact,
                "segment {k}: clearance {bound} above {exact}"
            );
            if exact >= 2.0 {
                clear += 1;
                cleared += usize::from(bound > 0.0);
            }
        }
        assert!(
            clear > 50 && cleared == clear,
            "{cleared} of {clear} clear segments seen"
        );
    }

    #[test]
    fn first_steps_are_the_walks_first_steps_to_the_bit() {
        // The reference is the walk's own scalar step (parry's ray-triangle test, itself
        // checked against parry above): on a cap wound either way, rays tilted up to about 30
        // deg, eight to a block, most started from the triangle the BVH finds, some from a
        // neighbour of it or from triangle 0, some lanes inactive, with long and short
        // segments. A lane reports a
        // hit exactly where the step hits within the segment, with the same bits.
        for facing in [Facing::Outward, Facing::Inward] {
            let cap = test_cap();
            let s = FemoralSurface::new(&sphere_cap(&cap, 0.5, facing).unwrap()).unwrap();
            let (mut hits, mut misses) = (0, 0);
            for block in 0..100 {
                let mut origin = [[0.0; 8]; 3];
                let mut dir = [[0.0; 8]; 3];
                let mut start = [0u32; 8];
                let mut active = [false; 8];
                for l in 0..8 {
                    let k = (block * 8 + l) as f64;
                    let o = Vector3::new(7.0 * (0.37 * k).sin(), 7.0 * (0.23 * k).cos(), -2.0);
                    let d = Vector3::new(0.5 * (0.11 * k).sin(), 0.4, 1.0).normalize();
                    let ray = Ray::new(g(&o), g(&d));
                    let reference = s.bvh_cast(&ray, 10.0).map_or(0, |h| h.triangle);
                    start[l] = match (block + l) % 6 {
                        0..4 => reference,
                        4 => s.neighbours(reference)[l % s.neighbours(reference).len()],
                        _ => 0,
                    };
                    active[l] = (block + 2 * l) % 7 != 0;
                    for q in 0..3 {
                        origin[q][l] = o[q];
                        dir[q][l] = d[q];
                    }
                }
                let max_toi = if block % 4 == 3 { 1.5 } else { 6.0 };
                let (hit, toi, reversed) = s.first_steps(&origin, &dir, max_toi, &start, &active);
                for l in 0..8 {
                    let ray = Ray::new(
                        GVec::new(origin[0][l], origin[1][l], origin[2][l]),
                        GVec::new(dir[0][l], dir[1][l], dir[2][l]),
                    );
                    match s.step(start[l], &ray) {
                        Step::Hit {
                            toi: t,
                            reversed: r,
                        } if active[l] && t <= max_toi => {
                            assert!(hit[l], "block {block} lane {l}: the step hits");
                            assert_eq!(toi[l].to_bits(), t.to_bits(), "block {block} lane {l}");
                            assert_eq!(reversed[l], r, "block {block} lane {l}");
                            hits += 1;
                        }
                        _ => {
                            assert!(!hit[l], "block {block} lane {l}: no hit expected");
                            misses += 1;
                        }
                    }
                }
            }
            assert!(hits > 150 && misses > 150, "{hits} hits, {misses} misses");
        }
    }

    #[test]
    fn walk_hits_are_parrys_hits_to_the_bit() {
        // A spherical cap (R 20 mm, 0.5 mm elements) wound either way, rays tilted up to about
        // 30 deg from the axis, each started a few elements away from its target triangle. The
        // reference is parry's own BVH cast (its ray-triangle test): wherever the walk gives a
        // hit it must be the same triangle with the same time of impact and normal, bit for
        // bit, and from the BVH's own triangle the walk must not fail.
        for facing in [Facing::Outward, Facing::Inward] {
            let cap = test_cap();
            let s = FemoralSurface::new(&sphere_cap(&cap, 0.5, facing).unwrap()).unwrap();
            let mut compared = 0;
            for k in 0..400 {
                let (x, y) = (6.0 * (0.37 * k as f64).sin(), 6.0 * (0.23 * k as f64).cos());
                let tilt = Vector3::new(0.5 * (0.11 * k as f64).sin(), 0.4, 1.0).normalize();
                let ray = Ray::new(g(&Vector3::new(x, y, -2.0)), g(&tilt));
                let Some(reference) = s.mesh.cast_local_ray_and_get_normal(&ray, 6.0, false) else {
                    continue;
                };
                let t = reference.subshape;
                let same = |h: SurfaceHit| {
                    h.triangle == t
                        && h.toi.to_bits() == reference.time_of_impact.to_bits()
                        && na(reference.normal) == s.hit_normal(&h)
                };
                let own = s.walk(t, &ray, 6.0).expect("walk from the hit triangle");
                assert!(same(own), "ray {k}: {own:?} against {reference:?}");
                let neighbour = s.neighbours(t)[k % s.neighbours(t).len()];
                if let Some(h) = s.walk(neighbour, &ray, 6.0) {
                    assert!(
                        same(h),
                        "ray {k} from a neighbour: {h:?} against {reference:?}"
                    );
                    compared += 1;
                }
                // Beyond the segment's end there is no hit.
                assert!(s.walk(t, &ray, 0.5 * reference.time_of_impact).is_none());
            }
            assert!(compared > 300, "{compared} walks from a neighbour compared");
        }
    }
}
