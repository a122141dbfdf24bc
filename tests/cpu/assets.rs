//! Tests: the bundled assets. The committed files equal what the generator writes now, every
//! mesh is a closed outward solid, the hand has human sizes and kinematics, the objects have
//! their stated dimensions, and a power grasp of the bottle and a pinch are reachable.

use std::path::{Path, PathBuf};

use glam::Vec3;
use inhand::assets_gen::{self, objects};
use inhand::hand::{HandModel, HandOptions, JointKind};
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};

const ASSETS: &str = "assets";
const HAND_URDF: &str = "assets/hands/inhand_hand/inhand_hand.urdf";

fn load_hand() -> HandModel {
    HandModel::load_urdf(Path::new(HAND_URDF), &HandOptions::default())
        .expect("the bundled hand loads")
}

fn load_solid(path: &Path) -> TriMesh {
    TriMesh::load(path, Vec3::ONE)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .weld(DEFAULT_WELD_TOLERANCE)
}

/// Lengths of a box, metres.
fn extents(mesh: &TriMesh) -> Vec3 {
    let (lo, hi) = mesh.aabb();
    hi - lo
}

fn assert_near(what: &str, got: f32, want: f32, tol: f32) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: {got} is not within {tol} of {want}"
    );
}

#[test]
fn committed_assets_equal_generator_output() {
    let out = std::env::temp_dir().join(format!("inhand_assets_test_{}", std::process::id()));
    let written = assets_gen::generate(&out).expect("generate into a temp dir");
    assert_eq!(written.len(), assets_gen::bundled_files().len());
    assert!(
        written.len() >= 17,
        "hand URDF + 13 link meshes + 3 objects"
    );
    for path in &written {
        let relative = path.strip_prefix(&out).unwrap();
        let committed = Path::new(ASSETS).join(relative);
        let fresh = std::fs::read(path).unwrap();
        let old = std::fs::read(&committed).unwrap_or_else(|e| {
            panic!(
                "{} is not committed ({e}): run `inhand generate-assets`",
                committed.display()
            )
        });
        assert!(
            fresh == old,
            "{} differs from the generator output: run `cargo run --release -- generate-assets`",
            committed.display()
        );
    }
    std::fs::remove_dir_all(&out).ok();
    // No stale generated files: every mesh committed next to the generated ones is generated.
    let generated: Vec<PathBuf> = written
        .iter()
        .map(|p| Path::new(ASSETS).join(p.strip_prefix(&out).unwrap()))
        .collect();
    for folder in ["assets/objects", "assets/hands/inhand_hand/meshes"] {
        for entry in std::fs::read_dir(folder).unwrap() {
            let path = entry.unwrap().path();
            assert!(
                generated.contains(&path),
                "{} is not produced by the generator (stale?)",
                path.display()
            );
        }
    }
}

#[test]
fn every_bundled_mesh_is_a_closed_outward_solid() {
    let meshes: Vec<PathBuf> = assets_gen::bundled_files()
        .iter()
        .filter(|f| f.relative_path.ends_with(".obj"))
        .map(|f| Path::new(ASSETS).join(&f.relative_path))
        .collect();
    assert_eq!(meshes.len(), 16, "13 link meshes + 3 objects");
    for path in meshes {
        let mesh = load_solid(&path);
        let report = mesh.validate();
        assert!(report.is_solid(), "{}: {report:?}", path.display());
        assert_eq!(report.inconsistent_edges, 0, "{}", path.display());
        assert_eq!(report.zero_area_triangles, 0, "{}", path.display());
        assert!(report.signed_volume > 0.0, "{} is inward", path.display());
    }
}

