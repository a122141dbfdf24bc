//! The hand of any URDF the crate loads as a rapier multibody (reduced coordinates: the
//! simulated joints never come apart, and a joint angle is exactly what forward kinematics
//! turns into link poses).
//!
//! - Bodies: the links joined by fixed joints form one rigid body (the root group is the
//!   palm); each link with geometry adds the convex hull of its mesh as a collider (a
//!   [`StableHull`]) with the configured link density; a body without geometry (a knuckle
//!   frame) gets the mass of a 5 mm ball so the chain stays well conditioned.
//! - The arm: the palm is the multibody's free, weightless root with the arm's inertia
//!   ([`ARM_MASS_KG`] on top of its own), whose velocity the simulation sets before every
//!   step so that it reaches the arm's next pose ([`HandBody::drive_palm`]): the palm follows
//!   the trajectory (a contact can push it only within one step, by micrometres) and the
//!   fingers and the object see its true velocity (friction carries a lifted object; a
//!   teleported palm would leave it behind). (Rapier 0.36's kinematic multibody joints
//!   cannot be combined with joint limits or motors: its limit constraints solve with every
//!   DoF against a mass matrix of the non-kinematic ones.)
//! - Joints: revolute and continuous joints rotate about, prismatic joints slide along, the
//!   joint frame's x axis, aligned with the URDF axis, so a generalized coordinate is the URDF
//!   joint value. Revolute and prismatic joints keep their URDF limits. Actuated joints carry
//!   a compliant position controller (a force-based motor: stiffness, damping, effort limit
//!   from `<limit effort>` or [`super::PhysicsConfig::default_effort`]). A mimic joint has no
//!   motor: a multibody DoF coupling `q = multiplier · q_master + offset` drives it, as the
//!   tendon or linkage of a real coupled finger does.
//! - The hand does not collide with itself (collision groups): only with the object and the
//!   table.

use glam::{Quat, Vec3};
use rapier3d::prelude::{
    ActiveHooks, ColliderBuilder, ColliderHandle, GenericJoint, GenericJointBuilder, Group,
    InteractionGroups, InteractionTestMode, JointAxesMask, JointAxis, MassProperties, MotorModel,
    MultibodyDofCoupling, MultibodyIndex, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
    SharedShape,
};

use super::config::PhysicsConfig;
use super::hull::StableHull;
use crate::hand::{HandModel, JointKind};
use crate::pose::Pose;
use crate::{Error, Result};

/// Collision group of the hand's colliders.
pub const HAND_GROUP: Group = Group::GROUP_1;
/// Collision group of the object's colliders.
pub const OBJECT_GROUP: Group = Group::GROUP_2;
/// Collision group of the table.
pub const TABLE_GROUP: Group = Group::GROUP_3;
/// Collision group of the object's collider against the table (its hull).
pub const OBJECT_ON_TABLE_GROUP: Group = Group::GROUP_4;

/// Collision groups of the hand's colliders: they meet the object and the table only.
pub fn hand_groups() -> InteractionGroups {
    InteractionGroups::new(
        HAND_GROUP,
        OBJECT_GROUP | TABLE_GROUP,
        InteractionTestMode::And,
    )
}

/// Radius of the ball whose mass a body without geometry gets, metres.
const BARE_BODY_RADIUS: f32 = 0.005;

/// Mass the palm body gets on top of its links' (the arm's reflected inertia), kg.
pub const ARM_MASS_KG: f32 = 20.0;
/// Radius of the ball giving that mass its inertia, metres.
const ARM_RADIUS: f32 = 0.1;

/// The crate's pose as rapier's.
pub fn to_rapier(p: &Pose) -> rapier3d::math::Pose {
    rapier3d::math::Pose::from_parts(p.translation, p.rotation)
}

/// Rapier's pose as the crate's.
pub fn from_rapier(p: &rapier3d::math::Pose) -> Pose {
    Pose::new(p.rotation, p.translation)
}

