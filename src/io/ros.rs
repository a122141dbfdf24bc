//! The ROS 2 messages `inhand track` reads and writes, their CDR form ([`super::cdr`]) and
//! their `ros2msg` definitions (the schema text an MCAP channel carries, dependencies after
//! `===` separator lines, as rosbag2 writes them).
//!
//! Read: `sensor_msgs/msg/JointState`, `tf2_msgs/msg/TFMessage`, `std_msgs/msg/Bool`,
//! `std_msgs/msg/Float32`, `std_msgs/msg/Float64`, `geometry_msgs/msg/WrenchStamped`,
//! `geometry_msgs/msg/PoseStamped`. Written: the same (a recording), and for the estimates
//! `PoseStamped`, `geometry_msgs/msg/PoseWithCovarianceStamped`, `geometry_msgs/msg/PoseArray`
//! and `TFMessage` ([`super::scene`]).

use super::cdr::{CdrReader, CdrResult, CdrWriter};

/// The `ros2msg` schema encoding name used in MCAP.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// The CDR message encoding name used in MCAP.
pub const MESSAGE_ENCODING: &str = "cdr";

const SEPARATOR: &str =
    "================================================================================\n";

const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str =
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const TRANSFORM: &str = "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n";
const TRANSFORM_STAMPED: &str = "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\n\
     string child_frame_id\nTransform transform\n";
const POSE: &str = "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n";
const POSE_WITH_COVARIANCE: &str =
    "MSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n";
const WRENCH: &str = "MSG: geometry_msgs/Wrench\nVector3 force\nVector3 torque\n";

/// A message definition: the main text followed by its dependencies.
fn definition(main: &str, deps: &[&str]) -> String {
    let mut text = main.to_owned();
    for dep in deps {
        text.push_str(SEPARATOR);
        text.push_str(dep);
    }
    text
}

/// The ROS 2 message types of this module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RosType {
    /// `sensor_msgs/msg/JointState`.
    JointState,
    /// `tf2_msgs/msg/TFMessage`.
    TfMessage,
    /// `std_msgs/msg/Bool`.
    Bool,
    /// `std_msgs/msg/Float32`.
    Float32,
    /// `std_msgs/msg/Float64`.
    Float64,
    /// `geometry_msgs/msg/WrenchStamped`.
    WrenchStamped,
    /// `geometry_msgs/msg/PoseStamped`.
    PoseStamped,
    /// `geometry_msgs/msg/PoseWithCovarianceStamped` (written: the estimate and its spread).
    PoseWithCovarianceStamped,
    /// `geometry_msgs/msg/PoseArray` (written: the particles).
    PoseArray,
}

impl RosType {
    /// Every type, for lookups by name.
    pub const ALL: [RosType; 9] = [
        RosType::JointState,
        RosType::TfMessage,
        RosType::Bool,
        RosType::Float32,
        RosType::Float64,
        RosType::WrenchStamped,
        RosType::PoseStamped,
        RosType::PoseWithCovarianceStamped,
        RosType::PoseArray,
    ];

    /// The schema name, e.g. `sensor_msgs/msg/JointState`.
    pub fn name(self) -> &'static str {
        match self {
            RosType::JointState => "sensor_msgs/msg/JointState",
            RosType::TfMessage => "tf2_msgs/msg/TFMessage",
            RosType::Bool => "std_msgs/msg/Bool",
            RosType::Float32 => "std_msgs/msg/Float32",
            RosType::Float64 => "std_msgs/msg/Float64",
            RosType::WrenchStamped => "geometry_msgs/msg/WrenchStamped",
            RosType::PoseStamped => "geometry_msgs/msg/PoseStamped",
            RosType::PoseWithCovarianceStamped => "geometry_msgs/msg/PoseWithCovarianceStamped",
            RosType::PoseArray => "geometry_msgs/msg/PoseArray",
        }
    }

    /// The type of a schema name; ROS 1 style names without `/msg/` are accepted too.
    pub fn from_name(name: &str) -> Option<RosType> {
        let canonical = name.replacen('/', "/msg/", usize::from(!name.contains("/msg/")));
        Self::ALL.into_iter().find(|t| t.name() == canonical)
    }

    /// The `ros2msg` definition text.
    pub fn definition(self) -> String {
        match self {
            RosType::JointState => definition(
                "std_msgs/Header header\nstring[] name\nfloat64[] position\n\
                 float64[] velocity\nfloat64[] effort\n",
                &[HEADER, TIME],
            ),
            RosType::TfMessage => definition(
                "geometry_msgs/TransformStamped[] transforms\n",
                &[
                    TRANSFORM_STAMPED,
                    HEADER,
                    TIME,
                    TRANSFORM,
                    QUATERNION,
                    VECTOR3,
                ],
            ),
            RosType::Bool => "bool data\n".to_owned(),
            RosType::Float32 => "float32 data\n".to_owned(),
            RosType::Float64 => "float64 data\n".to_owned(),
            RosType::WrenchStamped => definition(
                "std_msgs/Header header\nWrench wrench\n",
                &[HEADER, TIME, WRENCH, VECTOR3],
            ),
            RosType::PoseStamped => definition(
                "std_msgs/Header header\nPose pose\n",
                &[HEADER, TIME, POSE, POINT, QUATERNION],
            ),
            RosType::PoseWithCovarianceStamped => definition(
                "std_msgs/Header header\nPoseWithCovariance pose\n",
                &[HEADER, TIME, POSE_WITH_COVARIANCE, POSE, POINT, QUATERNION],
            ),
            RosType::PoseArray => definition(
                "std_msgs/Header header\nPose[] poses\n",
                &[HEADER, TIME, POSE, POINT, QUATERNION],
            ),
        }
    }
}

