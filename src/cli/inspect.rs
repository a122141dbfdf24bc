//! `inhand inspect`: loads a URDF hand (and optionally an object mesh) and reports its links,
//! joints and meshes, as a table or as one JSON object (`--json`).
//!
//! The object is loaded with `TriMesh::load` + `weld` and reported whatever it is (open edges,
//! self-intersection, thinnest piece, sharpest edge); then the checks `ObjectModel` makes
//! decide the exit status: an object the tracker would refuse gives its error (exit status
//! 2) after the report.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use glam::Vec3;
use inhand::hand::{HandModel, HandOptions, JointKind};
use inhand::mesh::{SharpEdge, Thickness, TriMesh, DEFAULT_WELD_TOLERANCE};
use inhand::object::{checked_report, MeshOptions, ObjectModel};
use serde::Serialize;

/// Arguments of `inhand inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// URDF file of the hand.
    #[arg(long)]
    pub hand: PathBuf,
    /// Object mesh (.obj or .stl, metres) to report as well.
    #[arg(long)]
    pub object: Option<PathBuf>,
    #[command(flatten)]
    pub mesh: super::common::MeshArgs,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Target spacing of the link surface samples, metres.
    #[arg(long, default_value_t = inhand::hand::DEFAULT_SAMPLE_SPACING)]
    pub spacing: f32,
}

/// The whole report (the `--json` output).
#[derive(Serialize)]
struct Report {
    hand: String,
    source: String,
    actuated_joints: usize,
    links: Vec<LinkReport>,
    joints: Vec<JointReport>,
    sensors: Vec<SensorReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    object: Option<ObjectReport>,
}

/// One link; the mesh fields are `null` for a link without geometry.
#[derive(Serialize)]
struct LinkReport {
    name: String,
    /// Whether the link has visual/collision geometry at all.
    geometry: bool,
    triangles: usize,
    /// Closed after welding (no open, no non-manifold edges); `null` without geometry.
    closed: Option<bool>,
    welded_vertices: usize,
    samples: usize,
    /// Link-frame bounding box, metres; `null` without geometry.
    aabb_min: Option<[f32; 3]>,
    aabb_max: Option<[f32; 3]>,
}

/// One joint; infinite limits (continuous joints) are `null`.
#[derive(Serialize)]
struct JointReport {
    name: String,
    kind: JointKind,
    parent: String,
    child: String,
    lower: Option<f32>,
    upper: Option<f32>,
    /// Name of the joint this one follows through `<mimic>`.
    mimic: Option<String>,
}

/// One tactile sensor.
#[derive(Serialize)]
struct SensorReport {
    name: String,
    link: String,
    points: usize,
}

/// The object mesh after welding.
#[derive(Serialize)]
struct ObjectReport {
    path: String,
    triangles: usize,
    welded_vertices: usize,
    closed: bool,
    open_edges: usize,
    non_manifold_edges: usize,
    inconsistent_edges: usize,
    /// The self-intersection that decides (the first refused pair, else the deepest
    /// accepted one; welded mesh), `null` when the surface has none (or is open).
    self_intersection: Option<SelfIntersectionReport>,
    /// The thinnest edge-connected piece (mean thickness `2·V/A`).
    thinnest_piece: Option<Thickness>,
    /// The sharpest edge (angle between its triangles, one folded back).
    sharpest_edge: Option<SharpEdge>,
    /// Why the tracker would refuse this object (`inspect` then exits with status 2),
    /// `null` when it would track it.
    refused: Option<String>,
    /// Signed volume, m³ (positive: outward).
    volume_m3: f64,
    aabb_min: [f32; 3],
    aabb_max: [f32; 3],
}

/// A self-intersection in the report, millimetres.
#[derive(Serialize)]
struct SelfIntersectionReport {
    /// The two triangles (welded mesh).
    triangles: [usize; 2],
    /// How far the farthest corner of either lies behind the other's plane.
    depth_mm: f64,
    /// Length of the crossing segment; `null` for a coplanar overlap or a fold.
    segment_mm: Option<f64>,
    /// Within `--mesh-tolerance-mm` (loaded with a warning) or not (refused).
    accepted: bool,
    /// Intersecting pairs in all.
    pairs: usize,
}