/// One simulated actuated joint.
#[derive(Clone, Copy, Debug)]
struct Actuator {
    /// The body whose parent joint it is (its multibody joint handle).
    body: RigidBodyHandle,
    /// The joint axis in rapier's terms.
    axis: JointAxis,
    /// Index of the coordinate in the joint's generalized coordinates.
    coordinate: usize,
    /// Effort limit, N·m or N.
    effort: f32,
}

/// The hand in a rapier world.
pub struct HandBody {
    /// Per URDF link: its body and its pose in that body's frame.
    link_body: Vec<(RigidBodyHandle, Pose)>,
    /// The palm body (the root group).
    palm: RigidBodyHandle,
    /// Per actuated joint (hand order).
    actuators: Vec<Actuator>,
    /// Per collider: the URDF link whose hull it is.
    colliders: Vec<(ColliderHandle, usize)>,
    /// The multibody.
    multibody: MultibodyIndex,
    stiffness: f32,
    damping: f32,
}

fn joint_coordinate(kind: JointKind) -> (JointAxis, usize, JointAxesMask) {
    match kind {
        JointKind::Prismatic => (JointAxis::LinX, 0, JointAxesMask::LOCKED_PRISMATIC_AXES),
        _ => (JointAxis::AngX, 3, JointAxesMask::LOCKED_REVOLUTE_AXES),
    }
}

/// The hand's colliders, each with its URDF link.
type LinkColliders = Vec<(ColliderHandle, usize)>;

/// Groups of links joined by fixed joints, one body each: the root link of each link's
/// group and the link's pose in that body.
fn fixed_groups(hand: &HandModel) -> (Vec<usize>, Vec<Pose>) {
    let mut group_root = vec![0usize; hand.links.len()];
    let mut in_body = vec![Pose::IDENTITY; hand.links.len()];
    for (l, link) in hand.links.iter().enumerate() {
        if let Some(j) = link.parent_joint {
            let joint = &hand.joints[j];
            if joint.kind == JointKind::Fixed {
                group_root[l] = group_root[joint.parent];
                in_body[l] = in_body[joint.parent] * joint.origin;
            } else {
                group_root[l] = l;
            }
        }
    }
    (group_root, in_body)
}

/// Inserts one body per group (the arm's heavy and weightless, a bare group's a small ball)
/// with the convex hull of each member link as a collider: the body of each group root and
/// the colliders with their links.
fn insert_bodies(
    world: &mut PhysicsWorld,
    hand: &HandModel,
    config: &PhysicsConfig,
    link_poses: &[Pose],
    group_root: &[usize],
    in_body: &[Pose],
) -> Result<(Vec<Option<RigidBodyHandle>>, LinkColliders)> {
    let mut body_of_root = vec![None; hand.links.len()];
    let mut colliders = Vec::new();
    for l in 0..hand.links.len() {
        if group_root[l] != l {
            continue;
        }
        let members: Vec<usize> = (0..hand.links.len())
            .filter(|&m| group_root[m] == l)
            .collect();
        let mut builder = RigidBodyBuilder::dynamic()
            .pose(to_rapier(&link_poses[l]))
            .can_sleep(false);
        if l == 0 {
            // The arm: heavy and weightless, its velocity set every step.
            builder = builder
                .additional_mass_properties(MassProperties::from_ball(
                    ARM_MASS_KG / (4.0 / 3.0 * std::f32::consts::PI * ARM_RADIUS.powi(3)),
                    ARM_RADIUS,
                ))
                .gravity_scale(0.0);
        } else if members.iter().all(|&m| hand.links[m].geometry.is_none()) {
            builder = builder.additional_mass_properties(MassProperties::from_ball(
                config.link_density,
                BARE_BODY_RADIUS,
            ));
        }
        let body = world.insert_body(builder);
        for &m in &members {
            if let Some(handle) = insert_link_collider(world, hand, config, m, in_body[m], body)? {
                colliders.push((handle, m));
            }
        }
        body_of_root[l] = Some(body);
    }
    Ok((body_of_root, colliders))
}

