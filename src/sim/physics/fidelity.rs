//! How faithful a physics truth is to the tracker's model (issue 22), measured on the shapes
//! the TRACKER knows, not on the physics' colliders: the hand's link meshes and their surface
//! samples, the user's object mesh, each at its true pose of every recorded step.
//!
//! The tracker's model rests on one fact: the object cannot be where the links are. The
//! colliders' own penetration ([`super::PhysicsFacts::max_hand_penetration_mm`]) is no
//! measure of that (the colliders are convex hulls and a decomposition the tracker does not
//! know), so a run reports, beside it, in [`Fidelity`]:
//! - the mesh penetration: per step, the depth of the deepest link surface sample (the
//!   samples of the weighing scene's link sets, exactly those the tracker weighs) inside the
//!   object mesh, through the project's own signed distances ([`crate::distance`]): the
//!   truth's link pair distances, which the truth computes anyway, so this costs nothing;
//! - the object in a link: the deepest object mesh vertex inside a link mesh (a box corner
//!   pushed into a finger, which the link samples, 5 mm apart, can miss), through a signed
//!   distance structure of each link's own ([`LinkSolids`], built once per hand);
//! - tactile consistency: whether each pad fires when, and only when, its patch touches the
//!   object mesh ([`FALSE_FIRE_DISTANCE`], [`TOUCH_DISTANCE`]).
//!
//! A link mesh that is not a closed, outward solid without self-intersections (the
//! [`ObjectModel`] test) has no sound inside: its vertices' convex hull stands in for it
//! ([`LinkSolid::hull`]; it contains the link, so a depth through it is an upper bound), and
//! the report counts such links (`links_measured_by_hull`). The bundled hand's and the
//! Allegro's links are all solids.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use glam::Vec3;
use serde::Serialize;

use crate::distance::{box_distance_squared, DistanceField, PairDistance, SetKind};
use crate::hand::HandModel;
use crate::mesh::TriMesh;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::weigh::WeighScene;
use crate::Result;

/// A pad that fires while the nearest sample of its patch is farther than this from the
/// object mesh fires falsely, metres (1 mm: the threshold).
pub const FALSE_FIRE_DISTANCE: f32 = 1e-3;

/// A pad whose nearest patch sample is within this of the object mesh, or inside it, touches
/// it, metres (0.2 mm: a contact the pad must feel; the physics' contact softness and the
/// colliders' hulls put a pressed pad's samples a few tenths of a millimetre off the mesh,
/// and a pad not firing there is a touch missed).
pub const TOUCH_DISTANCE: f32 = 2e-4;

/// The cutoff a link's signed distance structure is built for, metres (its bounds grid
/// reaches a little beyond the link; the distances themselves are exact at any depth).
const LINK_FIELD_CUTOFF: f32 = 0.001;

/// The cell of a link's bounds grid, metres: coarse, so that the grids of a hand's links
/// build in milliseconds (the tracker's default, 64 nodes a side, takes about a second a
/// link); the grid only decides which vertices need an exact search (those within about
/// a cell of the link's surface).
const LINK_GRID_CELL: f32 = 0.004;

/// The fidelity figures of one physics run (see the module docs), millimetres and fractions.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Fidelity {
    /// 99th percentile (nearest rank) over the steps with at least one hand-object contact in
    /// the truth of the deepest link surface sample's depth inside the object mesh at the
    /// true pose, mm (0 where no sample is inside; 0 when no step has a contact).
    pub p99_mesh_penetration_mm: f32,
    /// Largest such depth over every step, mm.
    pub max_mesh_penetration_mm: f32,
    /// Deepest object mesh vertex (true pose) inside any link mesh (true link poses), mm.
    pub max_object_in_link_mm: f32,
    /// Links with geometry whose mesh is no solid, measured through their convex hull.
    pub links_measured_by_hull: usize,
    /// Of the (step, pad) pairs where a pad fires, the fraction whose nearest patch sample is
    /// farther than [`FALSE_FIRE_DISTANCE`] from the object mesh (0 when no pad fires).
    pub tactile_false_fire_fraction: f32,
    /// Of the (step, pad) pairs where a pad touches the mesh (nearest patch sample within
    /// [`TOUCH_DISTANCE`] or inside), the fraction where it does not fire (0 when none touches).
    pub tactile_missed_touch_fraction: f32,
    /// (step, pad) pairs where a pad fires.
    pub tactile_fire_steps: usize,
    /// (step, pad) pairs where a pad touches the mesh.
    pub tactile_touch_steps: usize,
}