/// Runs the subcommand.
pub fn run(args: Args) -> inhand::Result<ExitCode> {
    if !(args.spacing.is_finite() && args.spacing > 0.0) {
        return Err(inhand::Error::invalid(
            "--spacing",
            format!("{} m: must be a finite distance > 0", args.spacing),
        ));
    }
    let options = HandOptions {
        sample_spacing: args.spacing,
        ..HandOptions::default()
    };
    let hand = HandModel::load_urdf(&args.hand, &options)?;
    let mesh_options = args.mesh.options()?;
    let (object, refusal) = match args.object.as_deref() {
        Some(path) => {
            let (report, refusal) = inspect_object(path, &mesh_options)?;
            (Some(report), refusal)
        }
        None => (None, None),
    };
    let report = hand_report(&hand, object);
    let text = if args.json {
        let mut text = serde_json::to_string_pretty(&report)
            .map_err(|e| inhand::Error::invalid("--json", format!("cannot encode report: {e}")))?;
        text.push('\n');
        text
    } else {
        tables(&report)
    };
    // A closed pipe (`inspect | head`) is the reader's choice, not an error worth a panic.
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(inhand::Error::io("<stdout>", e))
        }
        _ => match refusal {
            Some(error) => Err(error),
            None => Ok(ExitCode::SUCCESS),
        },
    }
}

fn hand_report(hand: &HandModel, object: Option<ObjectReport>) -> Report {
    let links = hand
        .links
        .iter()
        .map(|link| match &link.geometry {
            Some(g) => {
                let (lo, hi) = g.mesh.aabb();
                LinkReport {
                    name: link.name.clone(),
                    geometry: true,
                    triangles: g.mesh.triangles.len(),
                    closed: Some(g.closed),
                    welded_vertices: g.mesh.positions.len(),
                    samples: g.samples.len(),
                    aabb_min: Some(lo.to_array()),
                    aabb_max: Some(hi.to_array()),
                }
            }
            None => LinkReport {
                name: link.name.clone(),
                geometry: false,
                triangles: 0,
                closed: None,
                welded_vertices: 0,
                samples: 0,
                aabb_min: None,
                aabb_max: None,
            },
        })
        .collect();
    let finite = |v: f32| v.is_finite().then_some(v);
    let joints = hand
        .joints
        .iter()
        .map(|j| JointReport {
            name: j.name.clone(),
            kind: j.kind,
            parent: hand.links[j.parent].name.clone(),
            child: hand.links[j.child].name.clone(),
            lower: finite(j.lower),
            upper: finite(j.upper),
            mimic: j.mimic.map(|m| hand.joints[m.joint].name.clone()),
        })
        .collect();
    let sensors = hand
        .sensors
        .iter()
        .map(|s| SensorReport {
            name: s.name.clone(),
            link: hand.links[s.link].name.clone(),
            points: s.points.len(),
        })
        .collect();
    Report {
        hand: hand.name.clone(),
        source: hand.source.display().to_string(),
        actuated_joints: hand.actuated_joints().len(),
        links,
        joints,
        sensors,
        object,
    }
}

