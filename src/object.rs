//! The tracked object: a closed, outward triangle mesh and the facts derived from it.

use std::path::Path;

use glam::Vec3;

use crate::mesh::{MeshReport, TriMesh, DEFAULT_WELD_TOLERANCE};
use crate::{Error, Result};

/// How many open edges an error message lists by coordinates.
const OPEN_EDGES_LISTED: usize = 3;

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

impl ObjectModel {
    /// Loads an object mesh file (`.obj` or `.stl`, see [`TriMesh::load`]) scaled by `scale`,
    /// then [`ObjectModel::from_mesh`].
    ///
    /// # Errors
    /// Those of [`TriMesh::load`], and [`Error::MeshTopology`] if the welded mesh is not a
    /// closed, consistently wound, outward solid.
    pub fn load(path: &Path, scale: Vec3) -> Result<ObjectModel> {
        ObjectModel::from_mesh(TriMesh::load(path, scale)?)
    }

    /// Welds `mesh` at [`DEFAULT_WELD_TOLERANCE`] (collapsed triangles are dropped, zero-area
    /// ones tolerated), validates it and computes its volume centroid.
    ///
    /// # Errors
    /// [`Error::MeshTopology`] naming the mesh unless the welded mesh is solid
    /// ([`MeshReport::is_solid`]): the message gives the open, non-manifold and inconsistent
    /// edge counts and the coordinates of a few open edges, names two triangles that
    /// intersect (with their corners), or says the mesh is inward.
    pub fn from_mesh(mesh: TriMesh) -> Result<ObjectModel> {
        let welded = mesh.weld(DEFAULT_WELD_TOLERANCE);
        let report = welded.validate();
        if !report.is_solid() {
            return Err(Error::MeshTopology {
                name: welded.name.clone(),
                reason: topology_reason(&welded, &report),
            });
        }
        Ok(ObjectModel {
            name: welded.name.clone(),
            centroid: welded.volume_centroid(),
            mesh: welded,
            report,
        })
    }
}

/// Why a welded mesh is not solid, for [`Error::MeshTopology`].
fn topology_reason(welded: &TriMesh, report: &MeshReport) -> String {
    if welded.triangles.is_empty() {
        return "no triangles left after welding: nothing to track".into();
    }
    if let Some([a, b]) = report.self_intersection {
        let corners = |t: usize| {
            let c = welded.triangles[t].map(|i| {
                let p = welded.positions[i as usize];
                format!("({:.4}, {:.4}, {:.4})", p.x, p.y, p.z)
            });
            c.join(" ")
        };
        return format!(
            "the surface intersects itself: triangles {a} [{}] and {b} [{}] (welded mesh, m) \
             cross, overlap or are folded onto each other, so signed distances would be wrong",
            corners(a),
            corners(b)
        );
    }
    if report.closed() && report.inconsistent_edges == 0 {
        return format!(
            "inward (signed volume {:.3e} m³ < 0): flip the winding (or it encloses no volume)",
            report.signed_volume
        );
    }
    let mut reason = format!(
        "not a closed, consistently wound surface after welding at {DEFAULT_WELD_TOLERANCE} m: \
         {} open, {} non-manifold, {} inconsistent edges",
        report.open_edges, report.non_manifold_edges, report.inconsistent_edges
    );
    let open = welded.open_edges();
    if !open.is_empty() {
        let listed: Vec<String> = open
            .iter()
            .take(OPEN_EDGES_LISTED)
            .map(|&[a, b]| {
                let (pa, pb) = (welded.positions[a as usize], welded.positions[b as usize]);
                format!(
                    "({:.4}, {:.4}, {:.4})-({:.4}, {:.4}, {:.4})",
                    pa.x, pa.y, pa.z, pb.x, pb.y, pb.z
                )
            })
            .collect();
        reason.push_str(&format!("; open edges (m) include {}", listed.join(", ")));
    }
    reason
}