/// A link's solid: the signed distance structure of its mesh (or of its convex hull), with
/// the bounding sphere and box that cull object vertices far from it (link frame).
#[derive(Clone, Debug)]
pub struct LinkSolid {
    /// Signed distances to the solid's surface (negative inside), link frame.
    pub field: DistanceField,
    /// The mesh was no solid and its convex hull stands in for it.
    pub hull: bool,
    centre: Vec3,
    radius: f32,
}

impl LinkSolid {
    /// The solid of `mesh`: the mesh itself when it is a closed, outward solid without
    /// self-intersections, else its vertices' convex hull; `None` when even the hull is
    /// degenerate (a flat or empty mesh).
    pub fn new(mesh: &TriMesh) -> Option<LinkSolid> {
        match ObjectModel::from_mesh(mesh.clone()) {
            Ok(solid) => LinkSolid::of(&solid, false),
            Err(_) => LinkSolid::of(&convex_hull(mesh)?, true),
        }
    }

    fn of(solid: &ObjectModel, hull: bool) -> Option<LinkSolid> {
        let field =
            DistanceField::build_with_cell(solid, LINK_FIELD_CUTOFF, Some(LINK_GRID_CELL)).ok()?;
        let centre = 0.5 * (field.aabb_min + field.aabb_max);
        let radius = 0.5 * (field.aabb_max - field.aabb_min).length();
        Some(LinkSolid {
            field,
            hull,
            centre,
            radius,
        })
    }

    /// Depth of `p` (link frame) inside the solid, metres (0 outside); a point that the
    /// bounds grid shows cannot be deeper than `deeper_than` (>= 0) is skipped unsearched
    /// (0).
    pub fn depth(&self, p: Vec3, deeper_than: f32) -> f32 {
        let (lo, _) = self.field.bounds(p);
        if lo >= -deeper_than {
            return 0.0;
        }
        (-self.field.signed_distance(p)).max(0.0)
    }
}

/// The convex hull of `mesh`'s vertices as an outward solid (`None` when degenerate).
fn convex_hull(mesh: &TriMesh) -> Option<ObjectModel> {
    let (positions, triangles) = parry3d::transformation::try_convex_hull(&mesh.positions).ok()?;
    let hull = TriMesh {
        name: format!("{} (convex hull)", mesh.name),
        positions,
        triangles,
    };
    ObjectModel::from_mesh(hull.clone()).ok().or_else(|| {
        // parry winds its hull counter-clockwise seen from outside; should a version wind it
        // the other way, the flipped hull is the outward one.
        let flipped = TriMesh {
            triangles: hull.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect(),
            ..hull
        };
        ObjectModel::from_mesh(flipped).ok()
    })
}

/// Every link's solid (`None` for a link without geometry), built once per hand.
#[derive(Clone, Debug)]
pub struct LinkSolids {
    /// By hand link index.
    pub links: Vec<Option<LinkSolid>>,
}

impl LinkSolids {
    /// The solids of `hand`'s links.
    pub fn new(hand: &HandModel) -> LinkSolids {
        LinkSolids {
            links: hand
                .links
                .iter()
                .map(|l| l.geometry.as_ref().and_then(|g| LinkSolid::new(&g.mesh)))
                .collect(),
        }
    }

