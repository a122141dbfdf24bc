//! hold's disturbance: the object of a settled, lifted power grasp is pushed by an external
//! wrench (a person twisting and pulling it, a collision) until it has turned and slid in the
//! grasp, while the compliant fingers follow it; then the push is taken away and the grasp
//! holds the object where it ended up (see [`HoldDisturbance`]).
//!
//! First the hand relaxes to a holding grip, as a grip-force controller does once an object
//! is up: the closing joints' torque cap ramps down over [`RELAX_RAMP_S`] from the grasp's
//! to [`HOLDING_GRIP_FRACTION`] of it, the same fraction for every hand and object, and the
//! push starts [`RELAX_S`] after the relaxing did. (At the full grasp grip, 0.5 N·m per joint
//! with friction 1.5, three weights of force and three weights times the radius of gyration
//! of torque moved the bundled bottle by 0.1 mm and 0.1°, and the YCB mustard bottle in the
//! Allegro hand by 2°, locked at 1.8 N·m: a grasp that no push of a few N·cm moves. A relaxing
//! that stopped where the object began to slip, tried too, stopped too early on the Allegro:
//! the bottle settles by 1-2 mm, then holds at a fifth of the grip.)
//!
//! The push is a compliant pusher, as a person's hand or an impedance-controlled arm pushes:
//! a spring-damper on the object's pose relative to the palm pulls it towards a target that
//! moves, over [`RAMP_S`], from where the object was when the push started to that pose
//! turned by [`TURN_GOAL_DEG`] about the palm normal (a tilt of the long axis in the plane of
//! the palm: observable, the tracker must see it) and slid by [`SLIDE_GOAL_M`] along the
//! object's long axis, downwards (through the closed fingers, with gravity); it holds the
//! target until [`PUSH_S`], then fades out over [`RELEASE_S`] and the grip holds the object
//! where it ended up. Nothing in it is tuned per asset: the spring's stiffness and damping
//! are the object's mass and inertia times a natural frequency ([`PUSH_FREQUENCY_HZ`],
//! critically damped), and the wrench is capped by the object's weight: the force at
//! [`FORCE_CAP_WEIGHTS`] · m·g, the torque at [`TORQUE_CAP_WEIGHT_RADII`] · m·g·r (r its
//! largest radius of gyration). The largest force and torque the push took are reported.
//! (An open-loop push ramped until the goal was met, tried first, overshot: the grip's
//! friction breaks away at once and the object turned 33° for an 8° goal. A softer pusher,
//! 15 Hz, stopped 5 mm short of the slide's goal on the bundled bottle: the goals lie beyond
//! the targets, 5° and 3 mm, because the friction leaves the spring short of them.)

use glam::{Quat, Vec3};
use serde::Serialize;

use super::world::SimWorld;
use crate::pose::Pose;

/// How long the closing joints' torque cap takes to ramp from the grasp's to zero while the
/// hand looks for its holding grip, seconds.
pub const RELAX_RAMP_S: f32 = 2.0;
/// From the start of the relaxing to the start of the push, seconds.
pub const RELAX_S: f32 = 3.0;
/// The holding grip, as a fraction of the grasp's: where the relaxing ends.
pub const HOLDING_GRIP_FRACTION: f32 = 0.2;
/// Length of the push window (the disturbance phase until the fade-out), seconds.
pub const PUSH_S: f32 = 3.0;
/// Time the pusher's target takes to move from the start to the goal, seconds.
pub const RAMP_S: f32 = 1.5;
/// Time the push takes to fade out at the end of the window, seconds.
pub const RELEASE_S: f32 = 0.2;
/// The turn of the pusher's goal about the palm normal, degrees.
pub const TURN_GOAL_DEG: f32 = 10.0;
/// The slide of the pusher's goal along the object's long axis, metres.
pub const SLIDE_GOAL_M: f32 = 0.008;
/// The pusher's natural frequency (its stiffness: mass or inertia times its square), Hz.
pub const PUSH_FREQUENCY_HZ: f32 = 25.0;
/// The force's cap in object weights (m·g).
pub const FORCE_CAP_WEIGHTS: f32 = 10.0;
/// The torque's cap in object weights times its largest radius of gyration (m·g·r).
pub const TORQUE_CAP_WEIGHT_RADII: f32 = 6.0;

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The angle between two rotations, degrees.
fn angle_deg(a: Quat, b: Quat) -> f32 {
    (a.conjugate() * b)
        .normalize()
        .to_axis_angle()
        .1
        .to_degrees()
}

/// `v` no longer than `cap`.
fn capped(v: Vec3, cap: f32) -> Vec3 {
    let n = v.length();
    if n > cap {
        v * (cap / n)
    } else {
        v
    }
}

/// The pusher's constants for one object, fixed when the push starts.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pusher {
    /// The object's centre-of-mass pose in the palm frame when the push started.
    origin: Pose,
    /// The turn axis (the palm normal), palm frame.
    turn_axis: Vec3,
    /// The slide direction (the long axis, downwards), palm frame.
    slide_dir: Vec3,
    mass: f32,
    /// Principal inertia, kg·m², about the axes of `inertia_frame` (body frame).
    inertia: Vec3,
    inertia_frame: Quat,
    force_cap: f32,
    torque_cap: f32,
}

