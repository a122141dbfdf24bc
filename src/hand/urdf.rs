//! URDF parsing: the XML (through roxmltree, which keeps line numbers) into plain
//! "raw" records of links, geometry elements and joints, with names still unresolved.
//! Every error names the file, the 1-based line of the offending element and the element.
//!
//! Supported: `<link>` with `<visual>`/`<collision>` (`<origin xyz rpy>`, `<geometry>` with
//! `<mesh filename scale>`, `<box size>`, `<cylinder radius length>`, `<sphere radius>`);
//! `<joint>` of type revolute, continuous, prismatic, fixed with `<origin>`, `<axis xyz>`
//! (default `1 0 0`, normalised), `<limit lower upper>` (required for revolute and
//! prismatic, ignored for continuous and fixed; its optional `effort` is kept for every joint)
//! and `<mimic joint multiplier offset>`.
//! Other elements (`inertial`, `material`, `transmission`, `gazebo`, ...) are ignored.
//!
//! Ranges ([`crate::limits`]): nesting at most [`MAX_XML_DEPTH`] elements deep (checked
//! before parsing); `xyz` and primitive sizes within [`MAX_COORDINATE_M`]; `rpy`, limits and
//! mimic offsets within [`MAX_JOINT_VALUE`]; mesh scales within [`SCALE_RANGE`]; mimic
//! multipliers within [`MAX_MIMIC_MULTIPLIER`]. An axis may have any finite length (it is
//! normalised in `f64`, so `0 -1e20 0` is the unit −y axis), but not zero.

use std::path::{Path, PathBuf};

use glam::Vec3;
use roxmltree::{Document, Node};

use super::xml_depth::too_deep;
use super::JointKind;
use crate::error::{Error, Result};
use crate::limits::{
    within, MAX_COORDINATE_M, MAX_JOINT_VALUE, MAX_MIMIC_MULTIPLIER, MAX_XML_DEPTH, SCALE_RANGE,
};
use crate::pose::Pose;

/// A parsed robot, names unresolved.
#[derive(Clone, Debug)]
pub(crate) struct RawRobot {
    pub name: String,
    pub links: Vec<RawLink>,
    pub joints: Vec<RawJoint>,
}

/// A parsed `<link>`.
#[derive(Clone, Debug)]
pub(crate) struct RawLink {
    pub name: String,
    pub line: usize,
    pub visuals: Vec<RawGeometry>,
    pub collisions: Vec<RawGeometry>,
}

/// A parsed `<visual>` or `<collision>`.
#[derive(Clone, Debug)]
pub(crate) struct RawGeometry {
    /// Element frame in the link frame.
    pub origin: Pose,
    pub shape: Shape,
    /// Line of the `<geometry>` child (mesh, box, ...).
    pub line: usize,
}

/// A URDF geometry.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Shape {
    /// `<mesh filename scale>`, filename as written.
    Mesh { filename: String, scale: Vec3 },
    /// `<box size>`: full extents, metres.
    Box { size: Vec3 },
    /// `<cylinder radius length>`: axis z, centred.
    Cylinder { radius: f32, length: f32 },
    /// `<sphere radius>`.
    Sphere { radius: f32 },
}

/// A parsed `<joint>`.
#[derive(Clone, Debug)]
pub(crate) struct RawJoint {
    pub name: String,
    pub line: usize,
    pub kind: JointKind,
    pub parent: String,
    pub child: String,
    pub origin: Pose,
    pub axis: Vec3,
    pub lower: f32,
    pub upper: f32,
    pub mimic: Option<RawMimic>,
    /// `<limit effort>`, when given (any joint type).
    pub effort: Option<f32>,
}

/// A parsed `<mimic>`.
#[derive(Clone, Debug)]
pub(crate) struct RawMimic {
    pub joint: String,
    pub multiplier: f32,
    pub offset: f32,
    pub line: usize,
}

/// Error and line helpers bound to one document.
pub(crate) struct Ctx<'a, 'input> {
    pub path: &'a Path,
    pub doc: &'a Document<'input>,
}

