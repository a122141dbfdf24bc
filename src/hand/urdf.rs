//! URDF parsing: the XML (through roxmltree, which keeps line numbers) into plain
//! "raw" records of links, geometry elements and joints, with names still unresolved.
//! Every error names the file, the 1-based line of the offending element and the element.
//!
//! Supported: `<link>` with `<visual>`/`<collision>` (`<origin xyz rpy>`, `<geometry>` with
//! `<mesh filename scale>`, `<box size>`, `<cylinder radius length>`, `<sphere radius>`);
//! `<joint>` of type revolute, continuous, prismatic, fixed with `<origin>`, `<axis xyz>`
//! (default `1 0 0`, normalised), `<limit lower upper>` (required for revolute and
//! prismatic, ignored for continuous and fixed) and `<mimic joint multiplier offset>`.
//! Other elements (`inertial`, `material`, `transmission`, `gazebo`, ...) are ignored.

use std::path::{Path, PathBuf};

use glam::Vec3;
use roxmltree::{Document, Node};

use super::JointKind;
use crate::error::{Error, Result};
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
        let values: Option<Vec<f32>> = text.split_whitespace().map(parse_number).collect();
        match values {
            Some(v) if v.len() == 3 => Ok(Some(Vec3::new(v[0], v[1], v[2]))),
            _ => Err(self.bad_number(node, name, what, text)),
        }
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
    let doc = Document::parse(text).map_err(|e| {
        urdf_error(
            path,
            Some(e.pos().row as usize),
            format!("not well-formed XML: {e}"),
        )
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
    let xyz = ctx.vec3(origin, "xyz", what)?.unwrap_or(Vec3::ZERO);
    let rpy = ctx.vec3(origin, "rpy", what)?.unwrap_or(Vec3::ZERO);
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
            Some(v) if v > 0.0 => Ok(v),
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

fn parse_joint(ctx: &Ctx, node: Node) -> Result<RawJoint> {
    let name = ctx.attr(node, "name", "joint")?.to_owned();
    let what = format!("joint '{name}'");
    let kind = match ctx.attr(node, "type", &what)? {
        "revolute" => JointKind::Revolute,
        "continuous" => JointKind::Continuous,
        "prismatic" => JointKind::Prismatic,
        "fixed" => JointKind::Fixed,
        t @ ("floating" | "planar") => {
            return Err(ctx.err(
                node,
                format!(
                    "{what}: type '{t}' is not supported (a hand is a tree of revolute, \
                     continuous, prismatic and fixed joints)"
                ),
            ))
        }
        t => {
            return Err(ctx.err(
                node,
                format!(
                    "{what}: unknown type '{t}' (expected revolute, continuous, prismatic or fixed)"
                ),
            ))
        }
    };
    let link_of = |tag: &str| -> Result<String> {
        let n =
            child(node, tag).ok_or_else(|| ctx.err(node, format!("{what}: no <{tag}> element")))?;
        Ok(ctx.attr(n, "link", &what)?.to_owned())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = parse_origin(ctx, node, &what)?;

    let axis = match child(node, "axis") {
        Some(a) if kind != JointKind::Fixed => {
            let v = ctx.vec3(a, "xyz", &what)?.unwrap_or(Vec3::X);
            if v.length() < 1e-9 {
                return Err(ctx.err(a, format!("{what}: axis {v} has zero length")));
            }
            v.normalize()
        }
        _ => Vec3::X,
    };

    let (lower, upper) = match kind {
        JointKind::Revolute | JointKind::Prismatic => parse_limits(ctx, node, &what)?,
        JointKind::Continuous => (f32::NEG_INFINITY, f32::INFINITY),
        JointKind::Fixed => (0.0, 0.0),
    };

    let mimic = match child(node, "mimic") {
        None => None,
        Some(m) if kind == JointKind::Fixed => {
            return Err(ctx.err(
                m,
                format!("{what}: a fixed joint cannot mimic another joint"),
            ))
        }
        Some(m) => Some(RawMimic {
            joint: ctx.attr(m, "joint", &what)?.to_owned(),
            multiplier: ctx.number(m, "multiplier", &what)?.unwrap_or(1.0),
            offset: ctx.number(m, "offset", &what)?.unwrap_or(0.0),
            line: ctx.line(m),
        }),
    };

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
    })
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
    if lower > upper {
        return Err(ctx.err(
            limit,
            format!("{what}: limit lower {lower} is above upper {upper}"),
        ));
    }
    Ok((lower, upper))
}
