//! The insert as an elastic foundation: one independent spring per surface triangle.

use arthro_geometry::TriMesh;
use nalgebra::Vector3;

use crate::ContactError;

/// The same type as `arthro_geometry::Compartment` (re-exported, not a second one).
pub use arthro_geometry::Compartment;

/// The layer thickness under each element.
#[derive(Debug, Clone, PartialEq)]
pub enum Thickness {
    /// The same thickness (mm) under every element.
    Uniform(f64),
    /// One thickness (mm) per insert triangle, in triangle order.
    PerElement(Vec<f64>),
}

/// The insert layer: per element (insert triangle) its centroid, unit normal pointing toward the
/// femur, area, layer thickness and compartment, all in the tibial frame (mm, mm^2).
///
/// Stored as a structure of arrays so that the contact pass streams each quantity once.
/// The normals follow the insert mesh's winding; orient them toward the femur with
/// [`InsertLayer::orient_toward`] (or build the mesh with that winding).
///
/// ```
/// use arthro_contact::{Compartment, InsertLayer, Thickness};
/// use arthro_geometry::{PlanePatch, primitives::plane_patch};
/// use nalgebra::{Point3, Vector3};
///
/// let mesh = plane_patch(
///     &PlanePatch { centre: Point3::origin(), normal: Vector3::z(), half_extents: [20.0, 10.0] },
///     1.0,
/// )
/// .unwrap();
/// let layer = InsertLayer::new(&mesh, Thickness::Uniform(6.0)).unwrap();
/// assert_eq!(layer.len(), mesh.len());
/// assert!((layer.total_area() - 800.0).abs() < 1e-9);
/// assert_eq!(layer.compartment(0), Compartment::Medial); // the first cell lies at x < 0
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct InsertLayer {
    pub(crate) centroids: Vec<Vector3<f64>>,
    pub(crate) normals: Vec<Vector3<f64>>,
    pub(crate) areas: Vec<f64>,
    pub(crate) thickness: Vec<f64>,
    pub(crate) lateral: Vec<bool>,
    /// Per element, its edge-connected component (elements sharing an edge with a neighbour).
    component: Vec<u32>,
    /// Per element, whether its winding is opposite to its component's first element once the
    /// component is made consistent (neighbours traverse a shared edge in opposite directions).
    rewind: Vec<bool>,
    /// Shared edges across which no consistent winding exists (a non-orientable surface).
    conflicts: usize,
}

/// What [`InsertLayer::orient_toward`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Orientation {
    /// Elements whose normal was reversed.
    pub flipped: usize,
    /// Elements that were wound against the rest of their piece of mesh (by area) and were
    /// turned to agree with it: inconsistent winding, whose springs would otherwise pull on the
    /// femur.
    pub rewound: usize,
    /// Shared edges across which the winding cannot be made consistent (a non-orientable
    /// surface); 0 for a usable insert.
    pub conflicts: usize,
}

/// Per triangle its edge-connected component and whether it must be reversed to agree with
/// the component's first triangle, and the number of conflicting edges.
fn winding_components(triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<bool>, usize) {
    let n = triangles.len();
    // One (undirected edge, triangle, forward) record per directed edge use, sorted by edge.
    let mut uses: Vec<(u64, u32, bool)> = Vec::with_capacity(3 * n);
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
            uses.push((key, t as u32, a < b));
        }
    }
    uses.sort_unstable();
    // Manifold edges (two uses) link two triangles; `same` when both run the edge the same way.
    let mut links: Vec<Vec<(u32, bool)>> = vec![Vec::new(); n];
    for group in uses.chunk_by(|x, y| x.0 == y.0) {
        if let [(_, t, f), (_, u, g)] = group
            && t != u
        {
            links[*t as usize].push((*u, f == g));
            links[*u as usize].push((*t, f == g));
        }
    }
    let mut component = vec![u32::MAX; n];
    let mut rewind = vec![false; n];
    let mut conflicts = 0;
    let mut stack = Vec::new();
    let mut next = 0u32;
    for root in 0..n {
        if component[root] != u32::MAX {
            continue;
        }
        component[root] = next;
        stack.push(root);
        while let Some(t) = stack.pop() {
            for &(u, same) in &links[t] {
                let want = rewind[t] ^ same;
                let u = u as usize;
                if component[u] == u32::MAX {
                    component[u] = next;
                    rewind[u] = want;
                    stack.push(u);
                } else if rewind[u] != want {
                    conflicts += 1;
                }
            }
        }
        next += 1;
    }
    // Each conflicting edge was seen from both sides.
    (component, rewind, conflicts / 2)
}

