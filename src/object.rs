//! The tracked object: a closed, outward triangle mesh and the facts derived from it.
//!
//! What a mesh must be to be tracked: closed, consistently wound and outward after welding;
//! free of self-intersections beyond [`MeshOptions::self_intersection_tolerance_m`] (a scan
//! that touches itself by a few micrometres is accepted with a warning); no piece thinner
//! than [`MIN_THICKNESS_M`] on average and no edge sharper than [`MIN_EDGE_ANGLE_RAD`], where
//! the backends' signed distances were measured to disagree (`docs/bad-input.md`).

use std::path::Path;

use glam::Vec3;

use crate::mesh::{MeshReport, SelfIntersection, TriMesh, DEFAULT_WELD_TOLERANCE};
use crate::{Error, Result};

/// How many open edges an error message lists by coordinates.
const OPEN_EDGES_LISTED: usize = 3;

/// Default [`MeshOptions::self_intersection_tolerance_m`]: 0.05 mm, well below the
/// millimetres of surface noise of a scan and the sensors' resolution.
pub const DEFAULT_SELF_INTERSECTION_TOLERANCE_M: f64 = 5e-5;

/// Largest accepted [`MeshOptions::self_intersection_tolerance_m`]: 1 mm (a crossing deeper
/// than that changes which side of the surface points are on at the scale of a grasp).
pub const MAX_SELF_INTERSECTION_TOLERANCE_M: f64 = 1e-3;

/// Thinnest accepted piece of an object, metres of mean thickness `2·V/A`
/// ([`TriMesh::thinnest_component`]): 5 µm, five times the weld tolerance. The crosscheck
/// of the backends agrees on a 5 µm slab; below it welding starts to merge a solid's two
/// sides.
pub const MIN_THICKNESS_M: f64 = 5e-6;

/// Sharpest accepted edge, radians between one triangle and the other folded back
/// ([`TriMesh::sharpest_edge`]): 1.5 mrad (0.086°). `inhand crosscheck` on sliver tetrahedra
/// of 10, 40 and 200 mm finds the GPU and fast CPU backends disagreeing with the parry
/// reference (by up to 125 mm) below 1.0 mrad at every size, and agreeing above: the
/// pseudo-normal of such an edge is lost to f32 rounding.
pub const MIN_EDGE_ANGLE_RAD: f64 = 1.5e-3;

/// How an object mesh is checked when it is loaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshOptions {
    /// A self-intersection whose crossing segment is at most this long and whose triangles
    /// reach at most this far behind each other's plane is accepted with a warning, metres
    /// (`--mesh-tolerance-mm`; 0: every self-intersection is refused).
    pub self_intersection_tolerance_m: f64,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            self_intersection_tolerance_m: DEFAULT_SELF_INTERSECTION_TOLERANCE_M,
        }
    }
}

impl MeshOptions {
    /// The options for a tolerance given in millimetres (`--mesh-tolerance-mm`).
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming `field` unless `mm` is finite and within
    /// 0..=[`MAX_SELF_INTERSECTION_TOLERANCE_M`].
    pub fn from_tolerance_mm(field: &str, mm: f64) -> Result<MeshOptions> {
        let max_mm = MAX_SELF_INTERSECTION_TOLERANCE_M * 1e3;
        if !(mm.is_finite() && (0.0..=max_mm).contains(&mm)) {
            return Err(Error::invalid(
                field,
                format!("{mm} mm: must be a finite tolerance in 0..={max_mm} mm"),
            ));
        }
        Ok(MeshOptions {
            self_intersection_tolerance_m: mm * 1e-3,
        })
    }
}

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
    /// The self-intersection accepted within [`MeshOptions::self_intersection_tolerance_m`]
    /// (the deepest; `accepted` is always true here), `None` when the surface has none.
    pub self_intersection: Option<SelfIntersection>,
}

impl ObjectModel {
    /// Loads an object mesh file (`.obj` or `.stl`, see [`TriMesh::load`]) scaled by `scale`,
    /// then [`ObjectModel::from_mesh`].
    ///
    /// # Errors
    /// Those of [`TriMesh::load`], and [`Error::MeshTopology`] if the welded mesh is not a
    /// closed, consistently wound, outward solid.
    pub fn load(path: &Path, scale: Vec3) -> Result<ObjectModel> {
        ObjectModel::load_with(path, scale, &MeshOptions::default())
    }

