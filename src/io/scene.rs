//! The MCAP output: the estimate as `geometry_msgs/msg/PoseStamped` (CDR) on
//! [`ESTIMATE_TOPIC`], for ROS tools, and a 3-D scene in Foxglove's JSON schemas
//! ([`super::foxglove`]):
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
//! Log times are the steps' absolute stamps.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::MessageHeader;
use serde::Serialize;

use super::foxglove::{
    Color, FrameTransform, FrameTransforms, PointCloud, SceneEntity, SceneUpdate, Time,
    TriangleListPrimitive, Vector3, FRAME_TRANSFORMS_SCHEMA, POINT_CLOUD_SCHEMA,
    SCENE_UPDATE_SCHEMA,
};
use super::ros::{self, Header, PoseStamped, RosType};
use super::sink::{EstimateSink, Step};
use super::time::nanos_to_stamp;
use crate::hand::HandModel;
use crate::mesh::TriMesh;
use crate::object::ObjectModel;
use crate::{Error, Result};

/// The estimate for ROS tools.
pub const ESTIMATE_TOPIC: &str = "/inhand/estimate";
/// The meshes (once).
pub const SCENE_TOPIC: &str = "/inhand/scene";
/// The frames (every step).
pub const TRANSFORMS_TOPIC: &str = "/inhand/transforms";
/// The particle cloud (every step).
pub const PARTICLES_TOPIC: &str = "/inhand/particles";
/// Frame of the estimated object.
pub const ESTIMATE_FRAME: &str = "inhand/estimate";
/// Frame of the true object.
pub const TRUTH_FRAME: &str = "inhand/truth";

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

struct Channels {
    estimate: u16,
    scene: u16,
    transforms: u16,
    particles: u16,
}

/// Writes estimates and the 3-D scene to an MCAP file.
pub struct McapSink {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    hand: Arc<HandModel>,
    object: Arc<ObjectModel>,
    world_frame: String,
    channels: Channels,
    wrote_meshes: bool,
    wrote_truth_mesh: bool,
    sequence: u32,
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

impl McapSink {
    /// Creates `path`; `world_frame` names the world in the scene.
    pub fn create(
        path: &Path,
        hand: Arc<HandModel>,
        object: Arc<ObjectModel>,
        world_frame: &str,
    ) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mcap = |e: mcap::McapError| Error::invalid(path.display().to_string(), e.to_string());
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .create(BufWriter::new(file))
            .map_err(mcap)?;
        let pose_schema = writer
            .add_schema(
                RosType::PoseStamped.name(),
                ros::SCHEMA_ENCODING,
                RosType::PoseStamped.definition().as_bytes(),
            )
            .map_err(mcap)?;
        let json_schema = |w: &mut mcap::Writer<_>, name: &str, text: &str| {
            w.add_schema(name, "jsonschema", text.as_bytes())
        };
        let scene_schema =
            json_schema(&mut writer, "foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA).map_err(mcap)?;
        let tf_schema = json_schema(
            &mut writer,
            "foxglove.FrameTransforms",
            FRAME_TRANSFORMS_SCHEMA,
        )
        .map_err(mcap)?;
        let cloud_schema =
            json_schema(&mut writer, "foxglove.PointCloud", POINT_CLOUD_SCHEMA).map_err(mcap)?;
        let none = BTreeMap::new();
        let channels = Channels {
            estimate: writer
                .add_channel(pose_schema, ESTIMATE_TOPIC, ros::MESSAGE_ENCODING, &none)
                .map_err(mcap)?,
            scene: writer
                .add_channel(scene_schema, SCENE_TOPIC, "json", &none)
                .map_err(mcap)?,
            transforms: writer
                .add_channel(tf_schema, TRANSFORMS_TOPIC, "json", &none)
                .map_err(mcap)?,
            particles: writer
                .add_channel(cloud_schema, PARTICLES_TOPIC, "json", &none)
                .map_err(mcap)?,
        };
        Ok(Self {
            writer: Some(writer),
            path: path.to_path_buf(),
            hand,
            object,
            world_frame: world_frame.into(),
            channels,
            wrote_meshes: false,
            wrote_truth_mesh: false,
            sequence: 0,
        })
    }

    fn put(&mut self, channel: u16, nanos: i64, data: &[u8]) -> Result<()> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: nanos.max(0) as u64,
            publish_time: nanos.max(0) as u64,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let path = self.path.clone();
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| Error::invalid(path.display().to_string(), "already finished"))?;
        writer
            .write_to_known_channel(&header, data)
            .map_err(|e| Error::invalid(path.display().to_string(), e.to_string()))
    }

    fn put_json<T: Serialize>(&mut self, channel: u16, nanos: i64, value: &T) -> Result<()> {
        let bytes = serde_json::to_vec(value)
            .map_err(|e| Error::invalid(self.path.display().to_string(), e.to_string()))?;
        self.put(channel, nanos, &bytes)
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

impl EstimateSink for McapSink {
    fn write(&mut self, step: &Step<'_>) -> Result<()> {
        let nanos = step.reading.stamp_ns;
        let stamp = Time::from_nanos(nanos);
        if !self.wrote_meshes {
            let update = self.meshes(stamp, false);
            self.put_json(self.channels.scene, nanos, &update)?;
            self.wrote_meshes = true;
        }
        if step.reading.truth.is_some() && !self.wrote_truth_mesh {
            let update = self.meshes(stamp, true);
            self.put_json(self.channels.scene, nanos, &update)?;
            self.wrote_truth_mesh = true;
        }
        let (sec, nanosec) = nanos_to_stamp(nanos)?;
        let p = step.estimate.pose;
        let pose = PoseStamped {
            header: Header {
                sec,
                nanosec,
                frame_id: self.world_frame.clone(),
            },
            position: p.translation.as_dvec3().to_array(),
            orientation: p.rotation.to_array().map(f64::from),
        };
        self.put(self.channels.estimate, nanos, &pose.encode())?;
        let transforms = self.transforms(step, stamp)?;
        self.put_json(self.channels.transforms, nanos, &transforms)?;
        let centroid = self.object.centroid;
        let points: Vec<glam::Vec3> = step
            .particles
            .iter()
            .map(|p| p.transform_point(centroid))
            .collect();
        let cloud = PointCloud::from_points(stamp, &self.world_frame, &points);
        self.put_json(self.channels.particles, nanos, &cloud)
    }

    fn finish(&mut self) -> Result<()> {
        if let Some(mut writer) = self.writer.take() {
            writer
                .finish()
                .map_err(|e| Error::invalid(self.path.display().to_string(), e.to_string()))?;
        }
        Ok(())
    }
}
