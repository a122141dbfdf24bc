//! A convex hull whose large flat faces rest stably on other flat faces.
//!
//! parry 0.31 builds the contact manifold of two polyhedra from one "support face" of each,
//! keeping at most four vertices of a face: the FIRST four of its boundary
//! (`ConvexPolyhedron::local_support_feature`, a TODO there). A mesh hull's flat faces have
//! many vertices (the bundled bottle's bottom is a 128-gon, a palm is a rounded box), so a
//! bottle standing on the table was supported by a sliver of its rim and rocked over within
//! a second (measured: 10° in 2.5 s, while a box stood still). [`StableHull`] is the same
//! polyhedron with one change: a face of more than four vertices is represented by four of
//! them evenly spaced around its boundary (an inscribed quadrilateral, turned so that its
//! first corner is the one nearest the contact point when the caller gives it, as parry does
//! for a cylinder's cap), so the support spans the face; and a face is only the support
//! feature when it faces the contact normal within 10° ([`FACE_COS`]; else an edge or a
//! vertex, as parry's own feature query finds them). Its mass properties are those of its triangulated surface
//! (parry's for a polyhedron with many-vertex faces are off by several percent: the bundled
//! bottle's hull came out smaller than the bottle). Everything else (distances, rays,
//! support points) is the polyhedron's own.

use parry3d::bounding_volume::{Aabb, BoundingSphere};
use parry3d::mass_properties::MassProperties;
use parry3d::math::{Pose, Real, Vector};
use parry3d::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use parry3d::shape::{
    ConvexPolyhedron, FeatureId, PackedFeatureId, PolygonalFeature, PolygonalFeatureMap, Shape,
    ShapeType, SupportMap, TypedShape,
};

/// A convex polyhedron with stable support faces (see the module documentation).
#[derive(Clone, Debug)]
pub struct StableHull {
    inner: ConvexPolyhedron,
    /// A face is the support feature within this cosine of the direction ([`FACE_COS`]
    /// unless [`StableHull::for_contacts`] changed it).
    face_cos: f32,
    /// A face feature starts at its vertex deepest along the direction (else at the one
    /// nearest the contact point), so that a tilted face's deepest corner is a contact.
    deepest_first: bool,
}

/// A face is the support feature when its normal is within this angle's cosine of the
/// direction asked for (10°): a base tilted a little rests on the corner of its inscribed
/// quadrilateral below the table (the others lie above it), where one rim point only (the
/// feature parry finds within 1°) made a tilted bottle walk round its rim indefinitely.
pub const FACE_COS: f32 = 0.984_807_7;

/// Cell size of the vertex clustering before the hull is built, metres (see
/// [`StableHull::from_points`]).
pub const HULL_CELL_M: f32 = 0.0015;

/// How far outside a hull a point it was built from may lie after the thinning, metres.
pub const HULL_TOLERANCE_M: f32 = 0.0002;

/// How many times [`StableHull::from_points`] puts back the points outside its hull.
pub const HULL_REFITS: usize = 3;

impl StableHull {
    /// The convex hull of `points`, or `None` when it is degenerate (flat or empty).
    ///
    /// The points are first thinned: of the points in each cube of [`HULL_CELL_M`] only the
    /// one farthest from their common centroid is kept. A mesh of the bundled bottle's
    /// density (7,810 vertices, 1,664 on its hull) keeps a few hundred, and contact queries
    /// scan a hull's vertices, so this is most of the physics' speed; the hull moves inward
    /// by at most the sagitta between kept points (under 0.05 mm on a 31 mm radius).
    ///
    /// A point dropped by the thinning can lie outside the thinned hull by up to a cell's
    /// diagonal (measured: link and object vertices 2-4 mm out, which is how deep a link's
    /// mesh then sinks into the object's while the hulls only touch), so every point more
    /// than [`HULL_TOLERANCE_M`] outside is put back and the hull rebuilt, until none is (at
    /// most [`HULL_REFITS`] times).
    pub fn from_points(points: &[Vector]) -> Option<StableHull> {
        let mut kept = thin(points, HULL_CELL_M);
        let mut inner = ConvexPolyhedron::from_convex_hull(&kept)?;
        for _ in 0..HULL_REFITS {
            let outside: Vec<Vector> = points
                .iter()
                .copied()
                .filter(|p| outside_distance(&inner, *p) > HULL_TOLERANCE_M)
                .collect();
            if outside.is_empty() {
                break;
            }
            kept.extend(outside);
            inner = ConvexPolyhedron::from_convex_hull(&kept)?;
        }
        Some(StableHull {
            inner,
            face_cos: FACE_COS,
            deepest_first: false,
        })
    }

