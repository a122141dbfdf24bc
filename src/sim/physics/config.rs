//! The settings of the physics truth: the world (object mass, friction, restitution), the
//! simulated hand's joint controllers, the solver, the vision error and the timing of each
//! scenario's phases. [`PhysicsConfig::validate`] refuses bad values naming the flag or field.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Durations (seconds) and distances (metres) of the phases of the physics scenarios (see
/// [`super::plan`]). The last phase of each scenario lasts until the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Phases {
    /// The object settles on the table, the open hand waits at the pre-grasp pose.
    pub settle_s: f32,
    /// The palm moves from the pre-grasp pose to the grasp pose planned for the guess.
    pub approach_s: f32,
    /// Distance of the pre-grasp pose behind the grasp pose along the palm normal, metres.
    pub approach_distance_m: f32,
    /// The fingers close from open to the grasp targets.
    pub close_s: f32,
    /// The closed hand waits for the grasp to settle.
    pub hold_s: f32,
    /// The arm lifts the object.
    pub lift_s: f32,
    /// Height of the lift, metres.
    pub lift_m: f32,
    /// The arm carries the object sideways (pick-place-physics, slip, drop).
    pub carry_s: f32,
    /// Length of the carry, metres.
    pub carry_m: f32,
    /// drop: extra rise during the carry, metres (the object falls clear of the hand).
    pub drop_rise_m: f32,
    /// The arm lowers the object onto the table (pick-place-physics).
    pub lower_s: f32,
    /// The fingers open (pick-place-physics).
    pub open_s: f32,
    /// The palm backs off along its normal by `approach_distance_m` (pick-place-physics).
    pub retreat_s: f32,
    /// slip: the grip force ramps down over at most this long while the object holds.
    pub slip_ramp_s: f32,
    /// slip: how far the object slides down in the hand before the grip closes again, metres.
    pub slip_distance_m: f32,
    /// drop: how long the fingers take to open, and again to close on nothing.
    pub drop_open_s: f32,
}

impl Default for Phases {
    fn default() -> Self {
        Self {
            settle_s: 0.5,
            approach_s: 2.0,
            approach_distance_m: 0.08,
            close_s: 1.5,
            hold_s: 1.0,
            lift_s: 2.0,
            lift_m: 0.10,
            carry_s: 3.0,
            carry_m: 0.20,
            drop_rise_m: 0.15,
            lower_s: 2.0,
            open_s: 1.0,
            retreat_s: 1.5,
            slip_ramp_s: 3.0,
            slip_distance_m: 0.005,
            drop_open_s: 0.15,
        }
    }
}

/// The object's collider against the hand.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectCollider {
    /// The object mesh itself (parry's `TriMesh`, oriented, internal edges fixed): the
    /// surface the tracker's signed distances measure (a hollow shell: slow, and a link
    /// pushed past a triangle falls in).
    Mesh,
    /// A V-HACD convex decomposition fitted to the mesh: V-HACD partitions the object, and
    /// each part's hull is rebuilt from the mesh vertices nearest it (every triangle's
    /// vertices go to the parts of each of them), so the hulls hold every triangle of the
    /// mesh and bulge past it only across concavities (the hull when the mesh is convex).
    #[default]
    Fitted,
    /// V-HACD's own hulls (the hull when the mesh is convex): built from voxels, they stray
    /// from the mesh by up to several voxels, inwards too (measured: 894 of the bundled
    /// bottle's 7,810 vertices outside them, by up to 4.5 mm; 12 mm on the YCB mustard
    /// bottle).
    Decomposition,
}

