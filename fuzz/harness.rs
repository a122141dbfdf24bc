//! What every fuzz target checks, shared with the regression tests that replay the corpus of
//! crashes found (`tests/cpu/robust/fuzz_corpus.rs` includes this file): the loaders never
//! panic, and whatever they accept holds its documented invariants.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::Vec3;
use inhand::filter::{BackendChoice, JointReading, Measurement, Tracker, TrackerConfig};
use inhand::hand::{HandModel, HandOptions};
use inhand::io::bag::{read_bag, read_bag_bytes, rosbag2_dir, BagOptions, BagReport};
use inhand::io::reading::JointRenames;
use inhand::io::Reading;
use inhand::io::{JsonLinesDecoder, JsonLinesOptions};
use inhand::limits::MAX_COORDINATE_M;
use inhand::mesh::{TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::object::ObjectModel;
use inhand::weigh::WeighScene;
use inhand::Pose;

/// Most particles a fuzzed configuration is run with (its own count is validated, not used).
const FUZZ_PARTICLES: usize = 24;

/// Runs `check` on every file named on the command line (a folder: on each file in it) and
/// says how many it ran; a failing check panics, naming nothing but its own message, so the
/// file being checked is printed first.
pub fn replay_args(check: impl Fn(&[u8])) {
    let mut count = 0;
    for arg in std::env::args().skip(1) {
        let path = std::path::PathBuf::from(arg);
        let files: Vec<std::path::PathBuf> = if path.is_dir() {
            let mut v: Vec<_> = std::fs::read_dir(&path)
                .expect("readable folder")
                .map(|e| e.expect("entry").path())
                .collect();
            v.sort();
            v
        } else {
            vec![path]
        };
        for file in files {
            eprintln!("{}", file.display());
            check(&std::fs::read(&file).expect("readable file"));
            count += 1;
        }
    }
    println!("{count} inputs replayed without a failure");
}

/// OBJ bytes.
pub fn obj(data: &[u8]) {
    mesh(data, "fuzz.obj");
}

/// STL bytes.
pub fn stl(data: &[u8]) {
    mesh(data, "fuzz.stl");
}

fn mesh(data: &[u8], name: &str) {
    let Ok(mesh) = TriMesh::from_bytes(Path::new(name), data, Vec3::ONE) else {
        return;
    };
    assert!(!mesh.triangles.is_empty());
    assert!(mesh
        .positions
        .iter()
        .all(|p| p.is_finite() && p.abs().max_element() <= MAX_COORDINATE_M));
    assert!(mesh
        .triangles
        .iter()
        .flatten()
        .all(|&i| (i as usize) < mesh.positions.len()));
    let welded = mesh.weld(DEFAULT_WELD_TOLERANCE);
    let report = welded.validate();
    assert!(report.signed_volume.is_finite());
    if let Ok(object) = ObjectModel::from_mesh(mesh) {
        assert!(object.report.is_solid() && object.report.self_intersection.is_none());
        assert!(object.centroid.is_finite());
    }
}

/// URDF text (meshes would be looked for next to `fuzz/hand.urdf`: missing).
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let options = HandOptions {
        sample_spacing: 0.01,
        ..HandOptions::default()
    };
    let Ok(hand) = HandModel::from_urdf_str(Path::new("fuzz/hand.urdf"), text, &options) else {
        return;
    };
    // The kinematics of anything loaded are finite at the centre and at both limits.
    let limits = hand.joint_limits();
    for pick in [0.0f32, -1.0, 1.0] {
        let q: Vec<f32> = limits
            .iter()
            .map(|&(lo, hi)| {
                let v = if pick < 0.0 {
                    lo
                } else if pick > 0.0 {
                    hi
                } else {
                    0.0
                };
                if v.is_finite() {
                    v
                } else {
                    0.0
                }
            })
            .collect();
        let q = hand.clamp_to_limits(&q);
        let poses = hand.forward_kinematics(&q).expect("q within limits");
        assert!(poses.iter().all(Pose::is_finite), "{poses:?}");
    }
    for link in &hand.links {
        if let Some(g) = &link.geometry {
            assert!(g.samples.iter().all(|p| p.is_finite()) && g.radius.is_finite());
        }
    }
}

/// The hand and object a fuzzed tracker configuration is run on, loaded once.
struct Rig {
    hand: Arc<HandModel>,
    object: Arc<ObjectModel>,
    scene: Arc<WeighScene>,
}

