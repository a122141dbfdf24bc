//! The bundled hand `inhand_hand`: an anthropomorphic right hand sized like the DLR Hand Arm
//! System / a human hand, with a thumb and three long fingers (index, middle, ring; the little
//! finger is left out to keep the link count, and so the weighing cost, down).
//!
//! Frames (base = palm link, metres, radians):
//! - origin at the centre of the palm; +x points from the wrist to the fingers, +z is the palm
//!   normal (the side the fingers flex towards), +y = z × x points away from the thumb (this is
//!   a right hand: the thumb sits on the −y side).
//! - every phalanx frame sits at its proximal joint with +x along the phalanx and +z on its
//!   pad side; every flexion axis is −y, so a positive angle curls the digit towards its pad.
//!
//! Kinematics per long finger: `<f>_abd` (abduction about +z, ±17°), `<f>_mcp` (proximal
//! flexion, 0..90°), `<f>_pip` (middle flexion, 0..90°) and `<f>_dip` (distal flexion,
//! coupled 1:1 to `<f>_pip` by `<mimic>`, as the DLR fingers couple their distal joints).
//! The thumb is fully actuated: `thumb_abd` (opposition: rotation about the palm's −x axis,
//! 0..100°, swinging the thumb from the palm plane to upright, opposing the fingers),
//! `thumb_mcp`, `thumb_pip`, `thumb_dip` (flexion). 16 joints, 13 actuated.

use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;

use super::shapes::{capsule_x, rounded_box};
use crate::mesh::TriMesh;

/// URDF robot name and folder name of the bundled hand.
pub const HAND_NAME: &str = "inhand_hand";
/// Palm full extents x (length), y (width), z (thickness), metres.
pub const PALM_EXTENTS: [f64; 3] = [0.090, 0.085, 0.025];
/// Rounding radius of the palm's edges, metres.
const PALM_ROUND: f64 = 0.010;
/// Segments around a phalanx axis.
const PHALANX_SEGMENTS: u32 = 24;
/// Abduction range of the long fingers, radians (±17°).
const ABDUCTION_LIMIT: f64 = 0.30;
/// Upper limit of the thumb opposition joint, radians (100°).
const OPPOSITION_LIMIT: f64 = 1.745;
/// Angle between the thumb at zero opposition and the palm's −y axis, towards +x, radians.
const THUMB_SPLAY: f64 = 0.26;

/// One phalanx: joint-to-joint (or joint-to-tip) length and radii at its two ends, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phalanx {
    /// Distance from its proximal joint to the next joint, or to the fingertip for the distal
    /// phalanx (then the rounded tip cap is inside this length).
    pub length: f64,
    /// Radius at the proximal joint.
    pub r_start: f64,
    /// Radius at the distal end.
    pub r_end: f64,
}

/// One digit: where it is mounted on the palm and its three phalanges.
#[derive(Clone, Debug, PartialEq)]
pub struct DigitSpec {
    /// Name prefix of its links and joints ("index", "thumb", ...).
    pub name: &'static str,
    /// Abduction / opposition joint position in the palm frame, metres.
    pub mount: [f64; 3],
    /// Proximal, middle, distal phalanx.
    pub phalanges: [Phalanx; 3],
    /// Whether this is the thumb (opposition joint, no mimic coupling).
    pub thumb: bool,
}

/// The four digits of the bundled hand, thumb first.
pub fn digits() -> Vec<DigitSpec> {
    let ph = |length, r_start, r_end| Phalanx {
        length,
        r_start,
        r_end,
    };
    // Distal lengths include the rounded tip, so the cap radius is the end radius.
    let finger = |name, y, scale: f64| DigitSpec {
        name,
        mount: [0.044, y, 0.0],
        phalanges: [
            ph(0.045 * scale, 0.0095, 0.0090),
            ph(0.027 * scale, 0.0090, 0.0085),
            ph(0.022 * scale, 0.0085, 0.0075),
        ],
        thumb: false,
    };
    vec![
        DigitSpec {
            name: "thumb",
            mount: [-0.008, -0.034, 0.0],
            phalanges: [
                ph(0.042, 0.0105, 0.0100),
                ph(0.030, 0.0100, 0.0095),
                ph(0.025, 0.0095, 0.0085),
            ],
            thumb: true,
        },
        finger("index", -0.021, 0.96),
        finger("middle", 0.0, 1.0),
        finger("ring", 0.021, 0.95),
    ]
}

/// Link names that carry a mesh, in URDF order, with their meshes (link frame, metres).
pub fn link_meshes() -> Vec<(String, TriMesh)> {
    let half = PALM_EXTENTS.map(|e| 0.5 * e);
    let mut out = vec![(
        "palm".to_string(),
        rounded_box("palm", half, PALM_ROUND, 0.005, 5),
    )];
    for digit in digits() {
        for (phalanx, part) in digit.phalanges.iter().zip(PHALANX_NAMES) {
            let name = format!("{}_{part}", digit.name);
            // The distal length ends at the tip: the cap sphere is centred one radius before it.
            let axis_length = if part == "distal" {
                phalanx.length - phalanx.r_end
            } else {
                phalanx.length
            };
            let mesh = capsule_x(
                &name,
                phalanx.r_start,
                phalanx.r_end,
                axis_length,
                PHALANX_SEGMENTS,
            );
            out.push((name, mesh));
        }
    }
    out
}

/// Phalanx link name suffixes, proximal first.
pub const PHALANX_NAMES: [&str; 3] = ["proximal", "middle", "distal"];