/// The collider of link `m` (its mesh's convex hull, at `in_body` in `body`); `None` for a
/// link without geometry.
fn insert_link_collider(
    world: &mut PhysicsWorld,
    hand: &HandModel,
    config: &PhysicsConfig,
    m: usize,
    in_body: Pose,
    body: RigidBodyHandle,
) -> Result<Option<ColliderHandle>> {
    let Some(geometry) = &hand.links[m].geometry else {
        return Ok(None);
    };
    let points: Vec<Vec3> = geometry
        .mesh
        .positions
        .iter()
        .map(|p| in_body.transform_point(*p))
        .collect();
    let hull = StableHull::from_points(&points).ok_or_else(|| {
        Error::invalid(
            "--hand",
            format!(
                "link '{}' of hand '{}': its mesh has a degenerate convex hull",
                hand.links[m].name, hand.name
            ),
        )
    })?;
    let hull = hull.for_contacts(config.link_face_deg, config.link_deepest_first);
    let collider = ColliderBuilder::new(SharedShape::new(hull))
        .density(config.link_density)
        .friction(config.friction)
        .restitution(config.restitution)
        .collision_groups(hand_groups());
    // An active hook (a no-op one: `PhysicsWorld::step` passes `()`) keeps rapier from
    // recycling this collider's contacts, which the world's setting cannot do per pair.
    let collider = if config.hand_contact_recycling {
        collider
    } else {
        collider.active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
    };
    Ok(Some(world.colliders.insert_with_parent(
        collider,
        body,
        &mut world.bodies,
    )))
}

/// The actuator of each actuated joint (documented order).
fn actuators(
    hand: &HandModel,
    config: &PhysicsConfig,
    body_of: &[RigidBodyHandle],
) -> Vec<Actuator> {
    let limits = hand.joint_limits();
    let mut actuators = Vec::with_capacity(hand.dof());
    for (slot, &j) in hand.actuated_joints().iter().enumerate() {
        let joint = &hand.joints[j];
        let (axis, coordinate, _) = joint_coordinate(joint.kind);
        let effort = joint_effort(hand, j, config);
        actuators.push(Actuator {
            body: body_of[joint.child],
            axis,
            coordinate,
            effort,
        });
        debug_assert!(limits[slot].0 <= limits[slot].1);
    }
    actuators
}

/// Joins the bodies by the hand's moving joints: limits (but a continuous or mimic joint's),
/// and a position motor at `full[j]` on every joint that is not a mimic.
fn insert_joints(
    world: &mut PhysicsWorld,
    hand: &HandModel,
    config: &PhysicsConfig,
    full: &[f32],
    link_body: &[(RigidBodyHandle, Pose)],
) -> Result<()> {
    for (j, joint) in hand.joints.iter().enumerate() {
        if joint.kind == JointKind::Fixed {
            continue;
        }
        let (axis, _, locked) = joint_coordinate(joint.kind);
        let align = Pose::from_rotation(Quat::from_rotation_arc(Vec3::X, joint.axis));
        let frame1 = link_body[joint.parent].1 * joint.origin * align;
        let mut builder = GenericJointBuilder::new(locked)
            .local_frame1(to_rapier(&frame1))
            .local_frame2(to_rapier(&align))
            .contacts_enabled(false);
        if joint.kind != JointKind::Continuous && joint.mimic.is_none() {
            builder = builder.limits(axis, [joint.lower, joint.upper]);
        }
        if joint.mimic.is_none() {
            builder = builder
                .motor_model(axis, MotorModel::ForceBased)
                .motor_position(axis, full[j], config.joint_stiffness, config.joint_damping)
                .motor_max_force(axis, joint_effort(hand, j, config));
        }
        let generic: GenericJoint = builder.build();
        world
            .multibody_joints
            .insert(
                link_body[joint.parent].0,
                link_body[joint.child].0,
                generic,
                true,
            )
            .ok_or_else(|| {
                Error::invalid(
                    "--hand",
                    format!("joint '{}' cannot join the simulated hand", joint.name),
                )
            })?;
    }
    Ok(())
}