impl Pusher {
    /// The pusher for `world`'s object as it is now (the push's start), turning about
    /// `normal_world`.
    fn new(world: &SimWorld, normal_world: Vec3) -> Pusher {
        let body = &world.world.bodies[world.object];
        let props = &body.mass_properties().local_mprops;
        let mass = props.mass().max(1e-9);
        let inertia = props.principal_inertia();
        let radius = (inertia.max_element() / mass).sqrt();
        let weight = mass * super::world::GRAVITY;
        // The long axis: the axis of least inertia, pointing down in the world.
        let least = if inertia.x <= inertia.y && inertia.x <= inertia.z {
            Vec3::X
        } else if inertia.y <= inertia.z {
            Vec3::Y
        } else {
            Vec3::Z
        };
        let frame: Quat = props.principal_inertia_local_frame;
        let mut long_world = body.position().rotation * (frame * least);
        if long_world.z > 0.0 {
            long_world = -long_world;
        }
        let to_palm = world.hand.palm_world(&world.world).rotation.conjugate();
        Pusher {
            origin: in_palm(world),
            turn_axis: to_palm * normal_world,
            slide_dir: to_palm * long_world,
            mass,
            inertia,
            inertia_frame: frame,
            force_cap: FORCE_CAP_WEIGHTS * weight,
            torque_cap: TORQUE_CAP_WEIGHT_RADII * weight * radius,
        }
    }

    /// The world force and torque on the object (at its centre of mass) with the target a
    /// fraction `progress` of the way to the goal and the spring scaled by `fade`, the object
    /// at `now` (centre-of-mass pose in the palm frame).
    fn wrench(&self, progress: f32, fade: f32, now: Pose, world: &SimWorld) -> (Vec3, Vec3) {
        let omega = std::f32::consts::TAU * PUSH_FREQUENCY_HZ;
        let (k, d) = (fade * omega * omega, fade * 2.0 * omega);
        let palm = world.hand.palm_world(&world.world).rotation;
        let body = &world.world.bodies[world.object];
        // Velocities relative to the palm (it only translates), world.
        let v = body.linvel() - world.hand.palm_velocity(&world.world);
        let w = body.angvel();
        let target_t = self.origin.translation + progress * SLIDE_GOAL_M * self.slide_dir;
        let turn = Quat::from_axis_angle(self.turn_axis, progress * TURN_GOAL_DEG.to_radians());
        let target_r = turn * self.origin.rotation;
        let spring_f = palm * (self.mass * k * (target_t - now.translation));
        let force = capped(spring_f - self.mass * d * v, self.force_cap);
        // The rotation error as a rotation vector, world (the shorter way round).
        let error = (palm * target_r * (palm * now.rotation).conjugate()).normalize();
        let error = if error.w < 0.0 { -error } else { error };
        let (axis, angle) = error.to_axis_angle();
        // Scale by the object's inertia about each axis (principal frame, world).
        let frame = body.position().rotation * self.inertia_frame;
        let inertia_about = |a: Vec3| {
            let local = frame.conjugate() * a;
            (local * local * self.inertia).element_sum()
        };
        let spring_t = if angle > 1e-9 {
            inertia_about(axis) * k * angle * axis
        } else {
            Vec3::ZERO
        };
        let damping_t = if w.length() > 1e-9 {
            inertia_about(w.normalize()) * d * w
        } else {
            Vec3::ZERO
        };
        (force, capped(spring_t - damping_t, self.torque_cap))
    }
}

/// The object's pose relative to the palm, its frame at the centre of mass.
fn in_palm(world: &SimWorld) -> Pose {
    let body = &world.world.bodies[world.object];
    let com = Pose::new(body.position().rotation, body.center_of_mass());
    world.hand.palm_world(&world.world).inverse() * com
}

/// What the push did, measured at every physics step of the push window and the fade-out.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HoldOutcome {
    /// When the push started, seconds.
    pub start_s: f32,
    /// Largest turn of the object relative to the palm since the push started, degrees.
    pub turn_deg: f32,
    /// Largest displacement of its centre of mass relative to the palm, metres.
    pub slide_m: f32,
    /// The holding grip: the closing joints' torque cap during the push, N·m.
    pub holding_cap_nm: f32,
    /// Largest force applied, N.
    pub peak_force_n: f32,
    /// Largest torque applied, N·m.
    pub peak_torque_nm: f32,
    /// Physics steps of the push in which no link touched the object.
    pub untouched_steps: usize,
    /// Physics steps of the push.
    pub steps: usize,
}

