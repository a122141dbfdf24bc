//! The simulated world: gravity along −z, a fixed table whose top is the plane z = 0, the
//! object as a dynamic body (one collider against the hand, its hull against the table, see
//! [`super::object_body`]), the hand as a multibody; one [`SimWorld::step`] per physics step,
//! and the contacts read from rapier's contact graph afterwards.

use glam::Vec3;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, InteractionGroups, InteractionTestMode, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle,
};

use super::config::PhysicsConfig;
use super::hand_body::{
    from_rapier, to_rapier, HandBody, HAND_GROUP, OBJECT_GROUP, OBJECT_ON_TABLE_GROUP, TABLE_GROUP,
};
use super::object_body::ObjectBody;
use crate::hand::HandModel;
use crate::pose::Pose;
use crate::Result;

/// Half extents of the table, metres (its top at z = 0, centred under the object's start).
pub const TABLE_HALF_EXTENTS: Vec3 = Vec3::new(0.6, 0.6, 0.05);

/// Standard gravity, m/s².
pub const GRAVITY: f32 = 9.81;

/// One contact point between a hand link and the object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkContact {
    /// The URDF link.
    pub link: usize,
    /// The contact point on the link, link frame, metres.
    pub point_link: Vec3,
    /// Normal force, N.
    pub force: f32,
    /// Penetration depth of the colliders there, metres (0 when apart).
    pub penetration: f32,
}

/// The object's contacts after a physics step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contacts {
    /// Contact points with the hand that carry force.
    pub hand: Vec<LinkContact>,
    /// Total normal force of the table on the object, N.
    pub table_force: f32,
    /// Deepest penetration of the object into the table, metres.
    pub table_penetration: f32,
}

/// The world of one physics run.
pub struct SimWorld {
    /// Rapier's state.
    pub world: PhysicsWorld,
    /// The hand.
    pub hand: HandBody,
    /// The object body (its frame is the object frame).
    pub object: RigidBodyHandle,
    object_collider: ColliderHandle,
    object_table_collider: ColliderHandle,
    table_collider: ColliderHandle,
    /// Physics step, seconds.
    pub dt: f32,
    rolling_damping: f32,
}

/// `mass` with its mass and inertia times `factor` (the same shape, denser or lighter).
fn scaled_mass(
    mass: &parry3d::mass_properties::MassProperties,
    factor: f32,
) -> parry3d::mass_properties::MassProperties {
    let mut scaled = *mass;
    scaled.set_mass(mass.mass() * factor, true);
    scaled
}

