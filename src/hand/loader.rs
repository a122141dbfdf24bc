//! [`HandModel::load_urdf`]: parse, order the tree, resolve mimics, build link geometry and
//! the default tactile sensors.

use std::path::Path;

use super::geometry::{build_link_geometry, MeshCache};
use super::options::HandOptions;
use super::tree::{order, Tree};
use super::urdf::{parse, urdf_error, RawJoint, RawMimic, RawRobot};
use super::{HandModel, Joint, JointKind, Link, Mimic};
use crate::error::Result;
use crate::limits::{read_text, MAX_JOINT_VALUE, MAX_MIMIC_MULTIPLIER, MAX_URDF_FILE_BYTES};

impl HandModel {
    /// Loads a hand from a URDF file.
    ///
    /// Links are ordered root first, each after its parent (depth-first, children in
    /// document order); joints likewise. The actuated joints (non-fixed, no mimic) keep URDF
    /// document order: that is the order of every joint vector. Each link's surface is its
    /// visual (or collision, see [`HandOptions::geometry`]) geometry merged, welded and
    /// sampled. The default tactile sensors are set ([`HandModel::default_sensors`]).
    ///
    /// Errors name the file and line: malformed XML or numbers, nesting deeper than
    /// [`crate::limits::MAX_XML_DEPTH`], a number outside its range ([`crate::limits`]),
    /// unsupported joint types, missing limits, zero axes, unknown links or mimic joints, mimic
    /// chains whose composed multiplier exceeds [`crate::limits::MAX_MIMIC_MULTIPLIER`], a
    /// link with two parents, a cycle, no or several roots, missing mesh files
    /// ([`crate::Error::MissingFile`]). Only a regular file of at most
    /// [`crate::limits::MAX_URDF_FILE_BYTES`] is read.
    pub fn load_urdf(path: &Path, options: &HandOptions) -> Result<HandModel> {
        options.validate()?;
        let text = read_text(path, MAX_URDF_FILE_BYTES, "URDF")?;
        Self::from_urdf_str(path, &text, options)
    }

    /// [`HandModel::load_urdf`] from URDF text already read: `path` names the file in errors
    /// and is the folder relative mesh files are found from. What the fuzz target runs.
    ///
    /// # Errors
    /// Those of [`HandModel::load_urdf`] but the reading of the URDF itself.
    pub fn from_urdf_str(path: &Path, text: &str, options: &HandOptions) -> Result<HandModel> {
        options.validate()?;
        if text.len() as u64 > MAX_URDF_FILE_BYTES {
            return Err(urdf_error(
                path,
                None,
                format!(
                    "{} bytes exceed the limit of {MAX_URDF_FILE_BYTES}",
                    text.len()
                ),
            ));
        }
        let raw = parse(path, text)?;
        let tree = order(path, &raw)?;
        let link_final = final_index(&tree.link_order);
        let joint_final = final_index(&tree.joint_order);
        let joints = build_joints(path, &raw, &tree, &link_final, &joint_final)?;
        check_mimic_chains(path, &raw.joints, &joint_final, &joints)?;
        let actuated = raw
            .joints
            .iter()
            .enumerate()
            .filter(|(_, rj)| rj.kind != JointKind::Fixed && rj.mimic.is_none())
            .map(|(j, _)| joint_final[j])
            .collect();
        let links = build_links(path, &raw, &tree, &joints, options)?;
        let mut hand = HandModel {
            name: raw.name,
            source: path.to_path_buf(),
            links,
            joints,
            sensors: Vec::new(),
            actuated,
        };
        hand.sensors = hand.default_sensors();
        Ok(hand)
    }
}

/// For each raw index, its position in `order` (a permutation of the raw indices).
fn final_index(order: &[usize]) -> Vec<usize> {
    let mut position = vec![0usize; order.len()];
    for (i, &raw) in order.iter().enumerate() {
        position[raw] = i;
    }
    position
}