/// Everything the physics truth needs besides the hand, the object and the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PhysicsConfig {
    /// Vision's position error of the object standing on the table: a horizontal shift of
    /// this length in a direction drawn per run, millimetres. Default 15.
    pub vision_error_mm: f32,
    /// Vision's rotation error about the vertical through the object centroid, degrees (its
    /// sign drawn per run). Default 10.
    pub vision_error_deg: f32,
    /// Object density, kg/m³, over the volume of the closed object mesh. Default 700 (a
    /// bottle part full: the bundled bottle weighs 0.303 kg, the YCB mustard bottle 0.428 kg).
    pub object_density: f32,
    /// Object mass, kg: replaces the density (the inertia keeps the mesh's shape).
    pub object_mass_kg: Option<f32>,
    /// Density of the hand's links, kg/m³, over their convex hulls. Default 1000.
    pub link_density: f32,
    /// Coulomb friction of the finger-object contacts. Default 1.5 (rubber-coated fingers).
    pub friction: f32,
    /// Each run draws its finger-object friction uniformly within this fraction of
    /// `friction` either side (a judge with one friction value tunes the tracker to it).
    /// Default 0.3 (1.05-1.95 at the default friction).
    pub friction_spread: f32,
    /// Each run draws the object's mass uniformly within this fraction of its mass (from the
    /// density or `--object-mass-kg`) either side; the inertia scales with it. Default 0.25
    /// (the bundled bottle 0.23-0.38 kg).
    pub mass_spread: f32,
    /// Coulomb friction of the object-table contact. Default 0.5.
    pub table_friction: f32,
    /// Restitution of every contact. Default 0.
    pub restitution: f32,
    /// Angular damping of the object while it stands on the table untouched, 1/s: a stand-in for
    /// rolling resistance, which rapier does not model. Without it a bottle set down with a
    /// little spin circles on the rim of its base for as long as one looks (measured: ±10 mm
    /// at 100-140 mm/s in a third of the pick-place runs), stiff contacts pumping energy into
    /// the rolling; a real base's rim loses it in a few turns. Default 20 (else: 0).
    pub table_rolling_damping: f32,
    /// Physics steps per second. Default 400 (20 per measurement at 20 Hz).
    pub physics_rate_hz: f32,
    /// Solver iterations (substeps) per physics step. Default 2.
    pub solver_iterations: usize,
    /// Joint position-controller stiffness, N·m/rad (N/m for prismatic joints). Default 30
    /// (at 3 a closing Allegro finger lagged its target 3.4°; the grip's compliance is its
    /// torque cap, not this spring).
    pub joint_stiffness: f32,
    /// Joint controller damping, N·m·s/rad. Default 0.1.
    pub joint_damping: f32,
    /// Effort limit of joints whose URDF `<limit effort>` is missing or zero, N·m (N).
    /// Default 2.
    pub default_effort: f32,
    /// The grip: each closing joint is driven towards its closing limit with at most this
    /// torque, N·m (N for prismatic joints; never above the joint's own effort limit), so
    /// the fingers wrap the object until it stops them, as a current-limited hand closes.
    /// Default 0.5.
    pub grip_torque_nm: f32,
    /// A tactile sensor is active when the object presses on its patch with at least this
    /// normal force, N. Default 0.05.
    pub tactile_force_n: f32,
    /// How near a contact point must lie to a patch point of a sensor to press on it,
    /// metres. Default 4 mm (about the spacing of the link samples).
    pub tactile_radius_m: f32,
    /// Rapier's length unit, metres: its allowed penetration (0.5 %) and contact prediction
    /// distance (2 %) scale with it. Default 0.05 (0.25 mm and 1 mm).
    pub length_unit_m: f32,
    /// Natural frequency of the hand's contacts' regularising spring, Hz: the spring's
    /// stiffness is about the effective mass times (2π f)², and a fingertip's effective mass
    /// is grams (rapier's default, 30 Hz, let a 10 N grip sink a finger millimetres; at 120
    /// the bundled fingers sank 0.9 mm at the 99th percentile, at 480 0.2 mm). Default 480.
    pub contact_frequency_hz: f32,
    /// Natural frequency of the table's contacts (with the object and the hand), Hz: the
    /// table keeps its own, as a stiffer table made the standing object jitter. Default 120.
    pub table_contact_frequency_hz: f32,
    /// Penetration rapier leaves uncorrected in every contact, metres (its
    /// `normalized_allowed_linear_error` times the length unit). Default 0.25 mm.
    pub allowed_penetration_m: f32,
    /// The object's collider against the hand. Default [`ObjectCollider::Fitted`].
    pub object_collider: ObjectCollider,
    /// Damping ratio of the hand-object contacts' regularising spring (rapier's default, 10, corrects
    /// 5 % of a penetration per substep at 120 Hz: a finger closing on the object sank
    /// millimetres before the spring caught up). Default 1.
    pub contact_damping_ratio: f32,
    /// Rapier's contact recycling, a world setting: a pair that moved less than 5 % of the
    /// length unit keeps its old contact points. Default true: with it off the object
    /// standing alone on the table walks 8.6 mm in 5 s (its table contacts are regenerated
    /// every step and jitter), which breaks the truth's first test.
    pub contact_recycling: bool,
    /// Rapier's contact clustering: the manifolds of a pair that share (nearly) a normal are
    /// merged into one of at most 4 points before the solver sees them.
    pub contact_clustering: bool,
    /// A face of a link's hull is the support feature of a contact only within this many
    /// degrees of the contact normal (else an edge or a vertex). Default 10.
    pub link_face_deg: f32,
    /// A link hull's face feature starts at its vertex deepest along the contact normal.
    pub link_deepest_first: bool,
    /// Whether the hand's contacts are recycled too. Default false: the hand's colliders
    /// carry an active physics hook, and rapier never recycles a pair with one (0.36,
    /// `narrow_phase/pair_update.rs`), so their points are fresh every step while the
    /// table's keep recycling (recycled, a finger creeping into the object kept stale points
    /// and sank unseen: bundled p99 4.1 mm against 0.35 mm fresh in the same run).
    pub hand_contact_recycling: bool,
    /// V-HACD voxel resolution of the object's decomposition (voxels along its longest
    /// side: 128 over the mustard bottle's 190 mm is 1.5 mm, the scale of the hulls' error).
    /// Default 128.
    pub decomposition_resolution: u32,
    /// The scenario's timing.
    pub phases: Phases,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            vision_error_mm: 15.0,
            vision_error_deg: 10.0,
            object_density: 700.0,
            object_mass_kg: None,
            link_density: 1000.0,
            friction: 1.5,
            friction_spread: 0.3,
            mass_spread: 0.25,
            table_friction: 0.5,
            restitution: 0.0,
            table_rolling_damping: 20.0,
            physics_rate_hz: 400.0,
            solver_iterations: 2,
            joint_stiffness: 30.0,
            joint_damping: 0.1,
            default_effort: 2.0,
            grip_torque_nm: 0.5,
            tactile_force_n: 0.05,
            tactile_radius_m: 0.004,
            length_unit_m: 0.05,
            contact_frequency_hz: 480.0,
            contact_damping_ratio: 1.0,
            contact_recycling: true,
            hand_contact_recycling: false,
            contact_clustering: true,
            link_face_deg: 10.0,
            link_deepest_first: false,
            table_contact_frequency_hz: 120.0,
            allowed_penetration_m: 0.000_25,
            object_collider: ObjectCollider::Fitted,
            decomposition_resolution: 128,
            phases: Phases::default(),
        }
    }
}

