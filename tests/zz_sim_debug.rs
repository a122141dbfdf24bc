//! Tests: sim.

use std::path::Path;
use std::sync::Arc;

use inhand::hand::{HandModel, HandOptions};
use inhand::object::ObjectModel;
use inhand::sim::run::SimSetup;
use inhand::sim::SimConfig;

fn bundled() -> (Arc<HandModel>, Arc<ObjectModel>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let hand = HandModel::load_urdf(
        &root.join("assets/hands/inhand_hand/inhand_hand.urdf"),
        &HandOptions::default(),
    )
    .unwrap();
    let object = ObjectModel::load(&root.join("assets/objects/bottle.obj"), glam::Vec3::ONE).unwrap();
    (Arc::new(hand), Arc::new(object))
}

#[test]
fn debug_truth() {
    let (hand, object) = bundled();
    let config = SimConfig { seconds: 30.0, particles: 10, motion: inhand::sim::MotionSpec{tilt_deg: std::env::var("TILT").unwrap().parse().unwrap(), slide_mm: std::env::var("SLIDE").unwrap().parse().unwrap(), lift_mm: std::env::var("LIFT").unwrap().parse().unwrap()}, ..SimConfig::default() };
    let setup = SimSetup::new(hand.clone(), object, config).unwrap();
    let g = &setup.truth.grasp;
    eprintln!("layout n {:?} f {:?} w {:?} palm {:?} surf {}", g.layout.normal, g.layout.finger_dir, g.layout.width_dir, g.layout.palm_centre, g.layout.palm_surface);
    eprintln!("object_in_palm {:?}", g.object_in_palm);
    for d in &g.layout.digits { eprintln!("digit tip {} links {:?} joints {:?}", hand.links[d.tip_link].name, d.links, d.joints); }
    eprintln!("q {:?}", g.q);
    eprintln!("touching {:?}", g.touching_links);
    for c in &setup.truth.contacts { eprintln!("contact {} {:?}", hand.links[c.link].name, c.point_link); }
    for s in setup.truth.steps.iter().step_by(50) {
        let poses = hand.link_poses_world(&s.palm_world, &s.q).unwrap();
        let r: Vec<f32> = setup.truth.contacts.iter().map(|c| ((poses[c.link].transform_point(c.point_link) - s.object_world.transform_point(c.point_object)).length()*1e3)).collect();
        eprintln!("t {} res {} min {} per {:?} q {:?}", s.t, s.ik_residual, s.min_link_distance, r, s.q);
    }
}

#[test]
fn debug_ik() {
    let (hand, object) = bundled();
    let config = SimConfig { seconds: 1.0, particles: 10, ..SimConfig::default() };
    let setup = SimSetup::new(hand.clone(), object, config).unwrap();
    let g = &setup.truth.grasp;
    let contacts = &setup.truth.contacts;
    let palm = inhand::Pose::IDENTITY;
    let obj = inhand::Pose::from_translation(g.layout.normal * 0.001) * g.object_in_palm;
    for (c, d) in g.layout.digits.iter().enumerate() {
        let mine: Vec<_> = contacts.iter().copied().filter(|k| d.links.contains(&k.link)).collect();
        let mut q = g.q.clone();
        for it in 0..6 {
            let r = inhand::sim::ik::follow_contacts(&hand, &palm, &obj, &mine, &d.joints, &mut q, &inhand::sim::ik::IkOptions { iterations: 1, ..Default::default() }).unwrap();
            eprintln!("digit {c} it {it} residual {r} q {:?}", d.joints.iter().map(|&j| q[j]).collect::<Vec<_>>());
        }
        let lim = hand.joint_limits();
        eprintln!("limits {:?}", d.joints.iter().map(|&j| lim[j]).collect::<Vec<_>>());
    }
}
