//! Sensor files and custom sensors.

use glam::Vec3;
use inhand::hand::{load_sensor_file, TactileSensor};

use super::{error_text, load_text, robot, temp_dir, write, PLANAR_ARM};

#[test]
fn sensor_files_and_custom_sensors() {
    let (_, hand) = load_text("sensors", &robot(PLANAR_ARM));
    let hand = hand.unwrap();
    let dir = temp_dir("sensor_file");
    let file = write(
        &dir,
        "sensors.txt",
        "# name link x y z\npad tip 0.01 0 0\n\npad tip 0.02 0 0  # second point\nelbow_pad fore 0 0.01 0\n",
    );
    let sensors = load_sensor_file(&file, &hand).unwrap();
    assert_eq!(sensors.len(), 2);
    assert_eq!(sensors[0].name, "pad");
    assert_eq!(sensors[0].link, hand.link_index("tip").unwrap());
    assert_eq!(
        sensors[0].points,
        vec![Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.02, 0.0, 0.0)]
    );
    let hand = hand.with_sensors(sensors).unwrap();
    assert_eq!(hand.sensor_index("elbow_pad"), Some(1));

    for (text, line, cause) in [
        ("pad tip 0 0\n", 1, "expected 5 fields"),
        ("pad tip 0 0 0\npad toe 0 0 0\n", 2, "'toe'"),
        ("pad tip 0 0 0\npad fore 0 0 0\n", 2, "earlier lines"),
        ("\n\npad tip 0 nan 0\n", 3, "\"nan\""),
        ("# nothing\n", 0, "no sensor lines"),
    ] {
        let file = write(&dir, "bad.txt", text);
        let msg = error_text(load_sensor_file(&file, &hand));
        let at = if line > 0 {
            format!("{}:{line}", file.display())
        } else {
            file.display().to_string()
        };
        assert!(msg.contains(&at) && msg.contains(cause), "{text:?}: {msg}");
    }

    let off_hand = TactileSensor::from_points("x", 99, vec![Vec3::ZERO]).unwrap();
    let msg = error_text(hand.clone().with_sensors(vec![off_hand]));
    assert!(msg.contains("link index 99"), "{msg}");
    assert!(TactileSensor::from_points("x", 0, vec![]).is_err());
    assert!(TactileSensor::from_points("x", 0, vec![Vec3::NAN]).is_err());
}