fn check(flag: &str, value: f32, ok: bool, expected: &str) -> Result<()> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(Error::invalid(
            flag,
            format!("must be {expected}, got {value}"),
        ))
    }
}

impl PhysicsConfig {
    /// Refuses out-of-range values, naming the command-line flag (or the field).
    pub fn validate(&self) -> Result<()> {
        let non_negative = |flag: &str, v: f32| check(flag, v, v >= 0.0, "a finite number >= 0");
        let positive = |flag: &str, v: f32| check(flag, v, v > 0.0, "a finite number > 0");
        non_negative("--vision-error-mm", self.vision_error_mm)?;
        check(
            "--vision-error-deg",
            self.vision_error_deg,
            (0.0..=90.0).contains(&self.vision_error_deg),
            "between 0 and 90 degrees",
        )?;
        positive("--object-density", self.object_density)?;
        if let Some(m) = self.object_mass_kg {
            positive("--object-mass-kg", m)?;
        }
        positive("physics.link_density", self.link_density)?;
        non_negative("--friction", self.friction)?;
        non_negative("--table-friction", self.table_friction)?;
        for (name, v) in [
            ("physics.friction_spread", self.friction_spread),
            ("physics.mass_spread", self.mass_spread),
        ] {
            check(name, v, (0.0..1.0).contains(&v), "at least 0 and below 1")?;
        }
        check(
            "--restitution",
            self.restitution,
            (0.0..=1.0).contains(&self.restitution),
            "between 0 and 1",
        )?;
        non_negative("physics.table_rolling_damping", self.table_rolling_damping)?;
        check(
            "--physics-rate",
            self.physics_rate_hz,
            (20.0..=20_000.0).contains(&self.physics_rate_hz),
            "between 20 and 20000 Hz",
        )?;
        if !(1..=64).contains(&self.solver_iterations) {
            return Err(Error::invalid(
                "physics.solver_iterations",
                format!("must be between 1 and 64, got {}", self.solver_iterations),
            ));
        }
        positive("physics.joint_stiffness", self.joint_stiffness)?;
        non_negative("physics.joint_damping", self.joint_damping)?;
        positive("physics.default_effort", self.default_effort)?;
        positive("--grip-torque-nm", self.grip_torque_nm)?;
        non_negative("--tactile-force-n", self.tactile_force_n)?;
        positive("physics.tactile_radius_m", self.tactile_radius_m)?;
        positive("physics.length_unit_m", self.length_unit_m)?;
        positive("physics.contact_frequency_hz", self.contact_frequency_hz)?;
        positive(
            "physics.table_contact_frequency_hz",
            self.table_contact_frequency_hz,
        )?;
        non_negative("physics.allowed_penetration_m", self.allowed_penetration_m)?;
        check(
            "physics.link_face_deg",
            self.link_face_deg,
            (0.0..=45.0).contains(&self.link_face_deg),
            "between 0 and 45 degrees",
        )?;
        non_negative("physics.contact_damping_ratio", self.contact_damping_ratio)?;
        if !(16..=512).contains(&self.decomposition_resolution) {
            return Err(Error::invalid(
                "physics.decomposition_resolution",
                format!(
                    "must be between 16 and 512, got {}",
                    self.decomposition_resolution
                ),
            ));
        }
        let p = &self.phases;
        for (name, v) in [
            ("physics.phases.settle_s", p.settle_s),
            ("physics.phases.approach_distance_m", p.approach_distance_m),
            ("physics.phases.hold_s", p.hold_s),
            ("physics.phases.lift_m", p.lift_m),
            ("physics.phases.carry_m", p.carry_m),
            ("physics.phases.drop_rise_m", p.drop_rise_m),
            ("physics.phases.slip_distance_m", p.slip_distance_m),
        ] {
            non_negative(name, v)?;
        }
        for (name, v) in [
            ("physics.phases.approach_s", p.approach_s),
            ("physics.phases.close_s", p.close_s),
            ("physics.phases.lift_s", p.lift_s),
            ("physics.phases.carry_s", p.carry_s),
            ("physics.phases.lower_s", p.lower_s),
            ("physics.phases.open_s", p.open_s),
            ("physics.phases.retreat_s", p.retreat_s),
            ("physics.phases.slip_ramp_s", p.slip_ramp_s),
            ("physics.phases.drop_open_s", p.drop_open_s),
        ] {
            positive(name, v)?;
        }
        Ok(())
    }

    /// The settings of run `seed`: the friction drawn within [`PhysicsConfig::friction_spread`]
    /// and the mass factor within [`PhysicsConfig::mass_spread`] (returned beside them, as the
    /// object's collider and mass are built once for every run), the same for the same seed.
    pub fn drawn(&self, seed: u64) -> (PhysicsConfig, f32) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0xf41c_7105_3a55);
        let mut spread = |fraction: f32| {
            if fraction > 0.0 {
                1.0 + rng.random_range(-fraction..=fraction)
            } else {
                1.0
            }
        };
        let friction = self.friction * spread(self.friction_spread);
        let mass_factor = spread(self.mass_spread);
        (
            PhysicsConfig {
                friction,
                ..self.clone()
            },
            mass_factor,
        )
    }

    /// Seconds of one physics step.
    pub fn dt(&self) -> f32 {
        1.0 / self.physics_rate_hz
    }
}
