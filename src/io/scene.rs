//! The MCAP output of `inhand track --output F.mcap`: two files, because the MCAP ros2
//! profile allows only CDR channels and Foxglove's scene is in JSON.
//!
//! `F.mcap`, a conforming ros2-profile bag ([`super::rosbag2_out`]: every channel `cdr` +
//! `ros2msg` with `offered_qos_profiles`, the `rosbag2` metadata record), what a ROS
//! localization node publishes:
//!
//! - [`POSE_TOPIC`] `geometry_msgs/msg/PoseWithCovarianceStamped`: the estimate with the
//!   cloud's covariance in ROS's convention ([`ros_covariance`]), in `--world-frame`;
//! - [`ESTIMATE_TOPIC`] `geometry_msgs/msg/PoseStamped`: the same pose without covariance
//!   (kept: the topic earlier versions wrote, which existing consumers read);
//! - [`CLOUD_TOPIC`] `geometry_msgs/msg/PoseArray`: every particle (object pose in the world)
//!   after the step;
//! - [`TF_TOPIC`] `tf2_msgs/msg/TFMessage`: world -> [`ESTIMATE_FRAME`], and world ->
//!   [`TRUTH_FRAME`] once the input has a truth. The hand's own frames are left to the
//!   robot's TF (a replayed bag would otherwise hold two publishers of them).
//!
//! `F.scene.mcap` ([`scene_path`]), no profile, the 3-D scene in Foxglove's JSON schemas
//! ([`super::foxglove`]), which opens alone in Foxglove:
//!
//! - [`SCENE_TOPIC`] (`foxglove.SceneUpdate`), written once: every link's mesh in its link
//!   frame, the object's mesh in the frame [`ESTIMATE_FRAME`], and, once the input has a
//!   truth, the object's mesh again in [`TRUTH_FRAME`]. The entities are frame-locked and
//!   never expire, so the meshes are written once and move with their frames.
//! - [`TRANSFORMS_TOPIC`] (`foxglove.FrameTransforms`), every step: world -> palm (the input's
//!   palm pose), palm -> every link (forward kinematics of the measured joints), world ->
//!   estimate, world -> truth.
//! - [`PARTICLES_TOPIC`] (`foxglove.PointCloud`), every step: the particles' object
//!   centroids in the world.
//!
//! Log times (and header stamps) are the steps' absolute stamps.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat3, DQuat};
use mcap::records::MessageHeader;
use nalgebra::Matrix6;
use serde::Serialize;

use super::foxglove::{
    Color, FrameTransform, FrameTransforms, PointCloud, SceneEntity, SceneUpdate, Time,
    TriangleListPrimitive, Vector3, FRAME_TRANSFORMS_SCHEMA, POINT_CLOUD_SCHEMA,
    SCENE_UPDATE_SCHEMA,
};
use super::ros::{
    Header, PoseArray, PoseStamped, PoseWithCovarianceStamped, RosType, TfMessage, TransformStamped,
};
use super::rosbag2_out::Ros2Writer;
use super::sink::{EstimateSink, Step};
use super::time::nanos_to_stamp;
use crate::hand::HandModel;
use crate::mesh::TriMesh;
use crate::object::ObjectModel;
use crate::pose::Pose;
use crate::{Error, Result};

/// The estimate as a pose (ROS file).
pub const ESTIMATE_TOPIC: &str = "/inhand/estimate";
/// The estimate with its covariance (ROS file).
pub const POSE_TOPIC: &str = "/inhand/pose";
/// The particles as poses (ROS file).
pub const CLOUD_TOPIC: &str = "/inhand/particle_cloud";
/// The estimate's (and the truth's) frame (ROS file).
pub const TF_TOPIC: &str = "/tf";
/// The meshes, once (scene file).
pub const SCENE_TOPIC: &str = "/inhand/scene";
/// The frames, every step (scene file).
pub const TRANSFORMS_TOPIC: &str = "/inhand/transforms";
/// The particle centroids, every step (scene file).
pub const PARTICLES_TOPIC: &str = "/inhand/particles";
/// Frame of the estimated object.
pub const ESTIMATE_FRAME: &str = "inhand/estimate";
/// Frame of the true object.
pub const TRUTH_FRAME: &str = "inhand/truth";

/// The Foxglove scene file beside the ROS output `path`: `run.mcap` -> `run.scene.mcap`.
pub fn scene_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.scene.mcap"))
}

