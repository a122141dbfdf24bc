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
    let link_by_name = index_by_name(path, "link", &raw.links, |l| (&l.name, l.line))?;
    index_by_name(path, "joint", &raw.joints, |j| (&j.name, j.line))?;
    let edges = connect(path, raw, &link_by_name)?;
    let root = find_root(path, raw, &edges)?;
    let (link_order, joint_order) = depth_first(path, raw, &edges, root)?;
    Ok(Tree {
        link_order,
        joint_order,
        joint_links: edges.joint_links,
    })
}

/// Each item's index by name, refusing a name defined twice (`kind`: "link" or "joint";
/// `name_line` gives an item's name and line).
fn index_by_name<'a, T>(
    path: &Path,
    kind: &str,
    items: &'a [T],
    name_line: impl Fn(&'a T) -> (&'a str, usize),
) -> Result<HashMap<&'a str, usize>> {
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (i, item) in items.iter().enumerate() {
        let (name, line) = name_line(item);
        if let Some(first) = by_name.insert(name, i) {
            return Err(urdf_error(
                path,
                Some(line),
                format!(
                    "{kind} '{name}' is defined twice (first at line {})",
                    name_line(&items[first]).1
                ),
            ));
        }
    }
    Ok(by_name)
}

/// The links each joint connects, as raw indices both ways.
struct Edges {
    /// Per raw joint: (raw parent link, raw child link).
    joint_links: Vec<(usize, usize)>,
    /// Per raw link: the joint whose child it is (none for the root).
    parent_joint: Vec<Option<usize>>,
    /// Per raw link: the joints whose parent it is, in document order.
    child_joints: Vec<Vec<usize>>,
}

/// Resolves every joint's parent and child link, refusing an unknown link and a link with
/// two parents.
fn connect(path: &Path, raw: &RawRobot, link_by_name: &HashMap<&str, usize>) -> Result<Edges> {
    let mut edges = Edges {
        joint_links: Vec::with_capacity(raw.joints.len()),
        parent_joint: vec![None; raw.links.len()],
        child_joints: vec![Vec::new(); raw.links.len()],
    };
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
        if let Some(other) = edges.parent_joint[child] {
            return Err(urdf_error(
                path,
                Some(joint.line),
                format!(
                    "link '{}' has two parents: it is the child of joint '{}' (line {}) and of joint '{}'",
                    joint.child, raw.joints[other].name, raw.joints[other].line, joint.name
                ),
            ));
        }
        edges.parent_joint[child] = Some(j);
        edges.child_joints[parent].push(j);
        edges.joint_links.push((parent, child));
    }
    Ok(edges)
}

/// The one link that is no joint's child, refusing none (a cycle) and several.
fn find_root(path: &Path, raw: &RawRobot, edges: &Edges) -> Result<usize> {
    let roots: Vec<usize> = (0..raw.links.len())
        .filter(|&l| edges.parent_joint[l].is_none())
        .collect();
    match roots.as_slice() {
        [root] => Ok(*root),
        [] => {
            // Every link has a parent: following parents from link 0 must loop.
            let cycle = find_cycle(raw, &edges.joint_links, &edges.parent_joint, 0);
            Err(urdf_error(
                path,
                Some(raw.links[0].line),
                format!("no root link: the joints form a cycle ({cycle})"),
            ))
        }
        [_, second, ..] => {
            let names: Vec<&str> = roots.iter().map(|&l| raw.links[l].name.as_str()).collect();
            Err(urdf_error(
                path,
                Some(raw.links[*second].line),
                format!(
                    "several root links (links that are no joint's child): {}; a hand has one base link",
                    names.join(", ")
                ),
            ))
        }
    }
}

/// Links and joints depth-first from `root` (child joints in document order), refusing a
/// link the root does not reach.
fn depth_first(
    path: &Path,
    raw: &RawRobot,
    edges: &Edges,
    root: usize,
) -> Result<(Vec<usize>, Vec<usize>)> {
    let mut link_order = Vec::with_capacity(raw.links.len());
    let mut joint_order = Vec::with_capacity(raw.joints.len());
    let mut visited = vec![false; raw.links.len()];
    let mut stack = vec![root];
    while let Some(link) = stack.pop() {
        visited[link] = true;
        link_order.push(link);
        if let Some(j) = edges.parent_joint[link] {
            joint_order.push(j);
        }
        // Reverse so the first child joint in document order is visited first.
        for &j in edges.child_joints[link].iter().rev() {
            stack.push(edges.joint_links[j].1);
        }
    }
    if let Some(unreached) = (0..raw.links.len()).find(|&l| !visited[l]) {
        // One root and one parent per link: a link the root does not reach sits on a cycle.
        let cycle = find_cycle(raw, &edges.joint_links, &edges.parent_joint, unreached);
        return Err(urdf_error(
            path,
            Some(raw.links[unreached].line),
            format!(
                "link '{}' is not connected to the root link '{}': the joints form a cycle ({cycle})",
                raw.links[unreached].name, raw.links[root].name
            ),
        ));
    }
    Ok((link_order, joint_order))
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