impl Ctx<'_, '_> {
    /// 1-based line of a node.
    pub fn line(&self, node: Node) -> usize {
        self.doc.text_pos_at(node.range().start).row as usize
    }

    /// An [`Error::Urdf`] at `node`.
    pub fn err(&self, node: Node, reason: impl Into<String>) -> Error {
        urdf_error(self.path, Some(self.line(node)), reason)
    }

    /// A required attribute.
    fn attr<'n>(&self, node: Node<'n, '_>, name: &str, what: &str) -> Result<&'n str> {
        node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                format!(
                    "{what}: <{}> has no '{name}' attribute",
                    node.tag_name().name()
                ),
            )
        })
    }

    /// A finite number in attribute `name`, or `None` when absent.
    fn number(&self, node: Node, name: &str, what: &str) -> Result<Option<f32>> {
        let Some(text) = node.attribute(name) else {
            return Ok(None);
        };
        parse_number(text.trim())
            .map(Some)
            .ok_or_else(|| self.bad_number(node, name, what, text))
    }

    /// Three finite numbers in attribute `name`, or `None` when absent.
    fn vec3(&self, node: Node, name: &str, what: &str) -> Result<Option<Vec3>> {
        let Some(text) = node.attribute(name) else {
            return Ok(None);
        };
        let mut values = [0.0f32; 3];
        let mut tokens = text.split_whitespace();
        for slot in &mut values {
            *slot = tokens
                .next()
                .and_then(parse_number)
                .ok_or_else(|| self.bad_number(node, name, what, text))?;
        }
        if tokens.next().is_some() {
            return Err(self.bad_number(node, name, what, text));
        }
        Ok(Some(Vec3::from_array(values)))
    }

    /// A number of attribute `name` checked against `|v| <= max`, `unit` for the message.
    fn bounded(
        &self,
        node: Node,
        name: &str,
        what: &str,
        v: f32,
        max: f32,
        unit: &str,
    ) -> Result<f32> {
        if within(v, max) {
            return Ok(v);
        }
        Err(self.err(
            node,
            format!(
                "{what}: <{}> '{name}' {v} is beyond the {max}{unit} accepted \
                 (inhand::limits)",
                node.tag_name().name()
            ),
        ))
    }

    /// [`Ctx::vec3`] with every component within `max`.
    fn bounded_vec3(
        &self,
        node: Node,
        name: &str,
        what: &str,
        max: f32,
        unit: &str,
    ) -> Result<Option<Vec3>> {
        let Some(v) = self.vec3(node, name, what)? else {
            return Ok(None);
        };
        for c in v.to_array() {
            self.bounded(node, name, what, c, max, unit)?;
        }
        Ok(Some(v))
    }

    fn bad_number(&self, node: Node, name: &str, what: &str, text: &str) -> Error {
        let expected = if matches!(name, "xyz" | "rpy" | "size" | "scale") {
            "three finite numbers"
        } else {
            "a finite number"
        };
        self.err(
            node,
            format!(
                "{what}: <{}> attribute '{name}' is \"{text}\", expected {expected}",
                node.tag_name().name()
            ),
        )
    }
}

/// An [`Error::Urdf`].
pub(crate) fn urdf_error(path: &Path, line: Option<usize>, reason: impl Into<String>) -> Error {
    Error::Urdf {
        path: PathBuf::from(path),
        line,
        reason: reason.into(),
    }
}

fn parse_number(text: &str) -> Option<f32> {
    text.parse::<f32>().ok().filter(|v| v.is_finite())
}

fn children<'a, 'input>(
    node: Node<'a, 'input>,
    tag: &'a str,
) -> impl Iterator<Item = Node<'a, 'input>> + 'a {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

fn child<'a, 'input>(node: Node<'a, 'input>, tag: &'a str) -> Option<Node<'a, 'input>> {
    children(node, tag).next()
}