#[test]
fn bundled_hand_has_thumb_three_fingers_and_thirteen_actuated_joints() {
    let hand = load_hand();
    assert_eq!(hand.name, "inhand_hand");
    assert_eq!(hand.links[0].name, "palm");
    assert!(hand.actuated_joints().len() >= 12);
    assert_eq!(hand.actuated_joints().len(), 13);
    assert_eq!(hand.joints.len(), 16);
    assert!(hand.joints.iter().all(|j| j.kind == JointKind::Revolute));
    for link in hand
        .links
        .iter()
        .filter_map(|l| l.geometry.as_ref().map(|g| (l, g)))
    {
        assert!(link.1.closed, "link {} is not closed", link.0.name);
    }
    let mut tips: Vec<&str> = hand
        .fingertip_links()
        .iter()
        .map(|&l| hand.links[l].name.as_str())
        .collect();
    tips.sort_unstable();
    assert_eq!(
        tips,
        [
            "index_distal",
            "middle_distal",
            "ring_distal",
            "thumb_distal"
        ]
    );
    // Mimic: each long finger's distal joint follows its middle joint 1:1; the thumb has none.
    for finger in ["index", "middle", "ring"] {
        let dip = &hand.joints[hand.joint_index(&format!("{finger}_dip")).unwrap()];
        let mimic = dip
            .mimic
            .unwrap_or_else(|| panic!("{finger}_dip has no mimic"));
        assert_eq!(hand.joints[mimic.joint].name, format!("{finger}_pip"));
        assert_eq!((mimic.multiplier, mimic.offset), (1.0, 0.0));
    }
    let thumb_dip = hand.joint_index("thumb_dip").unwrap();
    assert!(hand.joints[thumb_dip].mimic.is_none());
    // Limits: flexion 0..90°, abduction within ±20°, thumb opposition past 90°.
    for joint in &hand.joints {
        let (lo, hi) = (joint.lower.to_degrees(), joint.upper.to_degrees());
        if joint.name == "thumb_abd" {
            assert!(lo <= 0.0 && hi >= 90.0, "{}: {lo}..{hi}", joint.name);
        } else if joint.name.ends_with("_abd") {
            assert!((-20.0..=-15.0).contains(&lo) && (15.0..=20.0).contains(&hi));
        } else {
            assert!(
                lo.abs() < 1e-3 && (hi - 90.0).abs() < 1e-3,
                "{}",
                joint.name
            );
        }
    }
}

#[test]
fn bundled_hand_is_human_sized_with_rounded_fingertips() {
    let hand = load_hand();
    let geometry = |name: &str| {
        let link = &hand.links[hand.link_index(name).unwrap()];
        link.geometry.as_ref().unwrap()
    };
    let palm = extents(&geometry("palm").mesh);
    assert_near("palm length", palm.x, 0.090, 5e-4);
    assert_near("palm width", palm.y, 0.085, 5e-4);
    assert_near("palm thickness", palm.z, 0.025, 5e-4);
    // Rounded palm: the corner of the bounding box is far outside the mesh.
    let corner_gap = geometry("palm")
        .mesh
        .positions
        .iter()
        .map(|p| (Vec3::new(0.045, 0.0425, 0.0125) - *p).length())
        .fold(f32::INFINITY, f32::min);
    assert!(
        corner_gap > 0.003,
        "palm corner not rounded: {corner_gap} m"
    );
    // Phalanx lengths from the joint origins (middle finger) and the distal tip extent.
    let origin_x = |joint: &str| {
        hand.joints[hand.joint_index(joint).unwrap()]
            .origin
            .translation
            .x
    };
    assert_near("middle proximal", origin_x("middle_pip"), 0.045, 1e-6);
    assert_near("middle middle", origin_x("middle_dip"), 0.027, 1e-6);
    for finger in ["thumb", "index", "middle", "ring"] {
        let tip = &geometry(&format!("{finger}_distal")).mesh;
        let (lo, hi) = tip.aabb();
        assert!(
            (0.019..=0.026).contains(&hi.x),
            "{finger} distal length {}",
            hi.x
        );
        for part in ["proximal", "middle", "distal"] {
            let radius = 0.5 * extents(&geometry(&format!("{finger}_{part}")).mesh).y;
            assert!(
                (0.007..=0.011).contains(&radius),
                "{finger}_{part} radius {radius}"
            );
        }
        assert!(
            lo.x < 0.0,
            "the distal link is rounded behind its joint too"
        );
        // Rounded tip: 1 mm before the tip the cross-section is far narrower than the
        // phalanx (a box-shaped tip would keep its full width to the end).
        let width_near_tip = tip
            .positions
            .iter()
            .filter(|p| p.x > hi.x - 0.001)
            .map(|p| p.y.abs().max(p.z.abs()))
            .fold(0.0f32, f32::max);
        assert!(
            width_near_tip < 0.005,
            "{finger} tip is not rounded: {width_near_tip}"
        );
    }
}

