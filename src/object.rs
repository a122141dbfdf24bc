//! The tracked object: a closed, outward triangle mesh and the facts derived from it.

use glam::Vec3;

use crate::mesh::{MeshReport, TriMesh};

/// An object to track: its welded mesh (object frame, metres) and derived facts.
#[derive(Clone, Debug)]
pub struct ObjectModel {
    /// File name or description.
    pub name: String,
    /// Welded, validated mesh: closed, consistently wound, outward.
    pub mesh: TriMesh,
    /// Topology report of `mesh`.
    pub report: MeshReport,
    /// Volume centroid, object frame: the point prediction twists are applied about.
    pub centroid: Vec3,
}

// Under construction (mesh helper): ObjectModel::load(path, scale) and ObjectModel::from_mesh(mesh).