/// `std_msgs/Header`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Header {
    /// `stamp.sec`.
    pub sec: i32,
    /// `stamp.nanosec`.
    pub nanosec: u32,
    /// `frame_id`.
    pub frame_id: String,
}

impl Header {
    fn read(r: &mut CdrReader<'_>) -> CdrResult<Header> {
        Ok(Header {
            sec: r.i32("header.stamp.sec")?,
            nanosec: r.u32("header.stamp.nanosec")?,
            frame_id: r.string("header.frame_id")?,
        })
    }

    fn write(&self, w: &mut CdrWriter) {
        w.i32(self.sec);
        w.u32(self.nanosec);
        w.string(&self.frame_id);
    }
}

/// `sensor_msgs/msg/JointState`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointState {
    /// Header (stamp: when the joints were measured).
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, radians or metres, one per name (or empty).
    pub position: Vec<f64>,
    /// Velocities (unused by the tracker).
    pub velocity: Vec<f64>,
    /// Efforts (unused by the tracker).
    pub effort: Vec<f64>,
}

impl JointState {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> CdrResult<Self> {
        let mut r = CdrReader::new(bytes)?;
        Ok(JointState {
            header: Header::read(&mut r)?,
            name: r.strings("name")?,
            position: r.f64s("position")?,
            velocity: r.f64s("velocity")?,
            effort: r.f64s("effort")?,
        })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        w.strings(&self.name);
        w.f64s(&self.position);
        w.f64s(&self.velocity);
        w.f64s(&self.effort);
        w.finish()
    }
}

/// `geometry_msgs/msg/TransformStamped`: `child_frame_id`'s pose in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TransformStamped {
    /// Header: the parent frame and the stamp.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// Translation, metres.
    pub translation: [f64; 3],
    /// Rotation quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

fn read3(r: &mut CdrReader<'_>, field: &str) -> CdrResult<[f64; 3]> {
    Ok([
        r.f64(&format!("{field}.x"))?,
        r.f64(&format!("{field}.y"))?,
        r.f64(&format!("{field}.z"))?,
    ])
}

fn read4(r: &mut CdrReader<'_>, field: &str) -> CdrResult<[f64; 4]> {
    let [x, y, z] = read3(r, field)?;
    Ok([x, y, z, r.f64(&format!("{field}.w"))?])
}

