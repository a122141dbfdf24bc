//! The named conditions of `inhand evaluate`: each a preset of `inhand simulate`'s flags,
//! applied on top of the matrix's base configuration. Conditions compose with `+`
//! (`joint-noise-1+large-motion` applies both, left to right).

use crate::sim::{SimConfig, TactileMode};
use crate::{Error, Result};

/// One named preset.
pub struct Preset {
    /// Its name on the command line.
    pub name: &'static str,
    /// What it simulates (the simulate flags it stands for).
    pub description: &'static str,
    apply: fn(&mut SimConfig),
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

    /// Every preset on its own, in [`PRESETS`] order (the default matrix's conditions).
    pub fn all() -> Vec<Condition> {
        PRESETS
            .iter()
            .enumerate()
            .map(|(i, p)| Condition {
                name: p.name.to_string(),
                presets: vec![i],
            })
            .collect()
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
