//! The named conditions of `inhand evaluate`: each a preset of `inhand simulate`'s flags,
//! applied on top of the matrix's base configuration. Conditions compose with `+`
//! (`joint-noise-1+large-motion` applies both, left to right).
//!
//! The physics scenarios (`acquire`, `pick-place-physics`, `slip`, `drop`: a rapier3d truth,
//! [`crate::sim::physics`]) are presets too, composed like the others (`acquire+joint-noise`);
//! they lengthen the run to their phases when it is shorter. The default matrix
//! ([`DEFAULT_CONDITIONS`]) has every scripted preset alone and every physics scenario alone
//! and with the scripted conditions' joint noise (0.5°) and joint bias (2°): the noise and the
//! bias leave the truth as it is, so the three cells of a scenario share its simulations.

use crate::sim::{Scenario, SimConfig, TactileMode};
use crate::{Error, Result};

/// One named preset.
pub struct Preset {
    /// Its name on the command line.
    pub name: &'static str,
    /// What it simulates (the simulate flags it stands for).
    pub description: &'static str,
    apply: fn(&mut SimConfig),
}

/// `config` switched to the physics scenario `scenario`, at least as long as its phases.
fn physics(config: &mut SimConfig, scenario: Scenario) {
    config.scenario = scenario;
    config.seconds = config.seconds.max(config.physics_seconds());
}

impl Preset {
    /// Applies the preset to `config`.
    pub fn apply(&self, config: &mut SimConfig) {
        (self.apply)(config);
    }
}

/// Every preset, in the default matrix's column order.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "perfect",
        description: "perfect measurements",
        apply: |_| {},
    },
    Preset {
        name: "joint-noise",
        description: "--joint-noise-deg 0.5",
        apply: |c| c.joint_noise_deg = 0.5,
    },
    Preset {
        name: "joint-noise-1",
        description: "--joint-noise-deg 1",
        apply: |c| c.joint_noise_deg = 1.0,
    },
    Preset {
        name: "joint-bias",
        description: "--joint-bias-deg 2",
        apply: |c| c.joint_bias_deg = 2.0,
    },
    Preset {
        name: "noise-and-bias",
        description: "--joint-noise-deg 0.5 --joint-bias-deg 2",
        apply: |c| {
            c.joint_noise_deg = 0.5;
            c.joint_bias_deg = 2.0;
        },
    },
    // Twice the default motion (which is itself a 10° tilt and a 5 mm slide).
    Preset {
        name: "large-motion",
        description: "--tilt-deg 20 --slide-mm 10",
        apply: |c| {
            c.motion.tilt_deg = 20.0;
            c.motion.slide_mm = 10.0;
        },
    },
    Preset {
        name: "init-error",
        description: "--init-error-mm 10 --init-error-deg 10",
        apply: |c| {
            c.init_error_mm = 10.0;
            c.init_error_deg = 10.0;
        },
    },
    Preset {
        name: "wide-init",
        description: "--init-error-mm 20 --init-error-deg 20",
        apply: |c| {
            c.init_error_mm = 20.0;
            c.init_error_deg = 20.0;
        },
    },
    Preset {
        name: "tactile-faults",
        description: "--tactile-flip 0.05",
        apply: |c| c.faults.tactile_flip_probability = 0.05,
    },
    Preset {
        name: "dropouts",
        description: "--dropouts 0.1 --timing-jitter 0.2",
        apply: |c| {
            c.faults.dropout_fraction = 0.1;
            c.faults.timing_jitter = 0.2;
        },
    },
    Preset {
        name: "fingertip-tactile",
        description: "--tactile hand (only the hand's fingertip pads sense)",
        apply: |c| c.tactile = TactileMode::Hand,
    },
    Preset {
        name: "acquire",
        description: "--scenario acquire (physics truth)",
        apply: |c| physics(c, Scenario::Acquire),
    },
    Preset {
        name: "hold",
        description: "--scenario hold (physics truth: the held object pushed, turning and sliding in the grasp)",
        apply: |c| physics(c, Scenario::Hold),
    },
    Preset {
        name: "pick-place-physics",
        description: "--scenario pick-place-physics (physics truth)",
        apply: |c| physics(c, Scenario::PickPlacePhysics),
    },
    Preset {
        name: "slip",
        description: "--scenario slip (physics truth)",
        apply: |c| physics(c, Scenario::Slip),
    },
    Preset {
        name: "drop",
        description: "--scenario drop (physics truth)",
        apply: |c| physics(c, Scenario::Drop),
    },
];