#[test]
fn bundled_objects_have_their_dimensions() {
    let bottle = load_solid(Path::new("assets/objects/bottle.obj"));
    let size = extents(&bottle);
    assert_near("bottle height", size.z, objects::BOTTLE_HEIGHT as f32, 2e-4);
    assert_near("bottle width x", size.x, 0.062, 2e-4);
    assert_near("bottle width y", size.y, 0.062, 2e-4);
    let (lo, hi) = bottle.aabb();
    assert!(
        (lo + hi).length() < 2e-5,
        "bottle not centred on its bounding box"
    );
    assert!((2_000..=16_384).contains(&bottle.triangles.len()));
    assert!(
        bottle.triangles.len() > 15_000,
        "fine enough for the 16k benchmark"
    );
    let cylinder = std::f64::consts::PI * 0.031f64.powi(2) * 0.190;
    let volume = bottle.validate().signed_volume;
    assert!(
        (0.6 * cylinder..0.95 * cylinder).contains(&volume),
        "{volume}"
    );

    let plastic_box = load_solid(Path::new("assets/objects/box.obj"));
    let size = extents(&plastic_box);
    assert_near("box x", size.x, 0.100, 2e-4);
    assert_near("box y", size.y, 0.060, 2e-4);
    assert_near("box z", size.z, 0.040, 2e-4);
    let volume = plastic_box.validate().signed_volume;
    assert!(
        (0.97 * 2.4e-4..2.4e-4).contains(&volume),
        "box volume {volume}"
    );

    let cup = load_solid(Path::new("assets/objects/cup.obj"));
    let size = extents(&cup);
    assert_near("cup height", size.z, objects::CUP_HEIGHT as f32, 2e-4);
    assert_near(
        "cup rim",
        size.x,
        2.0 * objects::CUP_RIM_RADIUS as f32,
        2e-4,
    );
    // A cavity: the solid is a small fraction of its envelope (a full cup would be ~100%).
    let envelope = std::f64::consts::PI * 0.0365f64.powi(2) * 0.095;
    let volume = cup.validate().signed_volume;
    assert!(
        volume > 0.1 * envelope && volume < 0.4 * envelope,
        "cup volume {volume}"
    );
    for mesh in [&plastic_box, &cup] {
        assert!(
            (2_000..=16_384).contains(&mesh.triangles.len()),
            "{}",
            mesh.name
        );
    }
}

/// Position of an actuated joint in the joint vector.
fn actuated_slot(hand: &HandModel, name: &str) -> usize {
    let joint = hand.joint_index(name).unwrap();
    hand.actuated_joints()
        .iter()
        .position(|&a| a == joint)
        .unwrap()
}

