//! [`HandModel::load_urdf`]: parse, order the tree, resolve mimics, build link geometry and
//! the default tactile sensors.

use std::path::Path;

use super::geometry::{build_link_geometry, MeshCache};
use super::options::HandOptions;
use super::tree::order;
use super::urdf::{parse, urdf_error};
use super::{HandModel, Joint, JointKind, Link, Mimic};
use crate::error::{Error, Result};

impl HandModel {
    /// Loads a hand from a URDF file.
    ///
    /// Links are ordered root first, each after its parent (depth-first, children in
    /// document order); joints likewise. The actuated joints (non-fixed, no mimic) keep URDF
    /// document order: that is the order of every joint vector. Each link's surface is its
    /// visual (or collision, see [`HandOptions::geometry`]) geometry merged, welded and
    /// sampled. The default tactile sensors are set ([`HandModel::default_sensors`]).
    ///
    /// Errors name the file and line: malformed XML or numbers, unsupported joint types,
    /// missing limits, zero axes, unknown links or mimic joints, a link with two parents, a
    /// cycle, no or several roots, missing mesh files ([`Error::MissingFile`]).
    pub fn load_urdf(path: &Path, options: &HandOptions) -> Result<HandModel> {
        options.validate()?;
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let raw = parse(path, &text)?;
        let tree = order(path, &raw)?;

        let mut link_final = vec![0usize; raw.links.len()];
        for (i, &l) in tree.link_order.iter().enumerate() {
            link_final[l] = i;
        }
        let mut joint_final = vec![0usize; raw.joints.len()];
        for (i, &j) in tree.joint_order.iter().enumerate() {
            joint_final[j] = i;
        }

        let mut joints = Vec::with_capacity(raw.joints.len());
        for &j in &tree.joint_order {
            let rj = &raw.joints[j];
            let mimic = match &rj.mimic {
                None => None,
                Some(m) => {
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
                    Some(Mimic {
                        joint: joint_final[followed],
                        multiplier: m.multiplier,
                        offset: m.offset,
                    })
                }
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
            });
        }
        check_mimic_chains(path, &raw.joints, &joint_final, &joints)?;

        let actuated = raw
            .joints
            .iter()
            .enumerate()
            .filter(|(_, rj)| rj.kind != JointKind::Fixed && rj.mimic.is_none())
            .map(|(j, _)| joint_final[j])
            .collect();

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

/// Refuses mimic cycles (a mimics b mimics a): their values would be undefined.
fn check_mimic_chains(
    path: &Path,
    raw_joints: &[super::urdf::RawJoint],
    joint_final: &[usize],
    joints: &[Joint],
) -> Result<()> {
    for (raw_index, rj) in raw_joints.iter().enumerate() {
        let start = joint_final[raw_index];
        let mut current = start;
        let mut chain = vec![joints[start].name.as_str()];
        for _ in 0..=joints.len() {
            match joints[current].mimic {
                None => break,
                Some(m) => {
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