/// The report of an object mesh, and the error the tracker's loading would give for it.
fn inspect_object(
    path: &std::path::Path,
    options: &MeshOptions,
) -> inhand::Result<(ObjectReport, Option<inhand::Error>)> {
    let raw = TriMesh::load(path, Vec3::ONE)?;
    let mesh = raw.weld(DEFAULT_WELD_TOLERANCE);
    let (report, found) = checked_report(&mesh, options);
    let (lo, hi) = mesh.aabb();
    // What `ObjectModel` says decides: the report above is what it is built from.
    let refusal = ObjectModel::from_mesh_with(raw, options).err();
    Ok((
        ObjectReport {
            path: path.display().to_string(),
            triangles: mesh.triangles.len(),
            welded_vertices: mesh.positions.len(),
            closed: report.closed(),
            open_edges: report.open_edges,
            non_manifold_edges: report.non_manifold_edges,
            inconsistent_edges: report.inconsistent_edges,
            self_intersection: found.map(|f| SelfIntersectionReport {
                triangles: f.triangles,
                depth_mm: f.depth_m * 1e3,
                segment_mm: f.segment_m.map(|l| l * 1e3),
                accepted: f.accepted,
                pairs: f.pairs,
            }),
            thinnest_piece: mesh.thinnest_component(),
            sharpest_edge: mesh.sharpest_edge(),
            refused: refusal.as_ref().map(ToString::to_string),
            volume_m3: report.signed_volume,
            aabb_min: lo.to_array(),
            aabb_max: hi.to_array(),
        },
        refusal,
    ))
}

fn tables(r: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "hand '{}' ({}): {} links, {} joints, {} actuated, {} sensors",
        r.hand,
        r.source,
        r.links.len(),
        r.joints.len(),
        r.actuated_joints,
        r.sensors.len()
    );
    let _ = writeln!(
        out,
        "\n{:<24} {:>9} {:>7} {:>8} {:>7}  bounding box (link frame, mm)",
        "link", "triangles", "closed", "vertices", "samples"
    );
    for l in &r.links {
        let closed = l.closed.map_or("-", |c| if c { "yes" } else { "NO" });
        let bbox = match (l.aabb_min, l.aabb_max) {
            (Some(lo), Some(hi)) => format!("{} .. {}", mm(lo), mm(hi)),
            _ => "(no geometry)".to_string(),
        };
        let _ = writeln!(
            out,
            "{:<24} {:>9} {:>7} {:>8} {:>7}  {bbox}",
            l.name, l.triangles, closed, l.welded_vertices, l.samples
        );
    }
    let _ = writeln!(
        out,
        "\n{:<24} {:<10} {:>10} {:>10}  mimic",
        "joint", "kind", "lower", "upper"
    );
    for j in &r.joints {
        let limit = |v: Option<f32>| v.map_or("inf".to_string(), |v| format!("{v:.4}"));
        let _ = writeln!(
            out,
            "{:<24} {:<10} {:>10} {:>10}  {}",
            j.name,
            format!("{:?}", j.kind).to_lowercase(),
            limit(j.lower),
            limit(j.upper),
            j.mimic.as_deref().unwrap_or("-")
        );
    }
    if !r.sensors.is_empty() {
        let _ = writeln!(out, "\nsensors: {}", sensor_list(&r.sensors));
    }
    if let Some(o) = &r.object {
        let _ = writeln!(
            out,
            "\nobject {}: {} triangles, {} welded vertices, closed: {}, open edges {}, \
             non-manifold {}, inconsistent {}, self-intersection {}, volume {:.3} cm³, \
             bbox {} .. {} mm",
            o.path,
            o.triangles,
            o.welded_vertices,
            if o.closed { "yes" } else { "NO" },
            o.open_edges,
            o.non_manifold_edges,
            o.inconsistent_edges,
            o.self_intersection
                .as_ref()
                .map_or("none".to_string(), |s| format!(
                    "triangles {} and {} ({:.4} mm deep, {})",
                    s.triangles[0],
                    s.triangles[1],
                    s.depth_mm,
                    if s.accepted { "accepted" } else { "refused" }
                )),
            o.volume_m3 * 1e6,
            mm(o.aabb_min),
            mm(o.aabb_max)
        );
    }
    out
}

fn sensor_list(sensors: &[SensorReport]) -> String {
    sensors
        .iter()
        .map(|s| format!("{} ({} points on {})", s.name, s.points, s.link))
        .collect::<Vec<_>>()
        .join(", ")
}

fn mm(v: [f32; 3]) -> String {
    format!("({:.1}, {:.1}, {:.1})", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3)
}