/// The mimic couplings and the initial configuration `full` of the multibody.
fn couple_and_pose(
    world: &mut PhysicsWorld,
    hand: &HandModel,
    full: &[f32],
    body_of: &[RigidBodyHandle],
    multibody: MultibodyIndex,
) {
    let link_id = |world: &PhysicsWorld, body: RigidBodyHandle| {
        world
            .multibody_joints
            .rigid_body_link(body)
            .map(|l| l.id)
            .expect("every moving body is a multibody link")
    };
    let mut couplings = Vec::new();
    let mut displacements = Vec::new();
    for (j, joint) in hand.joints.iter().enumerate() {
        if joint.kind == JointKind::Fixed {
            continue;
        }
        let (_, coordinate, _) = joint_coordinate(joint.kind);
        let id = link_id(world, body_of[joint.child]);
        displacements.push((id, full[j]));
        if let Some(m) = joint.mimic {
            let master = &hand.joints[m.joint];
            let (_, master_coordinate, _) = joint_coordinate(master.kind);
            couplings.push(MultibodyDofCoupling {
                link1: link_id(world, body_of[master.child]),
                dof1: 0,
                axis1: master_coordinate,
                link2: id,
                dof2: 0,
                axis2: coordinate,
                coeff: m.multiplier,
                offset: m.offset,
            });
        }
    }
    let mb = world
        .multibody_joints
        .get_multibody_mut(multibody)
        .expect("the multibody exists");
    for c in couplings {
        mb.add_dof_coupling(c);
    }
    for (id, value) in displacements {
        mb.link_mut(id)
            .expect("link exists")
            .joint
            .apply_displacement(&[value]);
    }
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, true);
}

impl HandBody {
    /// Inserts `hand` into `world` with the palm at `palm_world` and the actuated joints at
    /// `q` (documented order); the motors hold `q` until told otherwise.
    pub fn insert(
        world: &mut PhysicsWorld,
        hand: &HandModel,
        config: &PhysicsConfig,
        palm_world: &Pose,
        q: &[f32],
    ) -> Result<HandBody> {
        let full = hand.joint_positions_full(q)?;
        let link_poses = hand.link_poses_world(palm_world, q)?;
        let (group_root, in_body) = fixed_groups(hand);
        let (body_of_root, colliders) =
            insert_bodies(world, hand, config, &link_poses, &group_root, &in_body)?;
        let body_of: Vec<RigidBodyHandle> = (0..hand.links.len())
            .map(|l| body_of_root[group_root[l]].expect("every group has a body"))
            .collect();
        let link_body: Vec<(RigidBodyHandle, Pose)> = body_of
            .iter()
            .copied()
            .zip(in_body.iter().copied())
            .collect();
        let palm = body_of[0];
        let actuators = actuators(hand, config, &body_of);
        insert_joints(world, hand, config, &full, &link_body)?;
        let multibody = world
            .multibody_joints
            .rigid_body_link(palm)
            .map(|l| l.multibody)
            .ok_or_else(|| Error::invalid("--hand", "the palm is not in the multibody"))?;
        couple_and_pose(world, hand, &full, &body_of, multibody);
        Ok(HandBody {
            link_body,
            palm,
            actuators,
            colliders,
            multibody,
            stiffness: config.joint_stiffness,
            damping: config.joint_damping,
        })
    }

    /// The hand's colliders and the URDF link of each.
    pub fn colliders(&self) -> &[(ColliderHandle, usize)] {
        &self.colliders
    }