impl SimWorld {
    /// A world with the table, `object` at `object_world` (at rest) and `hand` with its palm
    /// at `palm_world` and its joints at `q`; the object's mass (and inertia) times
    /// `mass_factor`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        hand: &HandModel,
        object: &ObjectBody,
        object_world: &Pose,
        palm_world: &Pose,
        q: &[f32],
        config: &PhysicsConfig,
        mass_factor: f32,
    ) -> Result<SimWorld> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, 0.0, -GRAVITY);
        let params = &mut world.integration_parameters;
        params.dt = config.dt();
        params.num_solver_iterations = config.solver_iterations;
        params.length_unit = config.length_unit_m;
        params.contact_softness.natural_frequency = config.contact_frequency_hz;
        params.static_contact_softness.natural_frequency = config.table_contact_frequency_hz;
        params.normalized_allowed_linear_error =
            config.allowed_penetration_m / config.length_unit_m;
        // The hand's contacts only: the table's keep rapier's damping (with 1 there a
        // standing bottle walked 5.7 mm in 5 s).
        params.contact_softness.damping_ratio = config.contact_damping_ratio;
        params.contact_recycling = config.contact_recycling;
        params.contact_clustering = config.contact_clustering;
        let centre = object_world.translation;
        let table_body = world.insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(
            centre.x,
            centre.y,
            -TABLE_HALF_EXTENTS.z,
        )));
        let table = ColliderBuilder::cuboid(
            TABLE_HALF_EXTENTS.x,
            TABLE_HALF_EXTENTS.y,
            TABLE_HALF_EXTENTS.z,
        )
        .friction(config.table_friction)
        .restitution(config.restitution)
        .collision_groups(InteractionGroups::new(
            TABLE_GROUP,
            HAND_GROUP | OBJECT_ON_TABLE_GROUP,
            InteractionTestMode::And,
        ));
        let table_collider =
            world
                .colliders
                .insert_with_parent(table, table_body, &mut world.bodies);
        let object_body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(to_rapier(object_world))
                .additional_mass_properties(scaled_mass(&object.mass, mass_factor))
                .can_sleep(false),
        );
        let collider = object
            .hand_collider(config)
            .collision_groups(InteractionGroups::new(
                OBJECT_GROUP,
                HAND_GROUP,
                InteractionTestMode::And,
            ));
        let object_collider =
            world
                .colliders
                .insert_with_parent(collider, object_body, &mut world.bodies);
        let on_table = object
            .table_collider(config)
            .collision_groups(InteractionGroups::new(
                OBJECT_ON_TABLE_GROUP,
                TABLE_GROUP,
                InteractionTestMode::And,
            ));
        let object_table_collider =
            world
                .colliders
                .insert_with_parent(on_table, object_body, &mut world.bodies);
        let hand = HandBody::insert(&mut world, hand, config, palm_world, q)?;
        Ok(SimWorld {
            world,
            hand,
            object: object_body,
            object_collider,
            object_table_collider,
            table_collider,
            dt: config.dt(),
            rolling_damping: config.table_rolling_damping,
        })
    }

    /// One physics step; the object's angular damping is the table's rolling resistance
    /// while it stands on the table untouched by the hand
    /// ([`PhysicsConfig::table_rolling_damping`]), else none (a pushed object tips and turns
    /// freely).
    pub fn step(&mut self) {
        let damping = if self.on_table() && !self.touched() {
            self.rolling_damping
        } else {
            0.0
        };
        self.world.bodies[self.object].set_angular_damping(damping);
        self.world.step();
    }

    /// Whether the table touches the object (after the last step).
    pub fn on_table(&self) -> bool {
        self.world
            .narrow_phase
            .contact_pair(self.object_table_collider, self.table_collider)
            .is_some_and(|p| p.has_any_active_contact())
    }

    /// Debug: the object-table contact points (world point on the object, dist, impulse).
    pub fn table_points(&self) -> Vec<(Vec3, f32, f32)> {
        let mut out = Vec::new();
        if let Some(pair) = self
            .world
            .narrow_phase
            .contact_pair(self.object_table_collider, self.table_collider)
        {
            let first = pair.collider1 == self.object_table_collider;
            let pos = self.world.colliders[self.object_table_collider].position();
            for m in pair.solver_manifolds() {
                for p in &m.points {
                    let local = if first { p.local_p1 } else { p.local_p2 };
                    out.push((*pos * local, p.dist, p.data.impulse));
                }
            }
        }
        out
    }

    /// Whether some link of the hand touches the object (after the last step).
    pub fn touched(&self) -> bool {
        self.world
            .narrow_phase
            .contact_pairs_with(self.object_collider)
            .any(|p| p.has_any_active_contact())
    }

    /// The object pose in the world.
    pub fn object_world(&self) -> Pose {
        from_rapier(self.world.bodies[self.object].position())
    }

    /// The object's linear speed, m/s, and angular speed, rad/s.
    pub fn object_speed(&self) -> (f32, f32) {
        let body = &self.world.bodies[self.object];
        (body.linvel().length(), body.angvel().length())
    }

    /// The deepest penetration of a hand collider into the object's and of the object's hull
    /// into the table, metres (0 when apart): exact distance queries (parry's GJK/EPA) on the
    /// colliders as they are, independent of the contact manifolds the solver used.
    pub fn penetrations(&self) -> (f32, f32) {
        let hand = self
            .link_penetrations()
            .iter()
            .map(|&(_, d)| d)
            .fold(0.0, f32::max);
        (
            hand,
            self.depth(self.object_table_collider, self.table_collider),
        )
    }

    /// The penetration of each hand collider into the object's, with its link, metres.
    pub fn link_penetrations(&self) -> Vec<(usize, f32)> {
        self.hand
            .colliders()
            .iter()
            .map(|&(h, link)| (link, self.depth(h, self.object_collider)))
            .collect()
    }

    /// How deep collider `a` is in collider `b`, metres (0 when apart).
    fn depth(&self, a: ColliderHandle, b: ColliderHandle) -> f32 {
        let (ca, cb) = (&self.world.colliders[a], &self.world.colliders[b]);
        match parry3d::query::contact(ca.position(), ca.shape(), cb.position(), cb.shape(), 0.0) {
            Ok(Some(contact)) => (-contact.dist).max(0.0),
            _ => 0.0,
        }
    }

    /// The speed of the object's centre of mass relative to the palm, m/s (the palm only
    /// translates in every scenario).
    pub fn speed_in_palm(&self) -> f32 {
        (self.world.bodies[self.object].linvel() - self.hand.palm_velocity(&self.world)).length()
    }

    /// The object's contacts after the last step.
    pub fn contacts(&self) -> Contacts {
        let mut out = Contacts::default();
        let hand_colliders = self.hand.colliders();
        let pairs = self
            .world
            .narrow_phase
            .contact_pairs_with(self.object_collider)
            .chain(
                self.world
                    .narrow_phase
                    .contact_pairs_with(self.object_table_collider),
            );
        for pair in pairs {
            let object_first = pair.collider1 == self.object_collider
                || pair.collider1 == self.object_table_collider;
            let other = if object_first {
                pair.collider2
            } else {
                pair.collider1
            };
            let link = hand_colliders
                .iter()
                .find(|(h, _)| *h == other)
                .map(|&(_, l)| l);
            if other != self.table_collider && link.is_none() {
                continue;
            }
            for manifold in pair.solver_manifolds() {
                for point in &manifold.points {
                    let force = point.data.impulse / self.dt;
                    let penetration = (-point.dist).max(0.0);
                    match link {
                        None => {
                            out.table_force += force;
                            out.table_penetration = out.table_penetration.max(penetration);
                        }
                        Some(link) => {
                            if force <= 0.0 && penetration <= 0.0 {
                                continue;
                            }
                            let on_hand = if object_first {
                                point.local_p2
                            } else {
                                point.local_p1
                            };
                            out.hand.push(LinkContact {
                                link,
                                point_link: self.hand.point_in_link(link, on_hand),
                                force,
                                penetration,
                            });
                        }
                    }
                }
            }
        }
        out
    }
}
