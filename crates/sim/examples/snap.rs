use robosoc_geom::*;
use robosoc_sim::*;
fn main() {
    let field = FieldPreset::Vsss3v3.geometry();
    let mut ids = vec![];
    for s in [Side::Home, Side::Away] { for n in 0..3 { ids.push(RobotId::new(s, n)); } }
    let mut sim = Simulator::new(field.clone(), PhysicsParams::default(), &ids);
    let mut refe = Referee::new(RefereeConfig::default());
    refe.start(&mut sim);
    sim.place_ball(Vec2::new(0.3, 0.2), Vec2::ZERO);
    sim.place_robot(ids[1], Pose::new(0.2, -0.3, 0.7));
    let mut cam = Camera::new(CameraConfig::default(), &field, 0.075, 0.02135, 1).unwrap();
    let st = sim.state();
    let f = cam.render(&st, None);
    f.image.save("/tmp/snap.png").unwrap();
    let t = std::time::Instant::now();
    for _ in 0..200 { cam.render(&st, None); }
    println!("{:?} per frame", t.elapsed()/200);
    let t = std::time::Instant::now();
    for _ in 0..600 { sim.step(); }
    println!("{:?} per sim frame", t.elapsed()/600);
}