/// hold's disturbance controller: [`HoldDisturbance::grip_cap`] gives the closing joints'
/// torque cap and [`HoldDisturbance::apply`] sets the object's external force and torque,
/// before every physics step (see the module documentation).
#[derive(Clone, Debug)]
pub struct HoldDisturbance {
    /// When the relaxing starts, seconds.
    relax_start: f32,
    grip_torque: f32,
    normal_world: Vec3,
    pusher: Option<Pusher>,
    outcome: HoldOutcome,
}

impl HoldDisturbance {
    /// A disturbance whose relaxing starts at `start` seconds (its push [`RELAX_S`] later)
    /// from the grasp's grip `grip_torque` (N·m), turning about `normal_world` (the palm
    /// normal, world); the push is scaled from the object's mass properties when it starts
    /// (rapier computes a body's mass properties in its first step).
    pub fn new(start: f32, grip_torque: f32, normal_world: Vec3) -> Self {
        HoldDisturbance {
            relax_start: start,
            grip_torque,
            normal_world: normal_world.normalize_or(Vec3::X),
            pusher: None,
            outcome: HoldOutcome {
                start_s: start + RELAX_S,
                holding_cap_nm: HOLDING_GRIP_FRACTION * grip_torque,
                ..HoldOutcome::default()
            },
        }
    }

    /// The closing joints' torque cap at `t` seconds: the grasp's until the relaxing, then
    /// ramping down to the holding grip.
    pub fn grip_cap(&self, t: f32) -> f32 {
        let s = ((t - self.relax_start) / RELAX_RAMP_S).clamp(0.0, 1.0);
        self.grip_torque * (1.0 - s * (1.0 - HOLDING_GRIP_FRACTION))
    }

    /// Sets the object's external wrench for the physics step at `t` seconds (none before
    /// the push and after it has faded out).
    pub fn apply(&mut self, t: f32, world: &mut SimWorld) {
        let s = t - self.outcome.start_s;
        let (mut force, mut torque) = (Vec3::ZERO, Vec3::ZERO);
        if (0.0..PUSH_S + RELEASE_S).contains(&s) {
            let normal = self.normal_world;
            let pusher = *self
                .pusher
                .get_or_insert_with(|| Pusher::new(world, normal));
            let now = in_palm(world);
            let o = &mut self.outcome;
            o.turn_deg = o
                .turn_deg
                .max(angle_deg(pusher.origin.rotation, now.rotation));
            o.slide_m = o
                .slide_m
                .max(now.translation.distance(pusher.origin.translation));
            o.steps += 1;
            if !world.touched() {
                o.untouched_steps += 1;
            }
            let fade = 1.0 - ((s - PUSH_S) / RELEASE_S).clamp(0.0, 1.0);
            (force, torque) = pusher.wrench(smoothstep(s / RAMP_S), fade, now, world);
            o.peak_force_n = o.peak_force_n.max(force.length());
            o.peak_torque_nm = o.peak_torque_nm.max(torque.length());
        }
        let body = &mut world.world.bodies[world.object];
        body.reset_forces(true);
        body.reset_torques(true);
        body.add_force(force, true);
        body.add_torque(torque, true);
    }

    /// What the push did so far.
    pub fn outcome(&self) -> HoldOutcome {
        self.outcome
    }
}

/// hold's figures of one run (`physics.per_run[i].truth`, flattened into the truth's facts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct HoldFacts {
    /// Largest turn of the object relative to the palm over the push, degrees (the issue's
    /// target: >= 5 in every run).
    pub hold_turn_deg: f32,
    /// Largest displacement of its centre of mass relative to the palm over the push, mm
    /// (target >= 3).
    pub hold_slide_mm: f32,
    /// Largest force of the push, N.
    pub hold_peak_force_n: f32,
    /// Largest torque of the push, N·cm.
    pub hold_peak_torque_ncm: f32,
    /// The holding grip during the push: the closing joints' torque cap, N·m.
    pub hold_grip_nm: f32,
    /// Fraction of the push's physics steps in which no link touched the object (0: the
    /// object never left the fingers).
    pub hold_untouched_fraction: f32,
    /// The push's measurement steps, `[start, end)` (the tracker's `hold` figures average
    /// over them).
    #[serde(skip)]
    pub steps: (usize, usize),
}

impl HoldFacts {
    /// The figures of `outcome`, with `times` the record's measurement instants, seconds.
    pub fn new(outcome: &HoldOutcome, times: impl Iterator<Item = f32> + Clone) -> HoldFacts {
        let first_at = |t: f32| times.clone().take_while(|&s| s < t).count();
        let start = first_at(outcome.start_s);
        let end = first_at(outcome.start_s + PUSH_S + RELEASE_S);
        HoldFacts {
            hold_turn_deg: outcome.turn_deg,
            hold_slide_mm: outcome.slide_m * 1e3,
            hold_peak_force_n: outcome.peak_force_n,
            hold_peak_torque_ncm: outcome.peak_torque_nm * 100.0,
            hold_grip_nm: outcome.holding_cap_nm,
            hold_untouched_fraction: outcome.untouched_steps as f32 / outcome.steps.max(1) as f32,
            steps: (start, end.max(start)),
        }
    }
}