/// Parses URDF text (`path` only names the file in errors).
pub(crate) fn parse(path: &Path, text: &str) -> Result<RawRobot> {
    if let Some(line) = too_deep(text, MAX_XML_DEPTH) {
        return Err(urdf_error(
            path,
            Some(line),
            format!(
                "elements nested more than {MAX_XML_DEPTH} deep (inhand::limits::MAX_XML_DEPTH; \
                 a URDF needs about 5)"
            ),
        ));
    }
    let doc = Document::parse(text).map_err(|e| {
        // The end of the text has no position of its own: name the last line.
        // The end of the text has no position of its own: name the last line.
        let at_end = matches!(
            e,
            roxmltree::Error::UnexpectedEndOfStream | roxmltree::Error::UnclosedRootNode
        );
        let line = if at_end {
            text.lines().count().max(1)
        } else {
            e.pos().row as usize
        };
        let reason = if at_end {
            format!("not well-formed XML: {e} (the file ends inside an element: truncated?)")
        } else {
            format!("not well-formed XML: {e}")
        };
        urdf_error(path, Some(line), reason)
    })?;
    let ctx = Ctx { path, doc: &doc };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(ctx.err(
            robot,
            format!(
                "the root element is <{}>, expected <robot>",
                robot.tag_name().name()
            ),
        ));
    }
    // An unnamed robot is harmless: fall back to the file stem.
    let name = robot
        .attribute("name")
        .map(str::to_owned)
        .unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
    let links = children(robot, "link")
        .map(|n| parse_link(&ctx, n))
        .collect::<Result<Vec<_>>>()?;
    let joints = children(robot, "joint")
        .map(|n| parse_joint(&ctx, n))
        .collect::<Result<Vec<_>>>()?;
    Ok(RawRobot {
        name,
        links,
        joints,
    })
}

/// `<origin xyz rpy>` child of `node`; identity when absent.
fn parse_origin(ctx: &Ctx, node: Node, what: &str) -> Result<Pose> {
    let Some(origin) = child(node, "origin") else {
        return Ok(Pose::IDENTITY);
    };
    let xyz = ctx
        .bounded_vec3(origin, "xyz", what, MAX_COORDINATE_M, " m")?
        .unwrap_or(Vec3::ZERO);
    let rpy = ctx
        .bounded_vec3(origin, "rpy", what, MAX_JOINT_VALUE, " rad")?
        .unwrap_or(Vec3::ZERO);
    Ok(Pose::from_xyz_rpy(xyz.to_array(), rpy.to_array()))
}

fn parse_link(ctx: &Ctx, node: Node) -> Result<RawLink> {
    let name = ctx.attr(node, "name", "link")?.to_owned();
    let mut visuals = Vec::new();
    for v in children(node, "visual") {
        visuals.push(parse_geometry(ctx, v, &format!("link '{name}' visual"))?);
    }
    let mut collisions = Vec::new();
    for c in children(node, "collision") {
        collisions.push(parse_geometry(ctx, c, &format!("link '{name}' collision"))?);
    }
    Ok(RawLink {
        line: ctx.line(node),
        name,
        visuals,
        collisions,
    })
}