/// The tracker's covariance (`covariance`, of `ξ_i = log(mean⁻¹ · T_i) = [v, ω]`, a
/// perturbation on the right, in the axes of the cloud's weighted `mean`) as ROS's
/// `PoseWithCovariance.covariance`: row-major 6x6 over the position error `x, y, z` and the
/// small rotations about the fixed `X, Y, Z` axes of the header's frame (the world).
///
/// With `T_i = mean · exp(ξ_i)`: the rotation `R_i = R · exp(ω_i) = exp(R ω_i) · R`, so the
/// world-axis rotation is `R ω_i` exactly; the position `p_i = p + R · V(ω_i) · v_i`, whose
/// first order is `p + R v_i` (`V = I + ½[ω]× + ...`; the neglected term is of the order of
/// `|ω| |v|`, 1 % of `|v|` at a 1° spread). Hence `Σ_ROS = J Σ Jᵀ`, `J = diag(R, R)` with `R`
/// the mean's rotation. It stays the spread about the cloud's mean: the reported pose (the
/// best particle with hysteresis) can sit beside the mean, and that offset is not added.
pub fn ros_covariance(covariance: &[[f32; 6]; 6], mean: &Pose) -> [f64; 36] {
    let q = mean.rotation.to_array().map(f64::from);
    let r = DMat3::from_quat(DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize());
    let sigma = Matrix6::from_fn(|a, b| f64::from(covariance[a][b]));
    // J: R in both diagonal blocks.
    let j = Matrix6::from_fn(|a, b| {
        if a / 3 == b / 3 {
            r.col(b % 3)[a % 3]
        } else {
            0.0
        }
    });
    let ros = j * sigma * j.transpose();
    std::array::from_fn(|i| ros[(i / 6, i % 6)])
}

const LINK_COLOR: Color = Color {
    r: 0.75,
    g: 0.75,
    b: 0.78,
    a: 1.0,
};
const ESTIMATE_COLOR: Color = Color {
    r: 0.95,
    g: 0.55,
    b: 0.1,
    a: 0.8,
};
const TRUTH_COLOR: Color = Color {
    r: 0.1,
    g: 0.7,
    b: 0.3,
    a: 0.4,
};

struct RosChannels {
    estimate: u16,
    pose: u16,
    cloud: u16,
    tf: u16,
}

struct SceneChannels {
    scene: u16,
    transforms: u16,
    particles: u16,
}

/// Writes estimates to a ROS 2 bag and the 3-D scene to a Foxglove MCAP beside it (module
/// docs).
pub struct McapSink {
    ros: Option<Ros2Writer<BufWriter<File>>>,
    scene: Option<mcap::Writer<BufWriter<File>>>,
    scene_path: PathBuf,
    hand: Arc<HandModel>,
    object: Arc<ObjectModel>,
    world_frame: String,
    ros_channels: RosChannels,
    scene_channels: SceneChannels,
    wrote_meshes: bool,
    wrote_truth_mesh: bool,
    scene_sequence: u32,
}

fn triangles(mesh: &TriMesh, color: Color) -> TriangleListPrimitive {
    TriangleListPrimitive {
        points: mesh
            .positions
            .iter()
            .map(|p| Vector3 {
                x: p.x.into(),
                y: p.y.into(),
                z: p.z.into(),
            })
            .collect(),
        color,
        indices: mesh.triangles.iter().flatten().copied().collect(),
        ..TriangleListPrimitive::default()
    }
}

fn entity(stamp: Time, frame: &str, id: &str, mesh: TriangleListPrimitive) -> SceneEntity {
    SceneEntity {
        timestamp: stamp,
        frame_id: frame.into(),
        id: id.into(),
        frame_locked: true,
        triangles: vec![mesh],
        ..SceneEntity::default()
    }
}

fn ros_channels(ros: &mut Ros2Writer<BufWriter<File>>) -> Result<RosChannels> {
    Ok(RosChannels {
        pose: ros.add_topic(POSE_TOPIC, RosType::PoseWithCovarianceStamped)?,
        estimate: ros.add_topic(ESTIMATE_TOPIC, RosType::PoseStamped)?,
        cloud: ros.add_topic(CLOUD_TOPIC, RosType::PoseArray)?,
        tf: ros.add_topic(TF_TOPIC, RosType::TfMessage)?,
    })
}

