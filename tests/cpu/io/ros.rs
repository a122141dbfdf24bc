//! CDR of the ROS 2 messages: decoding bytes written by an independent encoder (Python
//! `mcap-ros2-support`, `tests/fixtures/io/make_fixtures.py`), re-encoding them to the very
//! same bytes, and refusing malformed payloads with the field and offset.

use inhand::io::ros::{
    decode_bool, decode_f32, decode_f64, encode_bool, JointState, PoseStamped, RosType, TfMessage,
    WrenchStamped,
};

use super::{fixture, read_all};

#[test]
fn independent_cdr_decodes_and_our_encoder_writes_the_same_bytes() {
    let messages = read_all(&fixture("independent.mcap"));
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    for (topic, schema, data) in &messages {
        let kind = RosType::from_name(schema).unwrap_or_else(|| panic!("type {schema}"));
        let again = match kind {
            RosType::JointState => {
                let m = JointState::decode(data).unwrap();
                assert_eq!(m.name.len(), 15);
                assert_eq!(m.name[0], "ring_pip", "the bag's own order");
                assert_eq!(m.position.len(), 15);
                m.encode()
            }
            RosType::TfMessage => {
                let m = TfMessage::decode(data).unwrap();
                assert!(!m.transforms.is_empty());
                m.encode()
            }
            RosType::PoseStamped => PoseStamped::decode(data).unwrap().encode(),
            RosType::PoseWithCovarianceStamped | RosType::PoseArray => {
                panic!("{topic}: the fixture holds no {schema} (written by track only)")
            }
            RosType::WrenchStamped => {
                let m = WrenchStamped::decode(data).unwrap();
                assert_eq!(m.header.frame_id, "palm");
                m.encode()
            }
            RosType::Bool => encode_bool(decode_bool(data).unwrap()),
            RosType::Float32 | RosType::Float64 => {
                let v = if kind == RosType::Float32 {
                    f64::from(decode_f32(data).unwrap())
                } else {
                    decode_f64(data).unwrap()
                };
                assert!((0.0..=1.0).contains(&v));
                data.clone() // no encoder of ours for these (never written)
            }
        };
        assert_eq!(&again, data, "{topic} ({schema}): re-encoded bytes differ");
        *seen.entry(schema.clone()).or_default() += 1;
    }
    assert_eq!(
        seen.len(),
        7,
        "every message type is in the fixture: {seen:?}"
    );
}

#[test]
fn the_definitions_name_their_dependencies() {
    let text = RosType::TfMessage.definition();
    for dep in [
        "MSG: geometry_msgs/TransformStamped",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: geometry_msgs/Quaternion",
    ] {
        assert!(text.contains(dep), "{dep} missing from\n{text}");
    }
    assert_eq!(
        RosType::from_name("sensor_msgs/JointState"),
        Some(RosType::JointState)
    );
    assert_eq!(RosType::from_name("sensor_msgs/msg/Imu"), None);
}

#[test]
fn malformed_payloads_name_the_field_and_offset() {
    let good = JointState {
        name: vec!["a".into(), "b".into()],
        position: vec![1.0, 2.0],
        ..JointState::default()
    }
    .encode();
    assert_eq!(JointState::decode(&good).unwrap().position, vec![1.0, 2.0]);

    let truncated = JointState::decode(&good[..good.len() - 12]).unwrap_err();
    assert!(
        truncated.field == "position" && truncated.reason.contains("cannot fit the 12 bytes"),
        "{truncated}"
    );
    let e = JointState::decode(&good[..good.len() - 8]).unwrap_err();
    assert_eq!(e.field, "velocity", "{e}");

    let header = JointState::decode(&[0, 0x10, 0, 0, 1, 2]).unwrap_err();
    assert_eq!(header.field, "encapsulation header");

    let short = JointState::decode(&[0, 1]).unwrap_err();
    assert!(short.reason.contains("shorter"), "{short}");

    // A name count of 2^31: refused before any allocation.
    let mut huge = good.clone();
    huge[20..24].copy_from_slice(&0x8000_0000u32.to_le_bytes());
    let e = JointState::decode(&huge).unwrap_err();
    assert!(e.field == "name" && e.reason.contains("cannot fit"), "{e}");

    // The first name without its NUL terminator.
    let mut unterminated = good.clone();
    unterminated[29] = b'x';
    let e = JointState::decode(&unterminated).unwrap_err();
    assert!(e.field == "name[0]" && e.reason.contains("NUL"), "{e}");

    let e = decode_bool(&[0, 1, 0, 0, 2]).unwrap_err();
    assert!(e.reason.contains("not a bool"), "{e}");
}

#[test]
fn big_endian_payloads_are_read() {
    let mut be = vec![0, 0, 0, 0];
    be.extend_from_slice(&1.25f64.to_be_bytes());
    assert_eq!(decode_f64(&be).unwrap(), 1.25);
    let mut le = vec![0, 1, 0, 0];
    le.extend_from_slice(&1.25f64.to_be_bytes());
    assert_ne!(decode_f64(&le).unwrap(), 1.25, "the byte order matters");
}