    /// [`LinkSolids::new`], built once per set of link meshes in the process (every run of
    /// a simulation and every cell of an evaluation share them).
    pub fn cached(hand: &HandModel) -> Arc<LinkSolids> {
        static SOLIDS: OnceLock<Mutex<HashMap<u64, Arc<LinkSolids>>>> = OnceLock::new();
        let key = link_meshes_digest(hand);
        let solids = SOLIDS.get_or_init(Default::default);
        if let Some(s) = solids.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return s.clone();
        }
        let built = Arc::new(LinkSolids::new(hand));
        solids
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, built.clone());
        built
    }

    /// Links with geometry measured through their hull.
    pub fn hull_count(&self) -> usize {
        self.links.iter().flatten().filter(|s| s.hull).count()
    }
}

/// FNV-1a over the link meshes (positions and triangles, in link order).
fn link_meshes_digest(hand: &HandModel) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for link in &hand.links {
        eat(&[u8::from(link.geometry.is_some())]);
        if let Some(g) = &link.geometry {
            eat(&(g.mesh.positions.len() as u64).to_le_bytes());
            for p in &g.mesh.positions {
                for c in p.to_array() {
                    eat(&c.to_bits().to_le_bytes());
                }
            }
            for t in &g.mesh.triangles {
                for i in t {
                    eat(&i.to_le_bytes());
                }
            }
        }
    }
    h
}

/// The object mesh's vertices sorted by x (object frame), so that the vertices near a link
/// are a slice found by two binary searches.
#[derive(Clone, Debug)]
struct SortedVertices {
    points: Vec<Vec3>,
    aabb_min: Vec3,
    aabb_max: Vec3,
}

impl SortedVertices {
    fn new(object: &ObjectModel) -> SortedVertices {
        let mut points = object.mesh.positions.clone();
        points.sort_by(|a, b| a.x.total_cmp(&b.x));
        let aabb_min = points.iter().fold(Vec3::INFINITY, |m, p| m.min(*p));
        let aabb_max = points.iter().fold(Vec3::NEG_INFINITY, |m, p| m.max(*p));
        SortedVertices {
            points,
            aabb_min,
            aabb_max,
        }
    }

    /// The vertices within `radius` of `centre` along x.
    fn slab(&self, centre: Vec3, radius: f32) -> &[Vec3] {
        let lo = self.points.partition_point(|p| p.x < centre.x - radius);
        let hi = self.points.partition_point(|p| p.x <= centre.x + radius);
        &self.points[lo..hi.max(lo)]
    }
}

/// The deepest object vertex inside any link, metres (0 if none): `object_world` the object's
/// pose, `link_poses_world` every link's (hand link order).
fn deepest_object_vertex(
    solids: &LinkSolids,
    vertices: &SortedVertices,
    object_world: &Pose,
    link_poses_world: &[Pose],
) -> f32 {
    let world_to_object = object_world.inverse();
    let mut deepest = 0.0f32;
    for (solid, link_world) in solids.links.iter().zip(link_poses_world) {
        let Some(solid) = solid else { continue };
        let link_to_object = world_to_object * *link_world;
        let centre = link_to_object.transform_point(solid.centre);
        let r = solid.radius;
        if box_distance_squared(centre, vertices.aabb_min, vertices.aabb_max) > r * r {
            continue;
        }
        let object_to_link = link_to_object.inverse();
        for &v in vertices.slab(centre, r) {
            if v.distance_squared(centre) > r * r {
                continue;
            }
            deepest = deepest.max(solid.depth(object_to_link.transform_point(v), deepest));
        }
    }
    deepest
}

/// One recorded step, as [`FidelityMeter::step`] reads it.
#[derive(Clone, Copy, Debug)]
pub struct FidelityStep<'a> {
    /// The object's true pose.
    pub object_world: &'a Pose,
    /// Every link's true pose (hand link order).
    pub link_poses_world: &'a [Pose],
    /// The true pair distances of every set of the scene (scene order; sensor sets included:
    /// [`crate::sim::truth::TruthProbe::pairs`]).
    pub pairs: &'a [PairDistance],
    /// Each pad's reading in the truth, (sensor name, fires) (hand sensor order, the
    /// scene's sensor sets').
    pub tactile: &'a [(String, bool)],
    /// The truth has at least one hand-object contact at this step.
    pub in_contact: bool,
}