/// The URDF text of the bundled hand; meshes are referenced as `meshes/<link>.obj`, relative
/// to the URDF file.
pub fn urdf() -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<!-- Generated by `inhand generate-assets` (src/assets_gen/hand.rs): do not edit.\n",
    );
    s.push_str(
        "     Frames: base = palm centre, +x towards the fingers, +z palm normal (fingers flex\n",
    );
    s.push_str(
        "     towards +z), thumb on -y (right hand). Metres, radians. Licence: as the crate. -->\n",
    );
    let _ = writeln!(s, "<robot name=\"{HAND_NAME}\">");
    link(&mut s, "palm", true);
    for digit in digits() {
        let d = digit.name;
        let knuckle = format!("{d}_knuckle");
        link(&mut s, &knuckle, false);
        if digit.thumb {
            // Thumb mount frame: x along the thumb, z its pad; at zero opposition the thumb lies
            // in the palm plane pointing out of the −y edge, splayed towards the fingers.
            let (sn, cs) = THUMB_SPLAY.sin_cos();
            let x = [sn, -cs, 0.0];
            let y = [0.0, 0.0, -1.0];
            let z = [cs, sn, 0.0];
            let rpy = rpy_from_axes(x, y, z);
            // The opposition axis is the palm's −x axis, written in the mount frame.
            let axis = [-x[0], -y[0], -z[0]];
            joint(
                &mut s,
                &format!("{d}_abd"),
                "palm",
                &knuckle,
                digit.mount,
                rpy,
                axis,
                (0.0, OPPOSITION_LIMIT),
                None,
            );
        } else {
            joint(
                &mut s,
                &format!("{d}_abd"),
                "palm",
                &knuckle,
                digit.mount,
                [0.0; 3],
                [0.0, 0.0, 1.0],
                (-ABDUCTION_LIMIT, ABDUCTION_LIMIT),
                None,
            );
        }
        let mut parent = knuckle;
        let mut offset = 0.0;
        for (k, (part, jname)) in PHALANX_NAMES.iter().zip(["mcp", "pip", "dip"]).enumerate() {
            let child = format!("{d}_{part}");
            link(&mut s, &child, true);
            let mimic = (!digit.thumb && jname == "dip").then(|| format!("{d}_pip"));
            joint(
                &mut s,
                &format!("{d}_{jname}"),
                &parent,
                &child,
                [offset, 0.0, 0.0],
                [0.0; 3],
                [0.0, -1.0, 0.0],
                (0.0, FRAC_PI_2),
                mimic.as_deref(),
            );
            offset = digit.phalanges[k].length;
            parent = child;
        }
    }
    s.push_str("</robot>\n");
    s
}

/// Writes a `<link>`; with `mesh`, a visual and a collision on `meshes/<name>.obj`.
fn link(s: &mut String, name: &str, mesh: bool) {
    if !mesh {
        let _ = writeln!(s, "  <link name=\"{name}\"/>");
        return;
    }
    let _ = writeln!(s, "  <link name=\"{name}\">");
    for tag in ["visual", "collision"] {
        let _ = writeln!(s, "    <{tag}>");
        let _ = writeln!(s, "      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>");
        let _ = writeln!(
            s,
            "      <geometry><mesh filename=\"meshes/{name}.obj\"/></geometry>"
        );
        let _ = writeln!(s, "    </{tag}>");
    }
    let _ = writeln!(s, "  </link>");
}

/// Writes a revolute `<joint>`.
#[allow(clippy::too_many_arguments)]
fn joint(
    s: &mut String,
    name: &str,
    parent: &str,
    child: &str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: (f64, f64),
    mimic: Option<&str>,
) {
    let _ = writeln!(s, "  <joint name=\"{name}\" type=\"revolute\">");
    let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
    let _ = writeln!(s, "    <child link=\"{child}\"/>");
    let _ = writeln!(
        s,
        "    <origin xyz=\"{}\" rpy=\"{}\"/>",
        num3(xyz),
        num3(rpy)
    );
    let _ = writeln!(s, "    <axis xyz=\"{}\"/>", num3(axis));
    let _ = writeln!(
        s,
        "    <limit lower=\"{}\" upper=\"{}\" effort=\"5\" velocity=\"3\"/>",
        num(limits.0),
        num(limits.1)
    );
    if let Some(followed) = mimic {
        let _ = writeln!(
            s,
            "    <mimic joint=\"{followed}\" multiplier=\"1\" offset=\"0\"/>"
        );
    }
    let _ = writeln!(s, "  </joint>");
}

/// URDF roll-pitch-yaw (fixed axes X, Y, Z: `R = Rz(yaw) Ry(pitch) Rx(roll)`) of the
/// rotation whose columns are the unit axes `x`, `y`, `z`.
fn rpy_from_axes(x: [f64; 3], y: [f64; 3], z: [f64; 3]) -> [f64; 3] {
    // R[row][col]: column 0 = x, 1 = y, 2 = z.
    let r = |row: usize, col: usize| [x, y, z][col][row];
    let pitch = (-r(2, 0)).clamp(-1.0, 1.0).asin();
    let roll = r(2, 1).atan2(r(2, 2));
    let yaw = r(1, 0).atan2(r(0, 0));
    [roll, pitch, yaw]
}

/// A number with 6 decimals, trailing zeros trimmed ("0.044", "-1.570796", "0").
fn num(v: f64) -> String {
    let text = format!("{:.6}", v + 0.0);
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

fn num3(v: [f64; 3]) -> String {
    format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]))
}