fn rig(root: &Path) -> &'static Rig {
    static RIG: OnceLock<Rig> = OnceLock::new();
    RIG.get_or_init(|| {
        let hand = HandModel::load_urdf(
            &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .expect("bundled hand");
        let object =
            ObjectModel::load(&root.join("assets/objects/box.obj"), Vec3::ONE).expect("box");
        let scene = WeighScene::new(&hand, &object, TrackerConfig::default().model).expect("scene");
        Rig {
            hand: Arc::new(hand),
            object: Arc::new(object),
            scene: Arc::new(scene),
        }
    })
}

/// JSON tracker configuration text: if it parses and validates, a tracker built from it (on
/// at most [`FUZZ_PARTICLES`] particles, the bundled model parameters) steps twice with
/// finite estimates. `root` is the repository (for the bundled hand and box).
pub fn tracker_config(data: &[u8], root: &Path) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut config) = TrackerConfig::from_json("fuzz.json", text) else {
        return;
    };
    if config.validate().is_err() {
        return;
    }
    let rig = rig(root);
    config.particles = config.particles.min(FUZZ_PARTICLES);
    config.model = rig.scene.params;
    if config.validate().is_err() {
        return;
    }
    let mut tracker = match Tracker::with_scene(
        rig.hand.clone(),
        rig.object.clone(),
        rig.scene.clone(),
        config,
        BackendChoice::Cpu,
    ) {
        Ok(t) => t,
        // Only the memory check may refuse a validated configuration.
        Err(e) => {
            assert!(e.to_string().contains("memory"), "{e}");
            return;
        }
    };
    let q = rig.hand.clamp_to_limits(&vec![0.0; rig.hand.dof()]);
    for (k, t) in [0.0, 0.05, 1e6].into_iter().enumerate() {
        let tactile: BTreeMap<String, bool> = rig
            .scene
            .sensor_sets()
            .iter()
            .map(|s| (s.name.clone(), k == 1))
            .collect();
        let e = tracker
            .step(&Measurement {
                t,
                joints: JointReading::Ordered(q.clone()),
                palm_world: Pose::IDENTITY,
                tactile,
            })
            .expect("a validated configuration steps");
        assert!(e.pose.is_finite() && e.mean.is_finite(), "{e:?}");
        assert!(tracker.particles().iter().all(Pose::is_finite));
    }
}

/// The bundled hand, loaded once (for [`measurements`]).
fn bundled_hand(root: &Path) -> &'static HandModel {
    static HAND: OnceLock<HandModel> = OnceLock::new();
    HAND.get_or_init(|| {
        HandModel::load_urdf(
            &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .expect("bundled hand")
    })
}

/// JSON-lines measurement input (`inhand track --input F.jsonl`), decoded line by line for
/// the bundled hand, with and without `hold_missing` and with a `--joint-prefix`: no panic;
/// every line decoded has one finite joint value per actuated joint, a finite palm and
/// truth of unit rotations, a time never below the previous line's, and only the hand's
/// sensors; every error names its line (`fuzz:N`).
pub fn measurements(data: &[u8], root: &Path) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let hand = bundled_hand(root);
    for (hold_missing, prefix) in [(false, None), (true, Some("rh_"))] {
        let options = JsonLinesOptions {
            hold_missing,
            tactile_threshold: 0.5,
        };
        let renames = JointRenames {
            prefix: prefix.map(str::to_owned),
            ..JointRenames::default()
        };
        let mut decoder = JsonLinesDecoder::new(hand, "fuzz", options).with_renames(renames);
        let mut last_t = f64::NEG_INFINITY;
        for (index, line) in text.lines().enumerate() {
            let number = index + 1;
            match decoder.decode(number, line) {
                Ok(None) => assert!(line.trim().is_empty()),
                Ok(Some(decoded)) => {
                    let r = decoder.commit(decoded);
                    assert_eq!(r.line, Some(number));
                    assert_eq!(r.joints.len(), hand.dof());
                    assert!(r.joints.iter().all(|q| q.is_finite()), "{r:?}");
                    assert!(r.t.is_finite() && r.t >= last_t, "{r:?}");
                    last_t = r.t;
                    for pose in std::iter::once(&r.palm_world).chain(r.truth.as_ref()) {
                        assert!(pose.is_finite(), "{r:?}");
                        assert!((pose.rotation.length() - 1.0).abs() < 1e-2, "{r:?}");
                    }
                    assert!(r
                        .tactile
                        .keys()
                        .all(|s| hand.sensors.iter().any(|h| &h.name == s)));
                }
                Err(e) => {
                    let message = e.to_string();
                    assert!(message.contains(&format!("fuzz:{number}")), "{message}");
                }
            }
        }
    }
}