fn parse_geometry(ctx: &Ctx, node: Node, what: &str) -> Result<RawGeometry> {
    let origin = parse_origin(ctx, node, what)?;
    let geometry = child(node, "geometry")
        .ok_or_else(|| ctx.err(node, format!("{what}: no <geometry> element")))?;
    let shape_node = geometry
        .children()
        .find(|c| c.is_element())
        .ok_or_else(|| ctx.err(geometry, format!("{what}: <geometry> is empty")))?;
    let positive = |name: &str| -> Result<f32> {
        match ctx.number(shape_node, name, what)? {
            Some(v) if v > 0.0 => ctx.bounded(shape_node, name, what, v, MAX_COORDINATE_M, " m"),
            Some(v) => Err(ctx.err(shape_node, format!("{what}: '{name}' is {v}, must be > 0"))),
            None => Err(ctx.err(
                shape_node,
                format!(
                    "{what}: <{}> has no '{name}' attribute",
                    shape_node.tag_name().name()
                ),
            )),
        }
    };
    let shape = match shape_node.tag_name().name() {
        "mesh" => {
            let filename = ctx.attr(shape_node, "filename", what)?.trim().to_owned();
            let scale = ctx.vec3(shape_node, "scale", what)?.unwrap_or(Vec3::ONE);
            if scale.cmpeq(Vec3::ZERO).any() {
                return Err(ctx.err(
                    shape_node,
                    format!("{what}: mesh scale {scale} has a zero component"),
                ));
            }
            let (lo, hi) = SCALE_RANGE;
            if scale.abs().cmplt(Vec3::splat(lo)).any() || scale.abs().cmpgt(Vec3::splat(hi)).any()
            {
                return Err(ctx.err(
                    shape_node,
                    format!(
                        "{what}: mesh scale {scale} has a component outside [{lo:e}, {hi:e}] in \
                         magnitude (inhand::limits::SCALE_RANGE)"
                    ),
                ));
            }
            Shape::Mesh { filename, scale }
        }
        "box" => {
            let size = ctx.vec3(shape_node, "size", what)?.ok_or_else(|| {
                ctx.err(shape_node, format!("{what}: <box> has no 'size' attribute"))
            })?;
            if size.cmple(Vec3::ZERO).any() {
                return Err(ctx.err(
                    shape_node,
                    format!("{what}: box size {size} must be > 0 in x, y and z"),
                ));
            }
            for c in size.to_array() {
                ctx.bounded(shape_node, "size", what, c, MAX_COORDINATE_M, " m")?;
            }
            Shape::Box { size }
        }
        "cylinder" => Shape::Cylinder {
            radius: positive("radius")?,
            length: positive("length")?,
        },
        "sphere" => Shape::Sphere {
            radius: positive("radius")?,
        },
        other => {
            return Err(ctx.err(
                shape_node,
                format!(
                    "{what}: unknown geometry <{other}> (expected mesh, box, cylinder or sphere)"
                ),
            ))
        }
    };
    Ok(RawGeometry {
        origin,
        shape,
        line: ctx.line(shape_node),
    })
}