/// Accumulates [`Fidelity`] over a run's steps.
pub struct FidelityMeter {
    solids: Arc<LinkSolids>,
    vertices: SortedVertices,
    link_sets: Vec<usize>,
    sensor_sets: Vec<usize>,
    depth_max: f32,
    contact_depths: Vec<f32>,
    object_in_link: f32,
    fires: usize,
    false_fires: usize,
    touches: usize,
    missed: usize,
}

impl FidelityMeter {
    /// A meter for `object` in `hand`, whose pair distances are `scene`'s (the scene the
    /// tracker weighs).
    pub fn new(hand: &HandModel, object: &ObjectModel, scene: &WeighScene) -> FidelityMeter {
        let sets_of = |kind: SetKind| -> Vec<usize> {
            let sets = scene.sets.iter().enumerate();
            sets.filter(|(_, s)| s.kind == kind)
                .map(|(i, _)| i)
                .collect()
        };
        FidelityMeter {
            solids: LinkSolids::cached(hand),
            vertices: SortedVertices::new(object),
            link_sets: sets_of(SetKind::Link),
            sensor_sets: sets_of(SetKind::Sensor),
            depth_max: 0.0,
            contact_depths: Vec::new(),
            object_in_link: 0.0,
            fires: 0,
            false_fires: 0,
            touches: 0,
            missed: 0,
        }
    }

    /// Adds one step.
    ///
    /// # Errors
    /// When `pairs` does not have the scene's sets or `tactile` its sensors.
    pub fn step(&mut self, step: &FidelityStep) -> Result<()> {
        let sets = self.link_sets.len() + self.sensor_sets.len();
        if step.pairs.len() != sets || step.tactile.len() != self.sensor_sets.len() {
            return Err(crate::Error::invalid(
                "fidelity step",
                format!(
                    "{} pairs and {} pads given, the scene has {sets} sets and {} sensors",
                    step.pairs.len(),
                    step.tactile.len(),
                    self.sensor_sets.len()
                ),
            ));
        }
        let depth = self
            .link_sets
            .iter()
            .map(|&i| -step.pairs[i].distance)
            .fold(0.0, f32::max);
        self.depth_max = self.depth_max.max(depth);
        if step.in_contact {
            self.contact_depths.push(depth);
        }
        let inside = deepest_object_vertex(
            &self.solids,
            &self.vertices,
            step.object_world,
            step.link_poses_world,
        );
        self.object_in_link = self.object_in_link.max(inside);
        for (&set, &(_, fires)) in self.sensor_sets.iter().zip(step.tactile) {
            let d = step.pairs[set].distance;
            let touches = d <= TOUCH_DISTANCE;
            self.fires += usize::from(fires);
            self.false_fires += usize::from(fires && d > FALSE_FIRE_DISTANCE);
            self.touches += usize::from(touches);
            self.missed += usize::from(touches && !fires);
        }
        Ok(())
    }

    /// The figures of the steps added.
    pub fn finish(&self) -> Fidelity {
        let fraction = |n: usize, of: usize| if of == 0 { 0.0 } else { n as f32 / of as f32 };
        Fidelity {
            p99_mesh_penetration_mm: percentile(self.contact_depths.iter().copied(), 0.99) * 1e3,
            max_mesh_penetration_mm: self.depth_max * 1e3,
            max_object_in_link_mm: self.object_in_link * 1e3,
            links_measured_by_hull: self.solids.hull_count(),
            tactile_false_fire_fraction: fraction(self.false_fires, self.fires),
            tactile_missed_touch_fraction: fraction(self.missed, self.touches),
            tactile_fire_steps: self.fires,
            tactile_touch_steps: self.touches,
        }
    }
}

/// The `q` quantile of `values` (nearest rank; 0 when empty).
pub(crate) fn percentile(values: impl Iterator<Item = f32>, q: f32) -> f32 {
    let mut v: Vec<f32> = values.collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f32::total_cmp);
    let rank = ((q * v.len() as f32).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}
