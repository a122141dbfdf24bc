use inhand::sim::run::SimSetup;
use inhand::sim::SimConfig;
use std::path::Path;
fn main() {
    let config = SimConfig::default();
    let setup = SimSetup::load(Path::new("assets/hands/inhand_hand/inhand_hand.urdf"), Path::new("assets/objects/bottle.obj"), config).unwrap();
    let hand = &setup.hand;
    let g = &setup.truth.grasp;
    println!("layout n {:?} f {:?} w {:?} palm_surface {}", g.layout.normal, g.layout.finger_dir, g.layout.width_dir, g.layout.palm_surface);
    println!("object_in_palm {:?}", g.object_in_palm);
    let act = hand.actuated_joints();
    for (i, &j) in act.iter().enumerate() {
        println!("  {} = {:.3} limits {:.3}..{:.3} closing {:.3}", hand.joints[j].name, g.q[i], hand.joints[j].lower, hand.joints[j].upper, g.closing_limit[i]);
    }
    for (d, t) in g.layout.digits.iter().zip(&g.touching_links) {
        println!("digit tip {} touching {:?}", hand.links[d.tip_link].name, t.iter().map(|&l| hand.links[l].name.clone()).collect::<Vec<_>>());
    }
    for c in &setup.truth.contacts {
        println!("contact {} link {:?} obj {:?}", hand.links[c.link].name, c.point_link, c.point_object);
    }
    let mut probe = inhand::sim::truth::TruthProbe::new(setup.scene.clone());
    for (k, s) in setup.truth.steps.iter().enumerate() {
        if k % 60 == 0 {
            let poses = hand.link_poses_world(&s.palm_world, &s.q).unwrap();
            let pairs = probe.pairs(&s.object_world, &poses).unwrap().to_vec();
            let mut ds = String::new();
            for (set, p) in setup.scene.sets.iter().zip(&pairs) {
                if set.kind == inhand::weigh::SetKind::Link && p.distance < 0.004 {
                    ds += &format!(" {}:{:.2}", hand.links[set.link].name, p.distance * 1e3);
                }
            }
            println!("t {:.1} ik {:.2} mm min {:.2} mm |{}", s.t, s.ik_residual * 1e3, s.min_link_distance * 1e3, ds);
        }
    }
}