/// The default matrix's conditions, in column order ([`Condition::all`]): every scripted
/// preset alone, then each physics scenario alone, with the joint noise and with the joint
/// bias of the scripted `joint-noise` and `joint-bias`.
pub const DEFAULT_CONDITIONS: &[&str] = &[
    "perfect",
    "joint-noise",
    "joint-noise-1",
    "joint-bias",
    "noise-and-bias",
    "large-motion",
    "init-error",
    "wide-init",
    "tactile-faults",
    "dropouts",
    "fingertip-tactile",
    "acquire",
    "acquire+joint-noise",
    "acquire+joint-bias",
    "hold",
    "hold+joint-noise",
    "hold+joint-bias",
    "pick-place-physics",
    "pick-place-physics+joint-noise",
    "pick-place-physics+joint-bias",
    "slip",
    "slip+joint-noise",
    "slip+joint-bias",
    "drop",
    "drop+joint-noise",
    "drop+joint-bias",
];

/// A condition: one preset or several joined by `+`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Condition {
    /// The name as given (`joint-noise-1+large-motion`).
    pub name: String,
    /// Indices into [`PRESETS`], applied in order.
    presets: Vec<usize>,
}

impl Condition {
    /// Parses `spec` (`name` or `name+name+...`); an unknown name is an error listing the
    /// known ones.
    pub fn parse(spec: &str) -> Result<Condition> {
        let mut presets = Vec::new();
        for part in spec.split('+') {
            let part = part.trim();
            let index = PRESETS.iter().position(|p| p.name == part).ok_or_else(|| {
                Error::invalid(
                    "--conditions",
                    format!(
                        "unknown condition '{part}' (known: {})",
                        PRESETS
                            .iter()
                            .map(|p| p.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
            presets.push(index);
        }
        Ok(Condition {
            name: spec.trim().to_string(),
            presets,
        })
    }

    /// The default matrix's conditions ([`DEFAULT_CONDITIONS`]), in its order.
    pub fn all() -> Vec<Condition> {
        DEFAULT_CONDITIONS
            .iter()
            .map(|name| Condition::parse(name).expect("the default conditions are presets"))
            .collect()
    }

    /// The scenario this condition simulates (the last preset that sets one wins, as
    /// [`Condition::apply`] applies them in order).
    pub fn scenario(&self) -> Scenario {
        self.apply(&SimConfig::default()).scenario
    }

    /// The simulate flags this condition stands for.
    pub fn description(&self) -> String {
        self.presets
            .iter()
            .map(|&i| PRESETS[i].description)
            .collect::<Vec<_>>()
            .join(" + ")
    }

    /// `base` with the condition's presets applied.
    pub fn apply(&self, base: &SimConfig) -> SimConfig {
        let mut config = base.clone();
        for &i in &self.presets {
            PRESETS[i].apply(&mut config);
        }
        config
    }
}

/// Parses a comma-separated list of conditions.
pub fn parse_conditions(list: &str) -> Result<Vec<Condition>> {
    let conditions: Vec<Condition> = list
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(Condition::parse)
        .collect::<Result<_>>()?;
    if conditions.is_empty() {
        return Err(Error::invalid(
            "--conditions",
            "name at least one condition",
        ));
    }
    Ok(conditions)
}