/// The hand (bundled, with the skin sensors `simulate --record` writes) and bag options
/// (its tactile topics, every joint message a step) the bag targets read with, loaded once.
struct BagRig {
    hand: HandModel,
    options: BagOptions,
}

fn bag_rig(root: &Path) -> &'static BagRig {
    static RIG: OnceLock<BagRig> = OnceLock::new();
    RIG.get_or_init(|| {
        let hand = HandModel::load_urdf(
            &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
            &HandOptions::default(),
        )
        .expect("bundled hand");
        let hand = inhand::sim::run::SimSetup::with_tactile(hand, inhand::sim::TactileMode::Skin)
            .expect("skin");
        let options = BagOptions {
            tactile: inhand::io::record::tactile_topics(&hand, "/tactile").expect("topics"),
            rate_hz: 0.0,
            ..BagOptions::default()
        };
        BagRig { hand, options }
    })
}

/// What a bag that reads must hold: one finite joint vector per actuated joint, a finite
/// palm, steps in time order, and a cut's span in order.
fn check_bag(hand: &HandModel, result: inhand::Result<(Vec<Reading>, BagReport)>) {
    let Ok((readings, report)) = result else {
        return;
    };
    for r in &readings {
        assert_eq!(r.joints.len(), hand.dof());
        assert!(r.joints.iter().all(|q| q.is_finite()), "{:?}", r.joints);
        assert!(r.palm_world.is_finite() && r.t.is_finite());
    }
    assert!(readings.windows(2).all(|w| w[0].t <= w[1].t));
    if let Some(cut) = &report.truncated {
        assert!(cut.first_s <= cut.last_s, "{cut}");
    }
}

/// Bytes as an MCAP bag file (any content: the format is told by it) through the whole
/// bag reader, from memory.
pub fn mcap(data: &[u8], root: &Path) {
    let rig = bag_rig(root);
    check_bag(
        &rig.hand,
        read_bag_bytes(Path::new("fuzz.mcap"), data, &rig.hand, &rig.options),
    );
}

/// Bytes as a rosbag2 sqlite3 `.db3` through the whole bag reader (SQLite reads it from
/// memory).
pub fn sqlite3(data: &[u8], root: &Path) {
    let rig = bag_rig(root);
    check_bag(
        &rig.hand,
        read_bag_bytes(Path::new("fuzz.db3"), data, &rig.hand, &rig.options),
    );
}

/// Bytes as the `metadata.yaml` of a rosbag2 directory that holds the split MCAP files and
/// the Humble db3 of `tests/fixtures/io/rosbag2/` (copied once into a folder of this
/// process): what parses names only files inside the directory, and the directory reads
/// (whichever files it lists, in its order) without a panic.
pub fn rosbag2(data: &[u8], root: &Path) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(metadata) = rosbag2_dir::parse_metadata(Path::new("metadata.yaml"), text) else {
        return;
    };
    assert!(!metadata.relative_file_paths.is_empty());
    // Inside the directory: relative, and no `..` component (a name such as `j...y` that
    // merely contains two dots is a file of the directory: libFuzzer's first finding here was
    // this check being too strict, kept as found_dots_in_a_file_name.yaml).
    assert!(metadata.relative_file_paths.iter().all(|f| {
        let path = Path::new(f);
        path.is_relative()
            && !path
                .components()
                .any(|c| c == std::path::Component::ParentDir)
    }));
    static DIR: OnceLock<std::path::PathBuf> = OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("inhand-fuzz-rosbag2-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        let fixtures = root.join("tests/fixtures/io/rosbag2");
        for file in [
            "jazzy_v9_mcap_split/jazzy_v9_mcap_split_0.mcap",
            "jazzy_v9_mcap_split/jazzy_v9_mcap_split_1.mcap",
            "humble_v5_sqlite3/humble_v5_sqlite3.db3",
        ] {
            let from = fixtures.join(file);
            std::fs::copy(&from, dir.join(from.file_name().expect("name"))).expect("fixture");
        }
        dir
    });
    std::fs::write(dir.join("metadata.yaml"), data).expect("metadata.yaml");
    let rig = bag_rig(root);
    check_bag(&rig.hand, read_bag(dir, &rig.hand, &rig.options));
}
