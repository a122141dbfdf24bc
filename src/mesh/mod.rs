//! Triangle meshes: loading (OBJ, STL), welding, validation, pseudo-normals, surface sampling
//! and primitive solids.

use glam::Vec3;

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