/// Signed distance of every sample of `links` to an infinite cylinder along y through
/// `(x, z) = centre`: negative inside.
fn cylinder_clearance(
    hand: &HandModel,
    q: &[f32],
    links: &[usize],
    centre: (f32, f32),
    r: f32,
) -> f32 {
    let poses = hand.forward_kinematics(q).unwrap();
    links
        .iter()
        .flat_map(|&l| {
            let pose = poses[l];
            hand.links[l]
                .geometry
                .as_ref()
                .unwrap()
                .samples
                .iter()
                .map(move |s| pose.transform_point(*s))
        })
        .map(|p| ((p.x - centre.0).powi(2) + (p.z - centre.1).powi(2)).sqrt() - r)
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn power_grasp_of_the_bottle_closes_all_four_digits_on_it() {
    // Bottle lying across the palm (axis along y) on the palm surface, at the finger roots.
    let hand = load_hand();
    let r = objects::BOTTLE_RADIUS as f32;
    let centre = (0.048, 0.0125 + r + 0.001);
    let mut q = vec![0.0f32; hand.dof()];
    q[actuated_slot(&hand, "thumb_abd")] = std::f32::consts::FRAC_PI_2;
    for digit in ["thumb", "index", "middle", "ring"] {
        let links: Vec<usize> = ["proximal", "middle", "distal"]
            .iter()
            .map(|p| hand.link_index(&format!("{digit}_{p}")).unwrap())
            .collect();
        // Close each flexion joint in turn, in 0.01 rad steps, until the next step would touch.
        for joint in ["mcp", "pip", "dip"] {
            let Some(j) = hand.joint_index(&format!("{digit}_{joint}")) else {
                continue;
            };
            let Some(a) = hand.actuated_joints().iter().position(|&x| x == j) else {
                continue;
            };
            while q[a] + 0.01 <= hand.joints[j].upper {
                let mut next = q.clone();
                next[a] += 0.01;
                if cylinder_clearance(&hand, &next, &links, centre, r) < 0.0 {
                    break;
                }
                q = next;
            }
        }
        let clearance = cylinder_clearance(&hand, &q, &links, centre, r);
        assert!(
            (0.0..0.002).contains(&clearance),
            "{digit} does not reach the bottle: clearance {clearance} m at q {q:?}"
        );
    }
    let palm = cylinder_clearance(&hand, &q, &[0], centre, r);
    assert!(
        (0.0..0.005).contains(&palm),
        "bottle rests on the palm: {palm} m"
    );
}

#[test]
fn thumb_opposes_the_index_for_a_pinch_of_the_box() {
    // The pinch found by a grid search while designing the hand: pads 40 mm apart, facing.
    let hand = load_hand();
    let named = [
        ("thumb_abd", 1.745f32),
        ("thumb_mcp", 0.157),
        ("index_mcp", 0.785),
        ("index_pip", 0.471),
    ];
    let mut q = vec![0.0f32; hand.dof()];
    for (name, value) in named {
        q[actuated_slot(&hand, name)] = value;
    }
    let poses = hand.forward_kinematics(&q).unwrap();
    let pad = |link: &str, length: f32, r: f32| {
        let pose = poses[hand.link_index(link).unwrap()];
        (
            pose.transform_point(Vec3::new(length - r - 0.003, 0.0, r)),
            pose.transform_vector(Vec3::Z),
        )
    };
    let (thumb, thumb_n) = pad("thumb_distal", 0.025, 0.0085);
    let (index, index_n) = pad("index_distal", 0.022 * 0.96, 0.0075);
    let gap = index - thumb;
    assert_near("pinch gap", gap.length(), 0.040, 0.003);
    assert!(thumb_n.dot(index_n) < -0.8, "pads do not face each other");
    assert!(
        thumb_n.dot(gap.normalize()) > 0.8,
        "thumb pad does not face the index pad"
    );
    assert!(
        thumb.z > 0.05 && index.z > 0.05,
        "pinch above the palm: {thumb} {index}"
    );
}

/// Every file under `dir` (recursively), in a fixed order.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return files;
    };
    let mut paths: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            files.extend(files_under(&path));
        } else {
            files.push(path);
        }
    }
    files
}

#[test]
fn no_source_test_bench_example_or_readme_names_the_shared_folder() {
    // Built from two pieces so that this file does not name it itself.
    let shared = format!("{}/shared", "..");
    let mut checked = 0;
    let mut offenders = Vec::new();
    let mut candidates = vec![PathBuf::from("README.md")];
    // The README's pages (results, formats, guides) are read by a newcomer just the same.
    let pages = files_under(Path::new("docs"));
    assert!(
        pages.iter().any(|p| p.ends_with("RESULTS.md")),
        "docs/RESULTS.md is missing: the walk over docs/ is broken"
    );
    candidates.extend(pages);
    for dir in ["src", "tests", "benches", "examples"] {
        candidates.extend(files_under(Path::new(dir)));
    }
    for path in candidates {
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue; // binary files cannot name a path we would read
        };
        checked += 1;
        if text.contains(&shared) {
            offenders.push(path.display().to_string());
        }
    }
    assert!(
        checked > 50,
        "only {checked} files were checked: the walk is broken"
    );
    assert!(
        offenders.is_empty(),
        "these files name {shared}, which a clone does not have (use assets/third_party/): {offenders:?}"
    );
}

#[test]
fn third_party_models_carry_their_licences() {
    let root = Path::new(ASSETS).join("third_party");
    for (folder, licences) in [
        (
            "allegro_hand",
            &["LICENSE", "DEX_URDF_REPO_LICENSE_MIT.txt", "SOURCE.md"][..],
        ),
        (
            "ycb",
            &["LICENSE_YCB.md", "ELPIS_YCB_DATASET_REPO_LICENSE_MIT.txt"][..],
        ),
    ] {
        for licence in licences {
            let path = root.join(folder).join(licence);
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(
                text.len() > 100,
                "{} is too short to be a licence",
                path.display()
            );
        }
    }
    // The models themselves load (they are what the cross-checks run on).
    let allegro = root.join("allegro_hand/allegro_hand_right.urdf");
    HandModel::load_urdf(&allegro, &HandOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", allegro.display()));
    for object in ["mustard_bottle.obj", "cracker_box.obj"] {
        load_solid(&root.join("ycb").join(object));
    }
}