impl InsertLayer {
    /// Builds the layer from the insert's bearing-surface mesh (tibial frame, mm). Compartments
    /// default to the sagittal-plane split: medial for `x < 0` (right knee), lateral otherwise.
    ///
    /// # Errors
    /// [`ContactError::InvalidMesh`] for an empty mesh, a zero-area triangle or a per-element
    /// thickness list of the wrong length; [`ContactError::InvalidParameter`] for a thickness
    /// that is not finite and > 0.
    pub fn new(mesh: &TriMesh, thickness: Thickness) -> Result<Self, ContactError> {
        let n = mesh.len();
        if n == 0 {
            return Err(ContactError::InvalidMesh(
                "the insert mesh has no triangles".into(),
            ));
        }
        let thickness = match thickness {
            Thickness::Uniform(h) => {
                check_thickness(0, h)?;
                vec![h; n]
            }
            Thickness::PerElement(v) => {
                if v.len() != n {
                    return Err(ContactError::InvalidMesh(format!(
                        "{} thicknesses given for {n} insert triangles",
                        v.len()
                    )));
                }
                for (i, &h) in v.iter().enumerate() {
                    check_thickness(i, h)?;
                }
                v
            }
        };
        let mut centroids = Vec::with_capacity(n);
        let mut normals = Vec::with_capacity(n);
        let mut areas = Vec::with_capacity(n);
        for t in 0..n {
            let normal = mesh.normal(t).ok_or_else(|| {
                ContactError::InvalidMesh(format!("insert triangle {t} has zero area"))
            })?;
            centroids.push(mesh.centroid(t).coords);
            normals.push(normal);
            areas.push(mesh.area(t));
        }
        let lateral = centroids.iter().map(|c| c.x >= 0.0).collect();
        let (component, rewind, conflicts) = winding_components(mesh.triangles());
        Ok(Self {
            centroids,
            normals,
            areas,
            thickness,
            lateral,
            component,
            rewind,
            conflicts,
        })
    }

    /// Replaces the compartments by explicit tags, one per insert triangle.
    ///
    /// # Errors
    /// [`ContactError::InvalidMesh`] when the number of tags differs from the number of elements.
    pub fn with_compartments(mut self, tags: &[Compartment]) -> Result<Self, ContactError> {
        if tags.len() != self.len() {
            return Err(ContactError::InvalidMesh(format!(
                "{} compartment tags given for {} insert triangles",
                tags.len(),
                self.len()
            )));
        }
        self.lateral = tags.iter().map(|&t| t == Compartment::Lateral).collect();
        Ok(self)
    }

    /// Orients every normal toward `direction` (tibial frame; for an insert under the femur,
    /// `+z`), per edge-connected piece of the mesh: first each element's winding is made
    /// consistent with its neighbours' (neighbours run a shared edge in opposite directions),
    /// then each piece is flipped as a whole if its area-weighted mean normal points away from
    /// `direction`. So a mesh with a few triangles wound the wrong way gets them turned, and no
    /// element's spring pulls on the femur. Returns what was changed.
    pub fn orient_toward(&mut self, direction: &Vector3<f64>) -> Orientation {
        let pieces = self
            .component
            .iter()
            .map(|&c| c as usize + 1)
            .max()
            .unwrap_or(0);
        let mut mean = vec![Vector3::zeros(); pieces];
        for i in 0..self.len() {
            let n = if self.rewind[i] {
                -self.normals[i]
            } else {
                self.normals[i]
            };
            mean[self.component[i] as usize] += n * self.areas[i];
        }
        let piece_flip: Vec<bool> = mean.iter().map(|m| m.dot(direction) < 0.0).collect();
        let mut out = Orientation {
            conflicts: self.conflicts,
            ..Orientation::default()
        };
        // Rewound elements are the minority of their piece once it is oriented: those whose
        // final flip differs from the piece's majority.
        let mut flipped_area = vec![0.0f64; pieces];
        let mut piece_area = vec![0.0f64; pieces];
        for i in 0..self.len() {
            let c = self.component[i] as usize;
            let flip = self.rewind[i] ^ piece_flip[c];
            piece_area[c] += self.areas[i];
            if flip {
                flipped_area[c] += self.areas[i];
                self.normals[i] = -self.normals[i];
                out.flipped += 1;
            }
        }
        for i in 0..self.len() {
            let c = self.component[i] as usize;
            let flip = self.rewind[i] ^ piece_flip[c];
            let majority_flipped = 2.0 * flipped_area[c] > piece_area[c];
            out.rewound += usize::from(flip != majority_flipped);
        }
        out
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.areas.len()
    }

    /// Whether the layer has no elements (never true for a constructed layer).
    pub fn is_empty(&self) -> bool {
        self.areas.is_empty()
    }

    /// Centroid of element `i` (mm, tibial frame).
    pub fn centroid(&self, i: usize) -> Vector3<f64> {
        self.centroids[i]
    }

    /// Unit normal of element `i`, toward the femur once oriented (tibial frame).
    pub fn normal(&self, i: usize) -> Vector3<f64> {
        self.normals[i]
    }

    /// Area of element `i` (mm^2).
    pub fn area(&self, i: usize) -> f64 {
        self.areas[i]
    }

    /// Layer thickness under element `i` (mm).
    pub fn thickness(&self, i: usize) -> f64 {
        self.thickness[i]
    }

    /// Compartment of element `i`.
    pub fn compartment(&self, i: usize) -> Compartment {
        if self.lateral[i] {
            Compartment::Lateral
        } else {
            Compartment::Medial
        }
    }

    /// Total area of the layer (mm^2).
    pub fn total_area(&self) -> f64 {
        self.areas.iter().sum()
    }

    /// Heap memory of the element arrays (bytes).
    pub fn memory_bytes(&self) -> usize {
        self.len() * (2 * std::mem::size_of::<Vector3<f64>>() + 2 * 8 + 4 + 2)
    }
}

fn check_thickness(i: usize, h: f64) -> Result<(), ContactError> {
    if h > 0.0 && h <= 500.0 {
        Ok(())
    } else {
        Err(ContactError::param(
            "thickness",
            format!("must lie in (0, 500] mm, got {h} at element {i}"),
        ))
    }
}
