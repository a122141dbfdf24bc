use std::path::Path;
use std::sync::Arc;
use glam::Vec3;
use inhand::hand::{HandModel, HandOptions};
use inhand::model::ModelParams;
use inhand::object::ObjectModel;
use inhand::weigh::gpu::scenario::random_scenario;
use inhand::weigh::parry_ref::ParryWeigher;
use inhand::weigh::WeighScene;

#[test]
fn debug_pair() {
    let hand = HandModel::load_urdf(Path::new("assets/hands/inhand_hand/inhand_hand.urdf"), &HandOptions::default()).unwrap();
    let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let s = random_scenario(&hand, &object, &scene, 5883, 11).unwrap();
    let i = 4335;
    let set = &scene.sets[0];
    let parry = ParryWeigher::new(scene.clone(), &object).unwrap();
    let t = s.particles[i].inverse() * s.link_poses_world[set.link];
    eprintln!("field pair {:?}", inhand::distance::pair_distance(&scene.field, &t, set, 0.012));
    eprintln!("parry pair {:?}", parry.pair_distance(&t, set, 0.012));
    let mut best = (1.0f32, 0);
    for (k, p) in set.points.iter().enumerate() {
        let q = t.transform_point(*p);
        let sd = parry.signed_distance(q);
        if sd < best.0 { best = (sd, k); }
        if k == 603 || k == 318 || k == 51 { eprintln!("k {k} q {q} field {} parry {sd} bounds {:?} aabb {:?}", scene.field.signed_distance(q), scene.field.bounds(q), (scene.field.aabb_min, scene.field.aabb_max)); }
    }
    eprintln!("min over samples {best:?}");
}

#[test]
fn debug_repeat() {
    use inhand::weigh::{Weigh, WeighOutput};
    let ctx = super::common::gpu().unwrap();
    let hand = HandModel::load_urdf(Path::new("assets/hands/inhand_hand/inhand_hand.urdf"), &HandOptions::default()).unwrap();
    let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let s = random_scenario(&hand, &object, &scene, 5883, 11).unwrap();
    let mut cpu = inhand::weigh::fast_cpu::FastCpuWeigher::new(scene.clone());
    let mut c = WeighOutput::default();
    cpu.weigh(&s.input(), true, &mut c).unwrap();
    for rep in 0..3 {
        let mut g = inhand::weigh::gpu::GpuWeigher::new(&ctx.device, &ctx.queue, scene.clone()).unwrap();
        let mut o = WeighOutput::default();
        g.weigh(&s.input(), true, &mut o).unwrap();
        let bad: Vec<_> = o.pairs.iter().zip(&c.pairs).enumerate().filter(|(_, (a, b))| (a.distance - b.distance).abs() > 1e-5).map(|(i, (a, b))| (i, a.distance, a.sample_index, b.distance, b.sample_index)).collect();
        eprintln!("rep {rep}: {bad:?}");
    }
    // same particle 64 times
    let rep = inhand::weigh::gpu::scenario::Scenario { particles: vec![s.particles[4335]; 200], ..s.clone() };
    let mut g = inhand::weigh::gpu::GpuWeigher::new(&ctx.device, &ctx.queue, scene.clone()).unwrap();
    let mut o = WeighOutput::default();
    g.weigh(&rep.input(), true, &mut o).unwrap();
    let v: Vec<_> = o.pairs.iter().step_by(scene.sets.len()).map(|p| (p.distance, p.sample_index)).collect();
    eprintln!("repeated: {:?}", &v[..20]);
}

#[test]
fn debug_window() {
    use inhand::weigh::{Weigh, WeighOutput};
    let ctx = super::common::gpu().unwrap();
    let hand = HandModel::load_urdf(Path::new("assets/hands/inhand_hand/inhand_hand.urdf"), &HandOptions::default()).unwrap();
    let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let s = random_scenario(&hand, &object, &scene, 5883, 11).unwrap();
    let mut g = inhand::weigh::gpu::GpuWeigher::new(&ctx.device, &ctx.queue, scene.clone()).unwrap();
    for (a, b) in [(4288usize, 4352usize)] {
        let w = inhand::weigh::gpu::scenario::Scenario { particles: s.particles[a..b].to_vec(), ..s.clone() };
        let mut o = WeighOutput::default();
        g.weigh(&w.input(), true, &mut o).unwrap();
        let p = o.pairs[(4335 - a) * scene.sets.len()];
        eprintln!("window {a}..{b}: {:?}", p);
    }
}

#[test]
fn debug_sizes() {
    let hand = HandModel::load_urdf(Path::new("assets/hands/inhand_hand/inhand_hand.urdf"), &HandOptions::default()).unwrap();
    let object = ObjectModel::load(Path::new("assets/objects/bottle.obj"), Vec3::ONE).unwrap();
    let scene = Arc::new(WeighScene::new(&hand, &object, ModelParams::default()).unwrap());
    let v: Vec<_> = scene.sets.iter().map(|s| (s.name.clone(), s.points.len(), s.link)).collect();
    eprintln!("sizes {v:?} field depth {} nodes {} tris {}", scene.field.depth, scene.field.nodes.len(), scene.field.triangles.len());
}