    /// The same hull with a face the support feature only within `face_deg` degrees of the
    /// contact normal, its deepest vertex first when `deepest_first` (a finger's rounded hull
    /// against a curved object: a face tilted by several degrees, four of whose vertices
    /// stood for it, left the deepest corner out of the manifold, and the solver let the
    /// link sink millimetres while its contact points read none).
    pub fn for_contacts(mut self, face_deg: f32, deepest_first: bool) -> StableHull {
        self.face_cos = face_deg.to_radians().cos();
        self.deepest_first = deepest_first;
        self
    }

    /// The polyhedron.
    pub fn polyhedron(&self) -> &ConvexPolyhedron {
        &self.inner
    }

    /// The hull's surface as triangles (each face fanned from its first vertex: the faces
    /// are convex), outward.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        let ids = self.inner.vertices_adj_to_face();
        for face in self.inner.faces() {
            let first = face.first_vertex_or_edge as usize;
            let n = face.num_vertices_or_edges as usize;
            for k in 1..n.saturating_sub(1) {
                out.push([ids[first], ids[first + k], ids[first + k + 1]]);
            }
        }
        out
    }

    /// The hull's volume, m³ (from [`StableHull::triangles`]: parry's own mass properties of
    /// a polyhedron with many-vertex faces come out several percent off).
    pub fn volume(&self) -> f32 {
        let p = self.inner.points();
        let six_v: f64 = self
            .triangles()
            .iter()
            .map(|t| {
                let (a, b, c) = (
                    p[t[0] as usize].as_dvec3(),
                    p[t[1] as usize].as_dvec3(),
                    p[t[2] as usize].as_dvec3(),
                );
                a.dot(b.cross(c))
            })
            .sum();
        (six_v / 6.0).abs() as f32
    }

    /// The support feature of the polyhedron towards `dir` as a polygonal feature of at most
    /// four vertices: the face most aligned with `dir` if within [`FACE_COS`], as four of its
    /// vertices evenly spaced around its boundary, the first the one nearest the contact
    /// point `hint` when given (see the module docs); else a vertex or an edge as parry finds
    /// them (a face tilted further against the contact normal would put its far corners deep
    /// below the contact).
    fn feature(&self, dir: Vector, hint: Option<Vector>, out: &mut PolygonalFeature) {
        let points = self.inner.points();
        let best = self.best_face(dir);
        if self.inner.faces()[best].normal.dot(dir) >= self.face_cos {
            self.face_feature(best, dir, hint, out);
            return;
        }
        match self.inner.support_feature_id_toward(dir) {
            FeatureId::Vertex(v) => {
                out.vertices[0] = points[v as usize];
                out.vids[0] = PackedFeatureId::vertex(v);
                out.eids[0] = PackedFeatureId::UNKNOWN;
                out.fid = PackedFeatureId::UNKNOWN;
                out.num_vertices = 1;
            }
            FeatureId::Edge(e) => {
                let edge = &self.inner.edges()[e as usize];
                for k in 0..2 {
                    out.vertices[k] = points[edge.vertices[k] as usize];
                    out.vids[k] = PackedFeatureId::vertex(edge.vertices[k]);
                    out.eids[k] = PackedFeatureId::edge(e);
                }
                out.fid = PackedFeatureId::UNKNOWN;
                out.num_vertices = 2;
            }
            FeatureId::Face(f) => self.face_feature(f as usize, dir, hint, out),
            FeatureId::Unknown => self.face_feature(self.best_face(dir), dir, hint, out),
        }
    }

    /// The face whose normal is most aligned with `dir`.
    fn best_face(&self, dir: Vector) -> usize {
        let faces = self.inner.faces();
        let mut best = 0;
        let mut best_dot = faces[0].normal.dot(dir);
        for (i, face) in faces.iter().enumerate().skip(1) {
            let d = face.normal.dot(dir);
            if d > best_dot {
                best = i;
                best_dot = d;
            }
        }
        best
    }

    /// Face `best` as at most four of its vertices (see [`StableHull::feature`]).
    fn face_feature(
        &self,
        best: usize,
        dir: Vector,
        hint: Option<Vector>,
        out: &mut PolygonalFeature,
    ) {
        let face = &self.inner.faces()[best];
        let first = face.first_vertex_or_edge as usize;
        let n = face.num_vertices_or_edges as usize;
        let vertices = &self.inner.vertices_adj_to_face()[first..first + n];
        let edges = &self.inner.edges_adj_to_face()[first..first + n];
        let points = self.inner.points();
        let count = n.min(4);
        let offset = match hint {
            _ if self.deepest_first && n > 4 => (0..n)
                .max_by(|&a, &b| {
                    let da = points[vertices[a] as usize].dot(dir);
                    let db = points[vertices[b] as usize].dot(dir);
                    da.total_cmp(&db)
                })
                .unwrap_or(0),
            Some(h) if n > 4 => (0..n)
                .min_by(|&a, &b| {
                    let da = points[vertices[a] as usize].distance_squared(h);
                    let db = points[vertices[b] as usize].distance_squared(h);
                    da.total_cmp(&db)
                })
                .unwrap_or(0),
            _ => 0,
        };
        for k in 0..count {
            let i = (offset + k * n / count) % n;
            out.vertices[k] = points[vertices[i] as usize];
            out.vids[k] = PackedFeatureId::vertex(vertices[i]);
            out.eids[k] = PackedFeatureId::edge(edges[i]);
        }
        out.fid = PackedFeatureId::face(best as u32);
        out.num_vertices = count;
    }
}

