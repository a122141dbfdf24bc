//! Triangle meshes: loading (OBJ, STL), welding, validation, pseudo-normals, surface sampling
//! and primitive solids.
//!
//! The implementations live in small files, one job each: `load` (dispatch by extension and
//! the checks every format shares), `load_obj`, `polygon` (ear clipping of OBJ faces),
//! `load_stl`, `format_error` (the error the parsers share, below `load`), `weld`, `validate`, `intersect` (self-intersections through a BVH),
//! `normals`, `sample`, `geometry` (bounds, area, volume, transforms), `primitives` and
//! `write`.

use glam::Vec3;

mod format_error;
mod geometry;
mod intersect;
mod load;
mod load_obj;
mod load_stl;
mod normals;
mod polygon;
mod primitives;
mod sample;
mod validate;
mod weld;
mod write;

pub use intersect::{SelfIntersection, SELF_INTERSECTION_RELATIVE};
pub use polygon::FACE_PLANARITY_RELATIVE;
pub use validate::{SharpEdge, Thickness};

/// An indexed triangle mesh in its own frame, metres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Where the mesh came from (file path or a description such as "box 0.1x0.1x0.1").
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Default vertex weld tolerance, metres (1 µm).
///
/// Enough for the Allegro visual meshes, whose texture-seam copies of a vertex are bit-identical,
/// and far below the size of any real feature.
pub const DEFAULT_WELD_TOLERANCE: f32 = 1e-6;

/// Topology and orientation facts about a mesh (see [`TriMesh::validate`]).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct MeshReport {
    /// Triangle count.
    pub triangles: usize,
    /// Vertex count.
    pub vertices: usize,
    /// Edges used by exactly one triangle.
    pub open_edges: usize,
    /// Edges used by three or more triangles.
    pub non_manifold_edges: usize,
    /// Edges whose two triangles traverse them in the same direction (inconsistent winding).
    pub inconsistent_edges: usize,
    /// Triangles of (near) zero area; tolerated.
    pub zero_area_triangles: usize,
    /// Signed volume in m³ (positive: outward normals).
    pub signed_volume: f64,
    /// The first two triangles (indices) that intersect each other other than along shared
    /// corners and edges ([`TriMesh::find_self_intersection`]); `None` when none do, or when
    /// [`TriMesh::validate_topology`] made the report.
    pub self_intersection: Option<[usize; 2]>,
}

impl MeshReport {
    /// At least one triangle, no open and no non-manifold edges.
    pub fn closed(&self) -> bool {
        self.triangles > 0 && self.open_edges == 0 && self.non_manifold_edges == 0
    }
    /// Closed, consistently wound, outward and free of self-intersections: usable for signed
    /// distances.
    pub fn is_solid(&self) -> bool {
        self.closed()
            && self.inconsistent_edges == 0
            && self.signed_volume > 0.0
            && self.self_intersection.is_none()
    }
}

/// Angle-weighted pseudo-normals (Bærentzen & Aanæs) of every feature of a mesh.
#[derive(Clone, Debug, Default)]
pub struct PseudoNormals {
    /// Unit face normal per triangle (zero for a zero-area triangle).
    pub face: Vec<Vec3>,
    /// Per triangle, the pseudo-normals of its edges ab, bc, ca (normalised sum of the
    /// adjacent face normals).
    pub edge: Vec<[Vec3; 3]>,
    /// Angle-weighted pseudo-normal per vertex.
    pub vertex: Vec<Vec3>,
}
