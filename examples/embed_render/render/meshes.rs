//! The host's own vertex data: every hand link's mesh (in its link frame, tagged with its link
//! index so the vertex shader can pose it from the weigher's link-pose buffer) and the object
//! mesh (tagged [`OBJECT_TAG`], posed at the estimate). Smooth shading from the meshes'
//! angle-weighted vertex normals.

use inhand::hand::HandModel;
use inhand::mesh::TriMesh;
use inhand::object::ObjectModel;

/// The `link` value of object vertices (WGSL `OBJECT_TAG` in `shaders/scene.wgsl`).
pub const OBJECT_TAG: u32 = u32::MAX;

/// One vertex as `shaders/scene.wgsl` reads it (28 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position in the link (or object) frame, metres.
    pub position: [f32; 3],
    /// Unit normal in the same frame.
    pub normal: [f32; 3],
    /// Link index into the weigher's link-pose table, or [`OBJECT_TAG`].
    pub link: u32,
}

/// The vertex buffer layout of [`Vertex`].
pub const VERTEX_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<Vertex>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32],
};

/// Appends `mesh` tagged `link` to `vertices` and `indices`.
fn append(mesh: &TriMesh, link: u32, vertices: &mut Vec<Vertex>, indices: &mut Vec<u32>) {
    let base = vertices.len() as u32;
    let normals = mesh.pseudo_normals().vertex;
    vertices.extend(mesh.positions.iter().zip(&normals).map(|(p, n)| Vertex {
        position: p.to_array(),
        normal: n.normalize_or_zero().to_array(),
        link,
    }));
    indices.extend(mesh.triangles.iter().flatten().map(|&i| base + i));
}

/// The hand's links that have geometry: vertices and triangle indices.
pub fn hand_mesh(hand: &HandModel) -> (Vec<Vertex>, Vec<u32>) {
    let (mut vertices, mut indices) = (Vec::new(), Vec::new());
    for (link, data) in hand.links.iter().enumerate() {
        if let Some(geometry) = &data.geometry {
            append(&geometry.mesh, link as u32, &mut vertices, &mut indices);
        }
    }
    (vertices, indices)
}

/// The object: vertices and triangle indices.
pub fn object_mesh(object: &ObjectModel) -> (Vec<Vertex>, Vec<u32>) {
    let (mut vertices, mut indices) = (Vec::new(), Vec::new());
    append(&object.mesh, OBJECT_TAG, &mut vertices, &mut indices);
    (vertices, indices)
}