    /// [`ObjectModel::load`] with the checks of `options`.
    ///
    /// # Errors
    /// Those of [`ObjectModel::load`] and [`ObjectModel::from_mesh_with`].
    pub fn load_with(path: &Path, scale: Vec3, options: &MeshOptions) -> Result<ObjectModel> {
        ObjectModel::from_mesh_with(TriMesh::load(path, scale)?, options)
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
        ObjectModel::from_mesh_with(mesh, &MeshOptions::default())
    }

    /// [`ObjectModel::from_mesh`] with the checks of `options`: a self-intersection within
    /// the tolerance is accepted, written to stderr as a warning and kept in
    /// [`ObjectModel::self_intersection`]; then the mesh must be thick enough
    /// ([`check_thickness`]).
    ///
    /// # Errors
    /// Those of [`ObjectModel::from_mesh`]; [`Error::MeshTopology`] naming the two triangles,
    /// the depth and the segment length for a self-intersection beyond the tolerance, the
    /// piece or the edge for a solid too thin.
    pub fn from_mesh_with(mesh: TriMesh, options: &MeshOptions) -> Result<ObjectModel> {
        let welded = mesh.weld(DEFAULT_WELD_TOLERANCE);
        let (report, self_intersection) = checked_report(&welded, options);
        if !report.is_solid() {
            return Err(Error::MeshTopology {
                name: welded.name.clone(),
                reason: topology_reason(&welded, &report, self_intersection.as_ref(), options),
            });
        }
        check_thickness(&welded)?;
        if let Some(found) = &self_intersection {
            eprintln!(
                "warning: mesh {}: {}",
                welded.name,
                describe_self_intersection(found, options)
            );
        }
        Ok(ObjectModel {
            name: welded.name.clone(),
            centroid: welded.volume_centroid(),
            mesh: welded,
            report,
            self_intersection,
        })
    }
}

/// The topology report of a welded mesh with its self-intersection measured at `options`'
/// tolerance: `report.self_intersection` holds a refused pair only (so that
/// [`MeshReport::is_solid`] tells whether the mesh is usable), the second value what was
/// found, accepted or not.
pub fn checked_report(
    welded: &TriMesh,
    options: &MeshOptions,
) -> (MeshReport, Option<SelfIntersection>) {
    let mut report = welded.validate_topology();
    let mut found = None;
    if report.closed() && report.inconsistent_edges == 0 {
        found = welded.self_intersection(options.self_intersection_tolerance_m);
        report.self_intersection = found.filter(|s| !s.accepted).map(|s| s.triangles);
    }
    (report, found)
}

/// Refuses a welded mesh with a piece thinner than [`MIN_THICKNESS_M`] on average or an edge
/// sharper than [`MIN_EDGE_ANGLE_RAD`].
///
/// Mean thickness per edge-connected piece (`2·V/A`) and not a local measure, so that no
/// ordinary object can trip it: a 2 mm cup wall gives about 2 mm, a sheet of paper 0.1 mm, and
/// a scan's local defects move a piece's mean by nothing. The edge rule is local, as the
/// failure it prevents is: it names the edge.
///
/// # Errors
/// [`Error::MeshTopology`] naming the mesh, the piece (a vertex, its triangles, its thickness,
/// volume and area) or the edge (its corners and angle).
pub fn check_thickness(welded: &TriMesh) -> Result<()> {
    let refuse = |reason: String| {
        Err(Error::MeshTopology {
            name: welded.name.clone(),
            reason,
        })
    };
    if let Some(thin) = welded.thinnest_component() {
        if thin.thickness_m < MIN_THICKNESS_M {
            let p = welded.positions[thin.vertex as usize];
            return refuse(format!(
                "a solid too thin to weigh: the piece of {} triangles at vertex {} ({:.4}, \
                 {:.4}, {:.4}) m is {:.3} µm thick on average (2·volume/area: {:.3e} m³ over \
                 {:.3e} m²), under the {:.0} µm the backends' signed distances agree on",
                thin.triangles,
                thin.vertex,
                p.x,
                p.y,
                p.z,
                thin.thickness_m * 1e6,
                thin.volume_m3,
                thin.area_m2,
                MIN_THICKNESS_M * 1e6
            ));
        }
    }
    if let Some(sharp) = welded.sharpest_edge() {
        if sharp.angle_rad < MIN_EDGE_ANGLE_RAD {
            let [a, b] = sharp.edge.map(|v| welded.positions[v as usize]);
            return refuse(format!(
                "a solid too thin to weigh: its triangles meet at {:.3} mrad ({:.4}°) along \
                 the edge ({:.4}, {:.4}, {:.4})-({:.4}, {:.4}, {:.4}) m (vertices {} and {}), \
                 a knife edge sharper than the {:.1} mrad the backends' signed distances agree \
                 on (the surface is thinner than {:.1e} of the distance from that edge)",
                sharp.angle_rad * 1e3,
                sharp.angle_rad.to_degrees(),
                a.x,
                a.y,
                a.z,
                b.x,
                b.y,
                b.z,
                sharp.edge[0],
                sharp.edge[1],
                MIN_EDGE_ANGLE_RAD * 1e3,
                sharp.angle_rad
            ));
        }
    }
    Ok(())
}