    /// A point given in the frame of `link`'s body as a point in the link frame.
    pub fn point_in_link(&self, link: usize, point_body: Vec3) -> Vec3 {
        self.link_body[link].1.inverse().transform_point(point_body)
    }

    /// The effort limit of each actuated joint (documented order), N·m or N.
    pub fn efforts(&self) -> Vec<f32> {
        self.actuators.iter().map(|a| a.effort).collect()
    }

    /// The palm pose in the world, as simulated.
    pub fn palm_world(&self, world: &PhysicsWorld) -> Pose {
        from_rapier(world.bodies[self.palm].position())
    }

    /// The palm's linear velocity in the world, m/s (the arm's).
    pub fn palm_velocity(&self, world: &PhysicsWorld) -> Vec3 {
        world.bodies[self.palm].linvel()
    }

    /// The world pose of every URDF link, as simulated.
    pub fn link_poses_world(&self, world: &PhysicsWorld) -> Vec<Pose> {
        self.link_body
            .iter()
            .map(|(body, in_body)| from_rapier(world.bodies[*body].position()) * *in_body)
            .collect()
    }

    /// The actuated joint values (documented order), as simulated.
    pub fn joints(&self, world: &PhysicsWorld) -> Vec<f32> {
        let mb = world
            .multibody_joints
            .get_multibody(self.multibody)
            .expect("the multibody exists");
        self.actuators
            .iter()
            .map(|a| {
                let id = world
                    .multibody_joints
                    .rigid_body_link(a.body)
                    .expect("actuated body is a link")
                    .id;
                mb.link(id).expect("link exists").joint().coords()[a.coordinate]
            })
            .collect()
    }

    /// Sets every actuated joint's position target and the target's velocity (documented
    /// order; the velocity feeds forward, so a free finger follows a moving target without the
    /// lag its damping alone would cause) and its effort limit: its own limit, or its `caps`
    /// entry (N·m or N) where that is lower.
    pub fn set_targets(
        &self,
        world: &mut PhysicsWorld,
        targets: &[f32],
        velocities: &[f32],
        caps: &[f32],
    ) {
        let ids: Vec<usize> = self
            .actuators
            .iter()
            .map(|a| {
                world
                    .multibody_joints
                    .rigid_body_link(a.body)
                    .expect("actuated body is a link")
                    .id
            })
            .collect();
        let mb = world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the multibody exists");
        for ((((a, &id), &target), &velocity), &cap) in self
            .actuators
            .iter()
            .zip(&ids)
            .zip(targets)
            .zip(velocities)
            .zip(caps)
        {
            let data = &mut mb.link_mut(id).expect("link exists").joint.data;
            data.set_motor(a.axis, target, velocity, self.stiffness, self.damping);
            data.set_motor_max_force(a.axis, a.effort.min(cap));
        }
    }

    /// Sets the arm's velocities so that the palm reaches `next` after `dt` seconds.
    pub fn drive_palm(&self, world: &mut PhysicsWorld, next: &Pose, dt: f32) {
        let now = self.palm_world(world);
        let linear = (next.translation - now.translation) / dt;
        let mut turn = (next.rotation * now.rotation.conjugate()).normalize();
        if turn.w < 0.0 {
            turn = -turn;
        }
        let angular = turn.to_scaled_axis() / dt;
        let mb = world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the multibody exists");
        let start = mb.root().assembly_id();
        let mut v = mb.generalized_velocity_mut();
        for k in 0..3 {
            v[start + k] = linear[k];
            v[start + 3 + k] = angular[k];
        }
    }
}

/// The effort limit of joint `j`: its URDF `<limit effort>` when positive, else the default.
fn joint_effort(hand: &HandModel, j: usize, config: &PhysicsConfig) -> f32 {
    match hand.joints[j].effort {
        Some(e) if e > 0.0 => e,
        _ => config.default_effort,
    }
}
