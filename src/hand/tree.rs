//! The kinematic tree of a parsed URDF: name resolution, one root, no cycles, no link with
//! two parents, and a topological order of links and joints.
//!
//! Order: depth-first from the root, visiting each link's child joints in URDF document
//! order. So the root is link 0, a joint's parent link always comes before its child link,
//! and for a URDF written parent-first (the usual style) the order is the document order.

use std::collections::HashMap;
use std::path::Path;

use super::urdf::{urdf_error, RawRobot};
use crate::error::Result;

/// Topological order of a [`RawRobot`].
#[derive(Clone, Debug)]
pub(crate) struct Tree {
    /// Raw link indices, root first, each link after its parent.
    pub link_order: Vec<usize>,
    /// Raw joint indices, each joint after the joint of its parent link.
    pub joint_order: Vec<usize>,
    /// Per raw joint: (raw parent link, raw child link).
    pub joint_links: Vec<(usize, usize)>,
}

/// Resolves names and orders the tree; every error names the joint or link and its line.
pub(crate) fn order(path: &Path, raw: &RawRobot) -> Result<Tree> {
    if raw.links.is_empty() {
        return Err(urdf_error(path, None, "the robot has no <link> elements"));
    }
    let mut link_by_name: HashMap<&str, usize> = HashMap::new();
    for (i, link) in raw.links.iter().enumerate() {
        if let Some(first) = link_by_name.insert(&link.name, i) {
            return Err(urdf_error(
                path,
                Some(link.line),
                format!(
                    "link '{}' is defined twice (first at line {})",
                    link.name, raw.links[first].line
                ),
            ));
        }
    }
    let mut joint_by_name: HashMap<&str, usize> = HashMap::new();
    for (i, joint) in raw.joints.iter().enumerate() {
        if let Some(first) = joint_by_name.insert(&joint.name, i) {
            return Err(urdf_error(
                path,
                Some(joint.line),
                format!(
                    "joint '{}' is defined twice (first at line {})",
                    joint.name, raw.joints[first].line
                ),
            ));
        }
    }

    let mut joint_links = Vec::with_capacity(raw.joints.len());
    let mut parent_joint: Vec<Option<usize>> = vec![None; raw.links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); raw.links.len()];
    for (j, joint) in raw.joints.iter().enumerate() {
        let find = |role: &str, name: &str| {
            link_by_name.get(name).copied().ok_or_else(|| {
                urdf_error(
                    path,
                    Some(joint.line),
                    format!(
                        "joint '{}': {role} link '{name}' does not exist (no <link name=\"{name}\">)",
                        joint.name
                    ),
                )
            })
        };
        let parent = find("parent", &joint.parent)?;
        let child = find("child", &joint.child)?;
        if let Some(other) = parent_joint[child] {
            return Err(urdf_error(
                path,
                Some(joint.line),
                format!(
                    "link '{}' has two parents: it is the child of joint '{}' (line {}) and of joint '{}'",
                    joint.child, raw.joints[other].name, raw.joints[other].line, joint.name
                ),
            ));
        }
        parent_joint[child] = Some(j);
        child_joints[parent].push(j);
        joint_links.push((parent, child));
    }

    let roots: Vec<usize> = (0..raw.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] => {
            // Every link has a parent: following parents from link 0 must loop.
            let cycle = find_cycle(raw, &joint_links, &parent_joint, 0);
            return Err(urdf_error(
                path,
                Some(raw.links[0].line),
                format!("no root link: the joints form a cycle ({cycle})"),
            ));
        }
        [_, second, ..] => {
            let names: Vec<&str> = roots.iter().map(|&l| raw.links[l].name.as_str()).collect();
            return Err(urdf_error(
                path,
                Some(raw.links[*second].line),
                format!(
                    "several root links (links that are no joint's child): {}; a hand has one base link",
                    names.join(", ")
                ),
            ));
        }
    };

    let mut link_order = Vec::with_capacity(raw.links.len());
    let mut joint_order = Vec::with_capacity(raw.joints.len());
    let mut visited = vec![false; raw.links.len()];
    let mut stack = vec![root];
    while let Some(link) = stack.pop() {
        visited[link] = true;
        link_order.push(link);
        if let Some(j) = parent_joint[link] {
            joint_order.push(j);
        }
        // Reverse so the first child joint in document order is visited first.
        for &j in child_joints[link].iter().rev() {
            stack.push(joint_links[j].1);
        }
    }
    if let Some(unreached) = (0..raw.links.len()).find(|&l| !visited[l]) {
        // One root and one parent per link: a link the root does not reach sits on a cycle.
        let cycle = find_cycle(raw, &joint_links, &parent_joint, unreached);
        return Err(urdf_error(
            path,
            Some(raw.links[unreached].line),
            format!(
                "link '{}' is not connected to the root link '{}': the joints form a cycle ({cycle})",
                raw.links[unreached].name, raw.links[root].name
            ),
        ));
    }
    Ok(Tree {
        link_order,
        joint_order,
        joint_links,
    })
}

/// Follows parent joints from `start` until a link repeats; describes the loop as
/// "a -> b -> a" (parent to child, through the joints).
fn find_cycle(
    raw: &RawRobot,
    joint_links: &[(usize, usize)],
    parent_joint: &[Option<usize>],
    start: usize,
) -> String {
    let mut seen = vec![false; raw.links.len()];
    let mut link = start;
    while !seen[link] {
        seen[link] = true;
        match parent_joint[link] {
            Some(j) => link = joint_links[j].0,
            None => return format!("link '{}' has no path to itself", raw.links[start].name),
        }
    }
    // `link` is on the cycle: walk it once more, collecting names child to parent.
    let mut names = vec![raw.links[link].name.as_str()];
    let first = link;
    // Every link on the cycle has a parent, so this only stops back at `first`.
    while let Some(j) = parent_joint[link] {
        link = joint_links[j].0;
        names.push(raw.links[link].name.as_str());
        if link == first {
            break;
        }
    }
    names.reverse();
    names.join(" -> ")
}
