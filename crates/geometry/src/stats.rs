//! Mesh statistics: counts, area, edge lengths, boundary, bounding box.

use crate::error::GeometryError;
use crate::mesh::TriMesh;

/// Summary statistics of a mesh (millimetres). Serialises with the keys of
/// `arthro mesh stats --json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshStats {
    /// Number of triangles.
    pub triangles: usize,
    /// Number of vertices.
    pub vertices: usize,
    /// Total surface area (mm^2).
    pub area_mm2: f64,
    /// Shortest edge (mm), over unique undirected edges.
    pub edge_min_mm: f64,
    /// Mean edge length (mm), each unique undirected edge counted once.
    pub edge_mean_mm: f64,
    /// Longest edge (mm).
    pub edge_max_mm: f64,
    /// Edges used by exactly one triangle (the rim of an open surface).
    pub boundary_edges: usize,
    /// Degenerate triangles skipped when the mesh was loaded (from the
    /// [`crate::stl::StlReport`]; 0 for a generated mesh).
    pub degenerate_skipped: usize,
    /// Triangles with a non-finite coordinate skipped when the mesh was loaded (0 unless it was
    /// read with [`crate::DefectPolicy::Skip`]).
    pub non_finite_skipped: usize,
    /// Duplicate triangles skipped when the mesh was loaded.
    pub duplicate_skipped: usize,
    /// Lower corner of the axis-aligned bounding box (mm).
    pub bbox_min_mm: [f64; 3],
    /// Upper corner of the axis-aligned bounding box (mm).
    pub bbox_max_mm: [f64; 3],
}

impl MeshStats {
    /// The statistics of `mesh`; `degenerate_skipped` is carried over from loading. Fails for
    /// a mesh without triangles, whose edge lengths and bounding box are undefined.
    pub fn of(mesh: &TriMesh, degenerate_skipped: usize) -> Result<Self, GeometryError> {
        Self::with_skipped(mesh, [degenerate_skipped, 0, 0])
    }

    /// The statistics of a mesh read from STL, with the triangles skipped on reading from its
    /// `report`. Fails for a mesh without triangles; when the file's triangles were all skipped,
    /// the message says how many of each kind.
    pub fn of_read(mesh: &TriMesh, report: &crate::StlReport) -> Result<Self, GeometryError> {
        if mesh.is_empty() && report.skipped() > 0 {
            return Err(GeometryError::InvalidMesh(format!(
                "no triangles left: all {} triangles of the file were skipped ({} degenerate, {} non-finite, {} duplicate), so statistics are undefined",
                report.triangles_in_file,
                report.degenerate_skipped,
                report.non_finite_skipped,
                report.duplicate_skipped
            )));
        }
        Self::with_skipped(
            mesh,
            [
                report.degenerate_skipped,
                report.non_finite_skipped,
                report.duplicate_skipped,
            ],
        )
    }

    fn with_skipped(mesh: &TriMesh, skipped: [usize; 3]) -> Result<Self, GeometryError> {
        let [degenerate_skipped, non_finite_skipped, duplicate_skipped] = skipped;
        if mesh.is_empty() {
            return Err(GeometryError::InvalidMesh(
                "no triangles: statistics are undefined".into(),
            ));
        }
        let edges = mesh.edge_use();
        let v = mesh.vertices();
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, 0.0f64, 0.0);
        let mut boundary = 0;
        for &([a, b], uses) in &edges {
            let l = (v[a as usize] - v[b as usize]).norm();
            lo = lo.min(l);
            hi = hi.max(l);
            sum += l;
            boundary += usize::from(uses == 1);
        }
        // Only vertices used by a triangle enter the box.
        let first = v[mesh.triangles()[0][0] as usize];
        let (bmin, bmax) = mesh
            .triangles()
            .iter()
            .flatten()
            .map(|&i| v[i as usize])
            .fold((first, first), |(a, b), p| (a.inf(&p), b.sup(&p)));
        Ok(Self {
            triangles: mesh.len(),
            vertices: v.len(),
            area_mm2: mesh.surface_area(),
            edge_min_mm: lo,
            edge_mean_mm: sum / edges.len() as f64,
            edge_max_mm: hi,
            boundary_edges: boundary,
            degenerate_skipped,
            non_finite_skipped,
            duplicate_skipped,
            bbox_min_mm: [bmin.x, bmin.y, bmin.z],
            bbox_max_mm: [bmax.x, bmax.y, bmax.z],
        })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};

    use super::*;
    use crate::primitives::{PlanePatch, plane_patch};

    #[test]
    fn stats_of_a_grid_match_its_closed_form() {
        // 4 x 2 mm patch at h = 1: 4 x 2 unit cells, each with two legs of 1 and a diagonal of
        // sqrt 2. Unique edges: 5 * 2 + 4 * 3 = 22 unit edges and 8 diagonals.
        let spec = PlanePatch {
            centre: Point3::new(0.0, 0.0, 5.0),
            normal: Vector3::z(),
            half_extents: [2.0, 1.0],
        };
        let m = plane_patch(&spec, 1.0).unwrap();
        let s = MeshStats::of(&m, 3).unwrap();
        assert_eq!((s.triangles, s.vertices), (16, 15));
        assert_eq!(s.area_mm2, 8.0);
        assert_eq!(s.edge_min_mm, 1.0);
        assert!((s.edge_max_mm - 2f64.sqrt()).abs() < 1e-15);
        let mean = (22.0 + 8.0 * 2f64.sqrt()) / 30.0;
        assert!((s.edge_mean_mm - mean).abs() < 1e-15);
        assert_eq!(s.boundary_edges, 12);
        assert_eq!(s.degenerate_skipped, 3);
        assert_eq!(s.bbox_min_mm, [-2.0, -1.0, 5.0]);
        assert_eq!(s.bbox_max_mm, [2.0, 1.0, 5.0]);
    }

    #[test]
    fn stats_of_an_empty_mesh_are_an_error() {
        let m = TriMesh::new(vec![], vec![]).unwrap();
        assert!(MeshStats::of(&m, 0).is_err());
    }
}
