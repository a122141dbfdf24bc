//! Settings of the URDF loader ([`HandOptions`]): where `package://` meshes are searched,
//! which geometry (visual or collision) describes a link, and how its surface is sampled.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::mesh::DEFAULT_WELD_TOLERANCE;

/// Which URDF geometry elements describe a link's surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeometrySource {
    /// The `<visual>` elements where a link has any, else its `<collision>` elements.
    /// Visual meshes are usually the faithful surface (collision geometry is often boxes).
    #[default]
    Visual,
    /// The `<collision>` elements where a link has any, else its `<visual>` elements.
    Collision,
}

/// Options of [`crate::hand::HandModel::load_urdf`].
#[derive(Clone, Debug, PartialEq)]
pub struct HandOptions {
    /// Folders searched for `package://NAME/rest` meshes: each folder `P` is tried as
    /// `P/NAME/rest`, then `P/rest`; after them, every ancestor folder of the URDF that is
    /// named `NAME`. Default: empty (only the ancestors are searched).
    pub package_paths: Vec<PathBuf>,
    /// Visual or collision geometry. Default: [`GeometrySource::Visual`].
    pub geometry: GeometrySource,
    /// Target distance between surface samples of a link, metres. Default 0.005 m.
    pub sample_spacing: f32,
    /// Seed of the surface sampling (mixed with the link index, so links differ). Default 0.
    pub seed: u64,
    /// Vertex weld tolerance, metres, applied to every link mesh before it is checked for
    /// closedness (mesh files split along texture seams are closed only after welding).
    /// Default [`DEFAULT_WELD_TOLERANCE`].
    pub weld_tolerance: f32,
}

/// Default [`HandOptions::sample_spacing`], metres.
pub const DEFAULT_SAMPLE_SPACING: f32 = 0.005;

impl Default for HandOptions {
    fn default() -> Self {
        Self {
            package_paths: Vec::new(),
            geometry: GeometrySource::Visual,
            sample_spacing: DEFAULT_SAMPLE_SPACING,
            seed: 0,
            weld_tolerance: DEFAULT_WELD_TOLERANCE,
        }
    }
}

impl HandOptions {
    /// Checks the numeric options: spacing finite and > 0, weld tolerance finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        if !(self.sample_spacing.is_finite() && self.sample_spacing > 0.0) {
            return Err(Error::invalid(
                "HandOptions::sample_spacing",
                format!(
                    "{} m: must be a finite distance > 0 (default {DEFAULT_SAMPLE_SPACING} m)",
                    self.sample_spacing
                ),
            ));
        }
        if !(self.weld_tolerance.is_finite() && self.weld_tolerance >= 0.0) {
            return Err(Error::invalid(
                "HandOptions::weld_tolerance",
                format!(
                    "{} m: must be a finite distance >= 0 (default {DEFAULT_WELD_TOLERANCE} m)",
                    self.weld_tolerance
                ),
            ));
        }
        Ok(())
    }
}
