//! The bundled objects: a bottle like the paper's ketchup bottle, a box like its plastic box,
//! and a cup with a cavity. Object frame: origin at the bounding-box centre, z = symmetry
//! (or height) axis, metres.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::Vec3;

use super::shapes::{arc, fix_poles, join, line, revolve_z, rounded_box, ProfilePoint};
use crate::mesh::TriMesh;

/// Bottle height, metres (ketchup-bottle sized: 190 mm).
pub const BOTTLE_HEIGHT: f64 = 0.190;
/// Bottle body radius, metres (62 mm wide).
pub const BOTTLE_RADIUS: f64 = 0.031;
/// Box full extents x, y, z, metres.
pub const BOX_EXTENTS: [f64; 3] = [0.100, 0.060, 0.040];
/// Cup height, metres.
pub const CUP_HEIGHT: f64 = 0.095;
/// Cup outer radius at the rim, metres.
pub const CUP_RIM_RADIUS: f64 = 0.040;

/// Segments around the bottle axis (with the profile below: 15,616 triangles, close to the
/// 16k-triangle benchmark target of the YCB scans).
const BOTTLE_SEGMENTS: u32 = 128;

/// The bottle: rounded bottom edge, cylindrical body, smooth shoulder, neck and a cap with a
/// rounded top edge. Closed, outward, 15,616 triangles.
pub fn bottle() -> TriMesh {
    let (h, r) = (BOTTLE_HEIGHT, BOTTLE_RADIUS);
    let bottom_round = 0.006;
    let body_top = 0.115;
    let neck_bottom = 0.150;
    let neck_r = 0.013;
    let cap_bottom = 0.158;
    let cap_r = 0.016;
    let cap_round = 0.003;
    // Shoulder: r(t) = neck + (body - neck)(1 + cos πt)/2 is tangent to both cylinders.
    let shoulder: Vec<ProfilePoint> = (0..=14)
        .map(|k| {
            let t = k as f64 / 14.0;
            ProfilePoint {
                r: neck_r + (r - neck_r) * 0.5 * (1.0 + (PI * t).cos()),
                z: body_top + (neck_bottom - body_top) * t,
            }
        })
        .collect();
    let profile = join(&[
        line((0.0, 0.0), (r - bottom_round, 0.0), 4),
        arc(
            (r - bottom_round, bottom_round),
            bottom_round,
            -FRAC_PI_2,
            0.0,
            6,
        ),
        line((r, bottom_round), (r, body_top), 22),
        shoulder,
        line((neck_r, neck_bottom), (neck_r, cap_bottom), 2),
        line((neck_r, cap_bottom), (cap_r, cap_bottom), 1),
        line((cap_r, cap_bottom), (cap_r, h - cap_round), 6),
        arc(
            (cap_r - cap_round, h - cap_round),
            cap_round,
            0.0,
            FRAC_PI_2,
            4,
        ),
        line((cap_r - cap_round, h), (0.0, h), 3),
    ]);
    centred(revolve_z("bottle", &fix_poles(profile), BOTTLE_SEGMENTS))
}

/// The box: 100 x 60 x 40 mm with edges rounded by 4 mm (a moulded plastic box).
pub fn plastic_box() -> TriMesh {
    let half = BOX_EXTENTS.map(|e| 0.5 * e);
    rounded_box("box", half, 0.004, 0.004, 4)
}

/// The cup: a tapered outer wall, a rounded rim, an inner wall 4 mm inside it and an inner
/// floor 8 mm above the outer bottom. One closed genus-0 surface (the cavity is open to the
/// outside through the rim, so it is part of the outer surface).
pub fn cup() -> TriMesh {
    let h = CUP_HEIGHT;
    let rim_r = CUP_RIM_RADIUS;
    let base_r = 0.033;
    let wall = 0.004;
    let floor = 0.008;
    let foot_round = 0.004;
    let inner_round = 0.006;
    let rim_centre = (rim_r - 0.5 * wall, h - 0.5 * wall);
    // The inner wall runs parallel to the outer one, `wall` inside it.
    let inner_top = (rim_r - wall, h - 0.5 * wall);
    let inner_bottom_r = base_r - wall + (rim_r - base_r) * (floor + inner_round) / h;
    let profile = join(&[
        line((0.0, 0.0), (base_r - foot_round, 0.0), 6),
        arc(
            (base_r - foot_round, foot_round),
            foot_round,
            -FRAC_PI_2,
            0.0,
            4,
        ),
        line((base_r, foot_round), (rim_r, h - 0.5 * wall), 20),
        arc(rim_centre, 0.5 * wall, 0.0, PI, 6),
        line(inner_top, (inner_bottom_r, floor + inner_round), 18),
        arc(
            (inner_bottom_r - inner_round, floor + inner_round),
            inner_round,
            0.0,
            -FRAC_PI_2,
            4,
        ),
        line((inner_bottom_r - inner_round, floor), (0.0, floor), 6),
    ]);
    centred(revolve_z("cup", &fix_poles(profile), 96))
}

/// Moves a mesh so that its bounding-box centre is the origin.
fn centred(mut mesh: TriMesh) -> TriMesh {
    let (lo, hi) = mesh.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let centre = 0.5 * (lo + hi);
    for p in &mut mesh.positions {
        *p -= centre;
    }
    mesh
}