/// The scene file: no profile (Foxglove's JSON channels belong to none), JSON schemas.
fn scene_writer(path: &Path) -> Result<(mcap::Writer<BufWriter<File>>, SceneChannels)> {
    let file = File::create(path).map_err(|e| Error::io(path, e))?;
    let mcap = |e: mcap::McapError| Error::invalid(path.display().to_string(), e.to_string());
    let mut writer = mcap::WriteOptions::new()
        .profile("")
        .create(BufWriter::new(file))
        .map_err(mcap)?;
    let none = BTreeMap::new();
    let mut channel = |name: &str, text: &str, topic: &str| {
        let schema = writer.add_schema(name, "jsonschema", text.as_bytes())?;
        writer.add_channel(schema, topic, "json", &none)
    };
    let channels = SceneChannels {
        scene: channel("foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA, SCENE_TOPIC).map_err(mcap)?,
        transforms: channel(
            "foxglove.FrameTransforms",
            FRAME_TRANSFORMS_SCHEMA,
            TRANSFORMS_TOPIC,
        )
        .map_err(mcap)?,
        particles: channel("foxglove.PointCloud", POINT_CLOUD_SCHEMA, PARTICLES_TOPIC)
            .map_err(mcap)?,
    };
    Ok((writer, channels))
}

fn ros_pose(pose: &Pose) -> ([f64; 3], [f64; 4]) {
    (
        pose.translation.as_dvec3().to_array(),
        pose.rotation.to_array().map(f64::from),
    )
}

impl McapSink {
    /// Creates the ROS bag `path` and the scene file [`scene_path`]`(path)`; `world_frame`
    /// names the world in both.
    pub fn create(
        path: &Path,
        hand: Arc<HandModel>,
        object: Arc<ObjectModel>,
        world_frame: &str,
    ) -> Result<Self> {
        let mut ros = Ros2Writer::create(path)?;
        let ros_channels = ros_channels(&mut ros)?;
        let scene_path = scene_path(path);
        let (scene, scene_channels) = scene_writer(&scene_path)?;
        Ok(Self {
            ros: Some(ros),
            scene: Some(scene),
            scene_path,
            hand,
            object,
            world_frame: world_frame.into(),
            ros_channels,
            scene_channels,
            wrote_meshes: false,
            wrote_truth_mesh: false,
            scene_sequence: 0,
        })
    }

    fn finished(&self) -> Error {
        Error::invalid(self.scene_path.display().to_string(), "already finished")
    }

    fn put_ros(&mut self, channel: u16, nanos: i64, data: &[u8]) -> Result<()> {
        let finished = self.finished();
        self.ros
            .as_mut()
            .ok_or(finished)?
            .write(channel, nanos, data)
    }

    fn put_scene(&mut self, channel: u16, nanos: i64, data: &[u8]) -> Result<()> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.scene_sequence,
            log_time: nanos.max(0) as u64,
            publish_time: nanos.max(0) as u64,
        };
        self.scene_sequence = self.scene_sequence.wrapping_add(1);
        let finished = self.finished();
        let name = self.scene_path.display().to_string();
        self.scene
            .as_mut()
            .ok_or(finished)?
            .write_to_known_channel(&header, data)
            .map_err(|e| Error::invalid(name, e.to_string()))
    }

    fn put_json<T: Serialize>(&mut self, channel: u16, nanos: i64, value: &T) -> Result<()> {
        let bytes = serde_json::to_vec(value)
            .map_err(|e| Error::invalid(self.scene_path.display().to_string(), e.to_string()))?;
        self.put_scene(channel, nanos, &bytes)
    }

    /// The SceneUpdate of the meshes (links and estimate; the truth's once it is known).
    fn meshes(&self, stamp: Time, truth: bool) -> SceneUpdate {
        let mut entities = Vec::new();
        if !truth {
            for link in &self.hand.links {
                if let Some(geometry) = &link.geometry {
                    entities.push(entity(
                        stamp,
                        &link.name,
                        &format!("link/{}", link.name),
                        triangles(&geometry.mesh, LINK_COLOR),
                    ));
                }
            }
            entities.push(entity(
                stamp,
                ESTIMATE_FRAME,
                "object/estimate",
                triangles(&self.object.mesh, ESTIMATE_COLOR),
            ));
        } else {
            entities.push(entity(
                stamp,
                TRUTH_FRAME,
                "object/truth",
                triangles(&self.object.mesh, TRUTH_COLOR),
            ));
        }
        SceneUpdate {
            entities,
            ..SceneUpdate::default()
        }
    }

    /// The step's frames.
    fn transforms(&self, step: &Step<'_>, stamp: Time) -> Result<FrameTransforms> {
        let palm = self.hand.links[0].name.as_str();
        let world = self.world_frame.as_str();
        let mut transforms = vec![FrameTransform::new(
            stamp,
            world,
            palm,
            &step.reading.palm_world,
        )];
        let links = self.hand.forward_kinematics(&step.reading.joints)?;
        for (link, pose) in self.hand.links.iter().zip(&links).skip(1) {
            transforms.push(FrameTransform::new(stamp, palm, &link.name, pose));
        }
        transforms.push(FrameTransform::new(
            stamp,
            world,
            ESTIMATE_FRAME,
            &step.estimate.pose,
        ));
        if let Some(truth) = &step.reading.truth {
            transforms.push(FrameTransform::new(stamp, world, TRUTH_FRAME, truth));
        }
        Ok(FrameTransforms { transforms })
    }
}