fn write_all(w: &mut CdrWriter, values: &[f64]) {
    for &v in values {
        w.f64(v);
    }
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl TfMessage {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> CdrResult<Self> {
        let mut r = CdrReader::new(bytes)?;
        // A TransformStamped has at least 4 + 4 + 4 + 4 + 56 bytes.
        let n = r.count("transforms", 72)?;
        let mut transforms = Vec::with_capacity(n);
        for i in 0..n {
            let header = Header::read(&mut r).map_err(|mut e| {
                e.field = format!("transforms[{i}].{}", e.field);
                e
            })?;
            let child_frame_id = r.string(&format!("transforms[{i}].child_frame_id"))?;
            let translation = read3(&mut r, &format!("transforms[{i}].transform.translation"))?;
            let rotation = read4(&mut r, &format!("transforms[{i}].transform.rotation"))?;
            transforms.push(TransformStamped {
                header,
                child_frame_id,
                translation,
                rotation,
            });
        }
        Ok(TfMessage { transforms })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        w.count(self.transforms.len());
        for t in &self.transforms {
            t.header.write(&mut w);
            w.string(&t.child_frame_id);
            write_all(&mut w, &t.translation);
            write_all(&mut w, &t.rotation);
        }
        w.finish()
    }
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseStamped {
    /// Header: the frame the pose is in, and the stamp.
    pub header: Header,
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

impl PoseStamped {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> CdrResult<Self> {
        let mut r = CdrReader::new(bytes)?;
        Ok(PoseStamped {
            header: Header::read(&mut r)?,
            position: read3(&mut r, "pose.position")?,
            orientation: read4(&mut r, "pose.orientation")?,
        })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        write_all(&mut w, &self.position);
        write_all(&mut w, &self.orientation);
        w.finish()
    }
}

/// `geometry_msgs/msg/PoseWithCovarianceStamped`: a pose and the covariance of its error,
/// row-major 6x6 over `x, y, z` (metres) and the rotations about the `X, Y, Z` axes of
/// `header.frame_id` (radians). [`super::scene::ros_covariance`] maps the tracker's covariance
/// to it.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseWithCovarianceStamped {
    /// Header: the frame the pose and the covariance are in, and the stamp.
    pub header: Header,
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Row-major 6x6 covariance.
    pub covariance: [f64; 36],
}

impl PoseWithCovarianceStamped {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> CdrResult<Self> {
        let mut r = CdrReader::new(bytes)?;
        let header = Header::read(&mut r)?;
        let position = read3(&mut r, "pose.pose.position")?;
        let orientation = read4(&mut r, "pose.pose.orientation")?;
        let mut covariance = [0.0; 36];
        for (i, c) in covariance.iter_mut().enumerate() {
            // A fixed-size array: no count, the elements only.
            *c = r.f64(&format!("pose.covariance[{i}]"))?;
        }
        Ok(Self {
            header,
            position,
            orientation,
            covariance,
        })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        write_all(&mut w, &self.position);
        write_all(&mut w, &self.orientation);
        write_all(&mut w, &self.covariance);
        w.finish()
    }
}

/// `geometry_msgs/msg/PoseArray`: poses in `header.frame_id`, each `(position, [x, y, z, w])`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseArray {
    /// Header: the frame of the poses, and the stamp.
    pub header: Header,
    /// The poses: position (metres) and orientation `[x, y, z, w]`.
    pub poses: Vec<([f64; 3], [f64; 4])>,
}

impl PoseArray {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> CdrResult<Self> {
        let mut r = CdrReader::new(bytes)?;
        let header = Header::read(&mut r)?;
        // A Pose is 7 float64s.
        let n = r.count("poses", 56)?;
        let mut poses = Vec::with_capacity(n);
        for i in 0..n {
            let position = read3(&mut r, &format!("poses[{i}].position"))?;
            let orientation = read4(&mut r, &format!("poses[{i}].orientation"))?;
            poses.push((position, orientation));
        }
        Ok(Self { header, poses })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        w.count(self.poses.len());
        for (position, orientation) in &self.poses {
            write_all(&mut w, position);
            write_all(&mut w, orientation);
        }
        w.finish()
    }
}

/// `geometry_msgs/msg/WrenchStamped`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WrenchStamped {
    /// Header.
    pub header: Header,
    /// Force, newtons.
    pub force: [f64; 3],
    /// Torque, newton-metres.
    pub torque: [f64; 3],
}

impl WrenchStamped {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> CdrResult<Self> {
        let mut r = CdrReader::new(bytes)?;
        Ok(WrenchStamped {
            header: Header::read(&mut r)?,
            force: read3(&mut r, "wrench.force")?,
            torque: read3(&mut r, "wrench.torque")?,
        })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        write_all(&mut w, &self.force);
        write_all(&mut w, &self.torque);
        w.finish()
    }
}

/// `std_msgs/msg/Bool`: decodes the `data` field.
pub fn decode_bool(bytes: &[u8]) -> CdrResult<bool> {
    CdrReader::new(bytes)?.bool("data")
}

/// `std_msgs/msg/Bool` as CDR.
pub fn encode_bool(v: bool) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.bool(v);
    w.finish()
}

/// `std_msgs/msg/Float32`: decodes the `data` field.
pub fn decode_f32(bytes: &[u8]) -> CdrResult<f32> {
    CdrReader::new(bytes)?.f32("data")
}

/// `std_msgs/msg/Float64`: decodes the `data` field.
pub fn decode_f64(bytes: &[u8]) -> CdrResult<f64> {
    CdrReader::new(bytes)?.f64("data")
}