/// One line about a self-intersection: the triangles, the depth and segment in µm, and
/// whether the tolerance accepts it.
pub fn describe_self_intersection(found: &SelfIntersection, options: &MeshOptions) -> String {
    let [a, b] = found.triangles;
    let segment = found.segment_m.map_or(
        "no crossing line (coplanar, folded or repeated)".to_string(),
        |l| format!("a {:.1} µm segment", l * 1e6),
    );
    let tolerance_um = options.self_intersection_tolerance_m * 1e6;
    if found.accepted {
        format!(
            "the surface touches itself within the {tolerance_um:.1} µm tolerance \
             (--mesh-tolerance-mm): triangles {a} and {b} cross {:.1} µm deep along {segment} \
             ({} intersecting pairs, the deepest named); accepted",
            found.depth_m * 1e6,
            found.pairs
        )
    } else {
        format!(
            "they cross {:.1} µm deep along {segment}, beyond the {tolerance_um:.1} µm \
             tolerance (--mesh-tolerance-mm; {} intersecting pairs)",
            found.depth_m * 1e6,
            found.pairs
        )
    }
}

/// Why a welded mesh is not solid, for [`Error::MeshTopology`].
fn topology_reason(
    welded: &TriMesh,
    report: &MeshReport,
    found: Option<&SelfIntersection>,
    options: &MeshOptions,
) -> String {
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
        let measure = found.map_or(String::new(), |f| {
            format!("; {}", describe_self_intersection(f, options))
        });
        return format!(
            "the surface intersects itself: triangles {a} [{}] and {b} [{}] (welded mesh, m) \
             cross, overlap or are folded onto each other, so signed distances would be wrong\
             {measure}",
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
        reason.push_str(&describe_holes(welded, &open));
    }
    reason
}

/// The holes the open edges bound, for an error message: how many, and the first as a loop of
/// edges around its centre with its width.
fn describe_holes(welded: &TriMesh, open: &[[u32; 2]]) -> String {
    let loops = hole_loops(open);
    let Some(first) = loops.first() else {
        return String::new();
    };
    let points: Vec<Vec3> = first
        .iter()
        .map(|&v| welded.positions[v as usize])
        .collect();
    let centre = points.iter().copied().sum::<Vec3>() / points.len() as f32;
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    format!(
        "; {} hole{}: the first is bounded by {} edges around ({:.4}, {:.4}, {:.4}) m, {:.2} mm \
         across (vertices {})",
        loops.len(),
        if loops.len() == 1 { "" } else { "s" },
        first.len(),
        centre.x,
        centre.y,
        centre.z,
        (hi - lo).length() * 1e3,
        first
            .iter()
            .take(8)
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ")
            + if first.len() > 8 { ", ..." } else { "" }
    )
}

/// The open edges (directed as their triangle runs them) chained into boundary loops, each
/// as its vertices in order; loops sorted by their smallest vertex. An edge that cannot be
/// chained (a vertex where several holes meet) starts a loop of its own.
fn hole_loops(open: &[[u32; 2]]) -> Vec<Vec<u32>> {
    let mut next: std::collections::HashMap<u32, Vec<u32>> = std::collections::HashMap::new();
    for &[a, b] in open {
        next.entry(a).or_default().push(b);
    }
    let mut loops = Vec::new();
    for &[start, _] in open {
        let mut vertices = Vec::new();
        let mut at = start;
        while let Some(to) = next.get_mut(&at).and_then(Vec::pop) {
            vertices.push(at);
            at = to;
            if at == start {
                break;
            }
        }
        if !vertices.is_empty() {
            loops.push(vertices);
        }
    }
    loops.sort_by_key(|l| l.iter().copied().min());
    loops
}
