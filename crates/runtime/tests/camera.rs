//! The simulated camera as a live frame source behind the capture ring.

use robosoc_capture::Ring;
use robosoc_runtime::match_loop::SimulatedCamera;
use robosoc_runtime::MatchConfig;

#[test]
fn simulated_camera_feeds_the_ring() {
    let cfg = MatchConfig {
        duration: Some(0.5),
        ..MatchConfig::default()
    };
    let mut ring = Ring::start(Box::new(SimulatedCamera::new(cfg).unwrap()), None);
    let mut n = 0;
    while let Some(c) = ring.take_newest().unwrap() {
        assert_eq!(c.image.dimensions(), (640, 480));
        n += 1;
        ring.release(c);
    }
    let s = ring.stats();
    assert_eq!(s.captured, 30);
    assert_eq!(n as u64 + s.dropped, 30);
}