/// Of the points in each cube of side `cell`, the one farthest from the centroid of all
/// (ties: the first), in the order of their cubes' first appearance (deterministic).
/// How far `p` lies outside the face planes of `hull`, metres (the largest signed distance
/// to a face's plane: 0 or less inside; a lower bound of the distance outside).
pub fn outside_distance(hull: &ConvexPolyhedron, p: Vector) -> f32 {
    let ids = hull.vertices_adj_to_face();
    let points = hull.points();
    hull.faces()
        .iter()
        .map(|face| {
            let on = points[ids[face.first_vertex_or_edge as usize] as usize];
            face.normal.dot(p - on)
        })
        .fold(f32::NEG_INFINITY, f32::max)
}

fn thin(points: &[Vector], cell: f32) -> Vec<Vector> {
    if points.is_empty() {
        return Vec::new();
    }
    let centroid = points.iter().copied().sum::<Vector>() / points.len() as f32;
    let mut kept: Vec<Vector> = Vec::new();
    let mut index: std::collections::HashMap<[i64; 3], usize> = Default::default();
    for &p in points {
        let key = (p / cell).floor().as_i64vec3().to_array();
        match index.get(&key) {
            Some(&i) => {
                if p.distance_squared(centroid) > kept[i].distance_squared(centroid) {
                    kept[i] = p;
                }
            }
            None => {
                index.insert(key, kept.len());
                kept.push(p);
            }
        }
    }
    kept
}

impl PolygonalFeatureMap for StableHull {
    fn local_support_feature(&self, dir: Vector, out_feature: &mut PolygonalFeature) {
        self.feature(dir, None, out_feature);
    }

    fn local_support_feature_toward(
        &self,
        dir: Vector,
        hint: Vector,
        out_feature: &mut PolygonalFeature,
    ) {
        self.feature(dir, Some(hint), out_feature);
    }

    fn is_convex_polyhedron(&self) -> bool {
        true
    }
}

impl SupportMap for StableHull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        self.inner.local_support_point(dir)
    }
}

impl PointQuery for StableHull {
    fn project_local_point(&self, pt: Vector, solid: bool) -> PointProjection {
        self.inner.project_local_point(pt, solid)
    }

    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        self.inner.project_local_point_and_get_feature(pt)
    }
}

impl RayCast for StableHull {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        solid: bool,
    ) -> Option<RayIntersection> {
        self.inner
            .cast_local_ray_and_get_normal(ray, max_time_of_impact, solid)
    }
}

impl Shape for StableHull {
    fn compute_local_aabb(&self) -> Aabb {
        self.inner.compute_local_aabb()
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.inner.compute_local_bounding_sphere()
    }

    fn compute_aabb(&self, position: &Pose) -> Aabb {
        self.inner.compute_aabb(position)
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, scale: Vector, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        Some(Box::new(StableHull {
            inner: self.inner.clone().scaled(scale)?,
            ..self.clone()
        }))
    }

    fn mass_properties(&self, density: Real) -> MassProperties {
        MassProperties::from_trimesh(density, self.inner.points(), &self.triangles())
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.inner.ccd_thickness()
    }

    fn ccd_angular_thickness(&self) -> Real {
        self.inner.ccd_angular_thickness()
    }

    fn is_convex(&self) -> bool {
        true
    }

    fn as_support_map(&self) -> Option<&dyn SupportMap> {
        Some(self as &dyn SupportMap)
    }

    fn as_polygonal_feature_map(&self) -> Option<(&dyn PolygonalFeatureMap, Real)> {
        Some((self as &dyn PolygonalFeatureMap, 0.0))
    }

    fn feature_normal_at_point(
        &self,
        subshape: u32,
        feature: FeatureId,
        point: Vector,
    ) -> Option<Vector> {
        self.inner.feature_normal_at_point(subshape, feature, point)
    }
}