impl McapSink {
    /// The ROS file's messages of a step.
    fn write_ros(&mut self, step: &Step<'_>) -> Result<()> {
        let nanos = step.reading.stamp_ns;
        let (sec, nanosec) = nanos_to_stamp(nanos)?;
        let header = Header {
            sec,
            nanosec,
            frame_id: self.world_frame.clone(),
        };
        let e = step.estimate;
        let (position, orientation) = ros_pose(&e.pose);
        let with_covariance = PoseWithCovarianceStamped {
            header: header.clone(),
            position,
            orientation,
            covariance: ros_covariance(&e.covariance, &e.mean),
        };
        self.put_ros(self.ros_channels.pose, nanos, &with_covariance.encode())?;
        let pose = PoseStamped {
            header: header.clone(),
            position,
            orientation,
        };
        self.put_ros(self.ros_channels.estimate, nanos, &pose.encode())?;
        let cloud = PoseArray {
            header: header.clone(),
            poses: step.particles.iter().map(ros_pose).collect(),
        };
        self.put_ros(self.ros_channels.cloud, nanos, &cloud.encode())?;
        let transform = |child: &str, pose: &Pose| {
            let (translation, rotation) = ros_pose(pose);
            TransformStamped {
                header: header.clone(),
                child_frame_id: child.into(),
                translation,
                rotation,
            }
        };
        let mut transforms = vec![transform(ESTIMATE_FRAME, &e.pose)];
        if let Some(truth) = &step.reading.truth {
            transforms.push(transform(TRUTH_FRAME, truth));
        }
        let tf = TfMessage { transforms }.encode();
        self.put_ros(self.ros_channels.tf, nanos, &tf)
    }

    /// The scene file's messages of a step.
    fn write_scene(&mut self, step: &Step<'_>) -> Result<()> {
        let nanos = step.reading.stamp_ns;
        let stamp = Time::from_nanos(nanos);
        if !self.wrote_meshes {
            let update = self.meshes(stamp, false);
            self.put_json(self.scene_channels.scene, nanos, &update)?;
            self.wrote_meshes = true;
        }
        if step.reading.truth.is_some() && !self.wrote_truth_mesh {
            let update = self.meshes(stamp, true);
            self.put_json(self.scene_channels.scene, nanos, &update)?;
            self.wrote_truth_mesh = true;
        }
        let transforms = self.transforms(step, stamp)?;
        self.put_json(self.scene_channels.transforms, nanos, &transforms)?;
        let centroid = self.object.centroid;
        let points: Vec<glam::Vec3> = step
            .particles
            .iter()
            .map(|p| p.transform_point(centroid))
            .collect();
        let cloud = PointCloud::from_points(stamp, &self.world_frame, &points);
        self.put_json(self.scene_channels.particles, nanos, &cloud)
    }
}

impl EstimateSink for McapSink {
    fn write(&mut self, step: &Step<'_>) -> Result<()> {
        self.write_ros(step)?;
        self.write_scene(step)
    }

    fn finish(&mut self) -> Result<()> {
        if let Some(ros) = self.ros.take() {
            ros.finish()?;
        }
        if let Some(mut scene) = self.scene.take() {
            scene.finish().map_err(|e| {
                Error::invalid(self.scene_path.display().to_string(), e.to_string())
            })?;
        }
        Ok(())
    }
}