/// The joints in tree order, with links and mimicked joints as final indices.
fn build_joints(
    path: &Path,
    raw: &RawRobot,
    tree: &Tree,
    link_final: &[usize],
    joint_final: &[usize],
) -> Result<Vec<Joint>> {
    let mut joints = Vec::with_capacity(raw.joints.len());
    for &j in &tree.joint_order {
        let rj = &raw.joints[j];
        let mimic = match &rj.mimic {
            None => None,
            Some(m) => Some(resolve_mimic(path, raw, rj, m, joint_final)?),
        };
        let (parent, child) = tree.joint_links[j];
        joints.push(Joint {
            name: rj.name.clone(),
            kind: rj.kind,
            parent: link_final[parent],
            child: link_final[child],
            origin: rj.origin,
            axis: rj.axis,
            lower: rj.lower,
            upper: rj.upper,
            mimic,
            effort: rj.effort,
        });
    }
    Ok(joints)
}

/// Joint `rj`'s mimic `m` with the followed joint as a final index, refusing a joint that
/// does not exist or is fixed.
fn resolve_mimic(
    path: &Path,
    raw: &RawRobot,
    rj: &RawJoint,
    m: &RawMimic,
    joint_final: &[usize],
) -> Result<Mimic> {
    let Some(followed) = raw.joints.iter().position(|o| o.name == m.joint) else {
        return Err(urdf_error(
            path,
            Some(m.line),
            format!(
                "joint '{}': mimics joint '{}', which does not exist",
                rj.name, m.joint
            ),
        ));
    };
    if raw.joints[followed].kind == JointKind::Fixed {
        return Err(urdf_error(
            path,
            Some(m.line),
            format!(
                "joint '{}': mimics joint '{}', which is fixed",
                rj.name, m.joint
            ),
        ));
    }
    Ok(Mimic {
        joint: joint_final[followed],
        multiplier: m.multiplier,
        offset: m.offset,
    })
}

/// The links in tree order, each with its parent joint and its sampled geometry.
fn build_links(
    path: &Path,
    raw: &RawRobot,
    tree: &Tree,
    joints: &[Joint],
    options: &HandOptions,
) -> Result<Vec<Link>> {
    let mut parent_joint = vec![None; raw.links.len()];
    for (i, joint) in joints.iter().enumerate() {
        parent_joint[joint.child] = Some(i);
    }
    let mut cache = MeshCache::default();
    let mut links = Vec::with_capacity(raw.links.len());
    for (i, &l) in tree.link_order.iter().enumerate() {
        let rl = &raw.links[l];
        links.push(Link {
            name: rl.name.clone(),
            parent_joint: parent_joint[i],
            geometry: build_link_geometry(path, rl, i, options, &mut cache)?,
        });
    }
    Ok(links)
}

/// Refuses mimic cycles (a mimics b mimics a): their values would be undefined; and chains
/// whose composed multiplier or offset leaves its range (a chain of 1e38 multipliers would
/// give infinite joint values).
fn check_mimic_chains(
    path: &Path,
    raw_joints: &[RawJoint],
    joint_final: &[usize],
    joints: &[Joint],
) -> Result<()> {
    for (raw_index, rj) in raw_joints.iter().enumerate() {
        let start = joint_final[raw_index];
        let mut current = start;
        let mut chain = vec![joints[start].name.as_str()];
        // In f64, as `mimic_value` composes them: v = multiplier · v_actuated + offset.
        let (mut multiplier, mut offset) = (1.0f64, 0.0f64);
        for _ in 0..=joints.len() {
            match joints[current].mimic {
                None => break,
                Some(m) => {
                    offset += multiplier * f64::from(m.offset);
                    multiplier *= f64::from(m.multiplier);
                    if multiplier.abs() > f64::from(MAX_MIMIC_MULTIPLIER)
                        || offset.abs() > f64::from(MAX_JOINT_VALUE)
                    {
                        chain.push(joints[m.joint].name.as_str());
                        return Err(urdf_error(
                            path,
                            rj.mimic.as_ref().map(|m| m.line),
                            format!(
                                "mimic chain {} composes to multiplier {multiplier:e} and offset \
                                 {offset:e}: beyond {MAX_MIMIC_MULTIPLIER} and \
                                 {MAX_JOINT_VALUE} (inhand::limits)",
                                chain.join(" -> ")
                            ),
                        ));
                    }
                    current = m.joint;
                    chain.push(joints[current].name.as_str());
                    if current == start {
                        return Err(urdf_error(
                            path,
                            rj.mimic.as_ref().map(|m| m.line),
                            format!("mimic joints form a cycle: {}", chain.join(" -> ")),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