/// A `<joint>`: its type, parent and child links, origin, axis, limits, effort and mimic.
fn parse_joint(ctx: &Ctx, node: Node) -> Result<RawJoint> {
    let name = ctx.attr(node, "name", "joint")?.to_owned();
    let what = format!("joint '{name}'");
    let kind = parse_joint_kind(ctx, node, &what)?;
    let link_of = |tag: &str| -> Result<String> {
        let n =
            child(node, tag).ok_or_else(|| ctx.err(node, format!("{what}: no <{tag}> element")))?;
        Ok(ctx.attr(n, "link", &what)?.to_owned())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = parse_origin(ctx, node, &what)?;
    let axis = parse_axis(ctx, node, kind, &what)?;
    let (lower, upper) = match kind {
        JointKind::Revolute | JointKind::Prismatic => parse_limits(ctx, node, &what)?,
        JointKind::Continuous => (f32::NEG_INFINITY, f32::INFINITY),
        JointKind::Fixed => (0.0, 0.0),
    };
    let effort = parse_effort(ctx, node, &what)?;
    let mimic = parse_mimic(ctx, node, kind, &what)?;
    Ok(RawJoint {
        line: ctx.line(node),
        name,
        kind,
        parent,
        child: child_link,
        origin,
        axis,
        lower,
        upper,
        mimic,
        effort,
    })
}

/// The joint's `type`: revolute, continuous, prismatic or fixed (floating and planar are
/// refused).
fn parse_joint_kind(ctx: &Ctx, node: Node, what: &str) -> Result<JointKind> {
    match ctx.attr(node, "type", what)? {
        "revolute" => Ok(JointKind::Revolute),
        "continuous" => Ok(JointKind::Continuous),
        "prismatic" => Ok(JointKind::Prismatic),
        "fixed" => Ok(JointKind::Fixed),
        t @ ("floating" | "planar") => Err(ctx.err(
            node,
            format!(
                "{what}: type '{t}' is not supported (a hand is a tree of revolute, \
                 continuous, prismatic and fixed joints)"
            ),
        )),
        t => Err(ctx.err(
            node,
            format!(
                "{what}: unknown type '{t}' (expected revolute, continuous, prismatic or fixed)"
            ),
        )),
    }
}

/// `<axis xyz>` normalised (default x; a fixed joint's axis is ignored), refusing a zero axis.
fn parse_axis(ctx: &Ctx, node: Node, kind: JointKind, what: &str) -> Result<Vec3> {
    match child(node, "axis") {
        Some(a) if kind != JointKind::Fixed => {
            let v = ctx.vec3(a, "xyz", what)?.unwrap_or(Vec3::X);
            // In f64: the squared length of a finite f32 vector cannot overflow there.
            let length = v.as_dvec3().length();
            if length < 1e-9 {
                return Err(ctx.err(a, format!("{what}: axis {v} has zero length")));
            }
            Ok((v.as_dvec3() / length).as_vec3())
        }
        _ => Ok(Vec3::X),
    }
}

/// `<limit effort>` if given (any joint type), refusing a negative one.
fn parse_effort(ctx: &Ctx, node: Node, what: &str) -> Result<Option<f32>> {
    match child(node, "limit") {
        Some(limit) => match ctx.number(limit, "effort", what)? {
            Some(e) if e < 0.0 => Err(ctx.err(
                limit,
                format!("{what}: limit effort {e} is negative (an actuator's largest torque or force is >= 0)"),
            )),
            e => Ok(e),
        },
        None => Ok(None),
    }
}

/// `<mimic joint multiplier offset>` if given (multiplier 1 and offset 0 by default, both
/// bounded), refused on a fixed joint.
fn parse_mimic(ctx: &Ctx, node: Node, kind: JointKind, what: &str) -> Result<Option<RawMimic>> {
    match child(node, "mimic") {
        None => Ok(None),
        Some(m) if kind == JointKind::Fixed => Err(ctx.err(
            m,
            format!("{what}: a fixed joint cannot mimic another joint"),
        )),
        Some(m) => {
            let multiplier = ctx.number(m, "multiplier", what)?.unwrap_or(1.0);
            let offset = ctx.number(m, "offset", what)?.unwrap_or(0.0);
            Ok(Some(RawMimic {
                joint: ctx.attr(m, "joint", what)?.to_owned(),
                multiplier: ctx.bounded(
                    m,
                    "multiplier",
                    what,
                    multiplier,
                    MAX_MIMIC_MULTIPLIER,
                    "",
                )?,
                offset: ctx.bounded(m, "offset", what, offset, MAX_JOINT_VALUE, " rad or m")?,
                line: ctx.line(m),
            }))
        }
    }
}

/// `<limit lower upper>` of a revolute or prismatic joint: both required, lower <= upper.
fn parse_limits(ctx: &Ctx, node: Node, what: &str) -> Result<(f32, f32)> {
    let limit = child(node, "limit").ok_or_else(|| {
        ctx.err(
            node,
            format!(
                "{what}: a revolute or prismatic joint needs <limit lower=\"..\" upper=\"..\"/>"
            ),
        )
    })?;
    let get = |name: &str| -> Result<f32> {
        ctx.number(limit, name, what)?.ok_or_else(|| {
            ctx.err(
                limit,
                format!("{what}: <limit> has no '{name}' attribute (lower and upper are required)"),
            )
        })
    };
    let (lower, upper) = (get("lower")?, get("upper")?);
    for (name, v) in [("lower", lower), ("upper", upper)] {
        ctx.bounded(limit, name, what, v, MAX_JOINT_VALUE, " rad or m")?;
    }
    if lower > upper {
        return Err(ctx.err(
            limit,
            format!("{what}: limit lower {lower} is above upper {upper}"),
        ));
    }
    Ok((lower, upper))
}
