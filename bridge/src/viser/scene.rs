//! What the bridge shows in the viser client, as viser 1.1.1 messages ([`super::wire`]): the
//! camera cloud, the sampled points coloured by the task's heatmap, the ranked grasps as gripper
//! wireframes (the selected one thicker and green), and a control panel with the task, the
//! generator, the number of test-time camera rolls, the most rounds of candidates, the fine
//! ranking's weight and `S_V`, the approach cone, a detect button, the grasp list, a send button and a status line.
//!
//! Everything here is plain data in, [`Batch`] out; the connection logic is in `super::server`.

use super::wire::{map, message, Batch};
use rmpv::Value;
use tograsp_core::colormap::{heat_color, Rgb};
use tograsp_core::generator::Generator;
use tograsp_core::grasp::json::GraspRecord;
use tograsp_core::grasp::{panda, transform_points, Task};
use tograsp_core::visual_score::VisualScore;

/// The control panel's element ids.
pub mod ids {
    /// The status line (Markdown).
    pub const STATUS: &str = "tograsp-status";
    /// The task dropdown.
    pub const TASK: &str = "tograsp-task";
    /// The generator dropdown (the IEN, or Baseline1's VAE when its weights are loaded).
    pub const GENERATOR: &str = "tograsp-generator";
    /// The number of test-time camera rolls.
    pub const ROLLS: &str = "tograsp-rolls";
    /// The most rounds of candidates a detection draws while too few grasps pass.
    pub const DRAWS: &str = "tograsp-draws";
    /// The fine ranking's evaluator weight α₁ (the heatmap's is 1 − α₁).
    pub const ALPHA: &str = "tograsp-alpha";
    /// What the fine ranking's `S_V` measures (see `tograsp_core::pipeline::VisualScore`).
    pub const VISUAL_SCORE: &str = "tograsp-visual-score";
    /// "Isolate the object": the camera sees a scene (see `tograsp_core::preprocess::isolate`).
    pub const ISOLATE: &str = "tograsp-isolate";
    /// The approach cone's half-angle in degrees (see `tograsp_core::grasp::approach`; 180: any
    /// direction).
    pub const APPROACH: &str = "tograsp-approach";
    /// "Detect on the newest cloud".
    pub const DETECT: &str = "tograsp-detect";
    /// The grasp dropdown.
    pub const GRASP: &str = "tograsp-grasp";
    /// "Send to robot".
    pub const SEND: &str = "tograsp-send";
}

/// Scene node names.
pub mod nodes {
    /// The camera cloud.
    pub const CAMERA: &str = "/camera";
    /// The sampled points, heat-coloured.
    pub const HEATMAP: &str = "/heatmap";
    /// All ranked grasps.
    pub const GRASPS: &str = "/grasps";
    /// The selected grasp.
    pub const SELECTED: &str = "/selected";
}

/// Grey for clouds without colour.
const CLOUD_GREY: Rgb = [150, 150, 150];
/// The selected grasp.
const SELECTED_GREEN: Rgb = [40, 200, 60];

/// The control panel's state, as one viewer sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The task detected for.
    pub task: Task,
    /// The network that proposes the next detections' candidates.
    pub generator: Generator,
    /// The generators the loaded weights offer.
    pub generators: Vec<Generator>,
    /// Test-time camera roll copies the next detection uses.
    pub rolls: usize,
    /// The most rounds of candidates the next detection draws.
    pub draws: usize,
    /// The fine ranking's evaluator weight α₁ for the next detection (the heatmap's: 1 − α₁).
    pub alpha: f32,
    /// What the next detection's fine ranking takes for `S_V`.
    pub visual: VisualScore,
    /// Whether the next detection isolates the object in the camera's scene first.
    pub isolate: bool,
    /// The next detection's approach cone: its half-angle in degrees (180: any direction).
    pub approach_deg: f32,
    /// The cone's axis in the camera's frame, as the panel's hint gives it.
    pub approach_axis: [f32; 3],
    /// One label per ranked grasp, best first.
    pub grasps: Vec<String>,
    /// The selected grasp's index in `grasps`.
    pub choice: usize,
    /// Whether this viewer may send (it presented the run's token and the bridge has an output).
    pub can_send: bool,
    /// Why sending is unavailable, when it is.
    pub send_hint: Option<String>,
    /// The status line, Markdown.
    pub status: String,
}

/// The dropdown label of a ranked grasp.
pub fn grasp_label(rank: usize, g: &GraspRecord) -> String {
    format!(
        "#{} · score {:.2} · {:.0} mm",
        rank + 1,
        g.score,
        g.width * 1000.0
    )
}

fn base_props(
    order: f64,
    label: &str,
    hint: Option<&str>,
    disabled: bool,
) -> Vec<(&'static str, Value)> {
    vec![
        ("order", Value::F64(order)),
        ("label", Value::from(label)),
        ("hint", hint.map_or(Value::Nil, Value::from)),
        ("visible", Value::Boolean(true)),
        ("disabled", Value::Boolean(disabled)),
    ]
}

fn strings(items: &[String]) -> Value {
    Value::Array(items.iter().map(|s| Value::from(s.as_str())).collect())
}

fn task_names() -> Vec<String> {
    Task::ALL.iter().map(|t| t.name().to_string()).collect()
}

fn generator_names(p: &Panel) -> Vec<String> {
    p.generators.iter().map(|g| g.name().to_string()).collect()
}

fn visual_score_names() -> Vec<String> {
    VisualScore::ALL
        .iter()
        .map(|v| v.name().to_string())
        .collect()
}

fn grasp_options(p: &Panel) -> Vec<String> {
    if p.grasps.is_empty() {
        vec!["(no grasps yet)".into()]
    } else {
        p.grasps.clone()
    }
}

fn grasp_value(p: &Panel) -> String {
    grasp_options(p).get(p.choice).cloned().unwrap_or_default()
}

fn send_disabled(p: &Panel) -> bool {
    !p.can_send || p.grasps.is_empty()
}

fn dropdown(
    uuid: &str,
    order: f64,
    label: &str,
    value: String,
    options: Vec<String>,
    disabled: bool,
) -> Value {
    let mut props = base_props(order, label, None, disabled);
    props.push(("options", strings(&options)));
    message(
        "GuiDropdownMessage",
        vec![
            ("uuid", uuid.into()),
            ("value", value.into()),
            ("container_uuid", "root".into()),
            ("props", map(props)),
        ],
    )
}

fn button(
    uuid: &str,
    order: f64,
    label: &str,
    hint: Option<&str>,
    disabled: bool,
    color: &str,
) -> Value {
    let mut props = base_props(order, label, hint, disabled);
    props.extend([
        ("color", Value::from(color)),
        ("_icon_html", Value::Nil),
        ("_hold_callback_freqs", Value::Array(vec![])),
    ]);
    message(
        "GuiButtonMessage",
        vec![
            ("uuid", uuid.into()),
            ("value", false.into()),
            ("container_uuid", "root".into()),
            ("props", map(props)),
        ],
    )
}

fn checkbox(uuid: &str, order: f64, label: &str, hint: &str, value: bool) -> Value {
    message(
        "GuiCheckboxMessage",
        vec![
            ("uuid", uuid.into()),
            ("value", value.into()),
            ("container_uuid", "root".into()),
            ("props", map(base_props(order, label, Some(hint), false))),
        ],
    )
}

fn number(uuid: &str, order: f64, label: &str, hint: &str, value: usize, max: usize) -> Value {
    number_input(
        uuid,
        order,
        label,
        hint,
        value as f64,
        [0.0, 1.0, 1.0, max as f64],
    )
}

/// A number input for a fraction in [0, 1], in steps of 0.05.
fn fraction(uuid: &str, order: f64, label: &str, hint: &str, value: f32) -> Value {
    number_input(
        uuid,
        order,
        label,
        hint,
        f64::from(value),
        [2.0, 0.05, 0.0, 1.0],
    )
}

/// A number input with `[precision, step, min, max]`.
fn number_input(
    uuid: &str,
    order: f64,
    label: &str,
    hint: &str,
    value: f64,
    [precision, step, min, max]: [f64; 4],
) -> Value {
    let mut props = base_props(order, label, Some(hint), false);
    props.extend([
        ("precision", Value::from(precision as i64)),
        ("step", Value::F64(step)),
        ("min", Value::F64(min)),
        ("max", Value::F64(max)),
    ]);
    message(
        "GuiNumberMessage",
        vec![
            ("uuid", uuid.into()),
            ("value", Value::F64(value)),
            ("container_uuid", "root".into()),
            ("props", map(props)),
        ],
    )
}

/// The control panel, created (sent on every connect: the client starts empty).
pub fn panel(p: &Panel) -> Batch {
    let mut b = Batch::new();
    b.push(hide_world_axes());
    b.push(message(
        "GuiMarkdownMessage",
        vec![
            ("uuid", ids::STATUS.into()),
            ("container_uuid", "root".into()),
            (
                "props",
                map(vec![
                    ("order", Value::F64(0.0)),
                    ("_markdown", p.status.as_str().into()),
                    ("visible", true.into()),
                ]),
            ),
        ],
    ));
    b.push(dropdown(
        ids::TASK,
        1.0,
        "Task",
        p.task.name().into(),
        task_names(),
        false,
    ));
    b.push(dropdown(
        ids::GENERATOR,
        1.2,
        "Generator",
        p.generator.name().into(),
        generator_names(p),
        p.generators.len() < 2,
    ));
    b.push(number(
        ids::ROLLS,
        1.5,
        "Camera rolls",
        "copies of the cloud turned about the camera axis, proposed on together (1: as it is)",
        p.rolls,
        tograsp_core::preprocess::roll::MAX_ROLLS,
    ));
    b.push(number(
        ids::DRAWS,
        1.6,
        "Draws",
        "while fewer grasps than asked for pass, propose as many candidates again, up to this many rounds (1: one)",
        p.draws,
        tograsp_core::generator::MAX_DRAWS,
    ));
    b.push(fraction(
        ids::ALPHA,
        1.7,
        "S_C weight α₁",
        "the re-ranking's S_F = α₁·S_C + (1 − α₁)·S_V: the evaluator's weight against the heatmap's (the paper: 0.5; 1: the heatmap no longer counts)",
        p.alpha,
    ));
    b.push(dropdown(
        ids::VISUAL_SCORE,
        1.75,
        "S_V",
        p.visual.name().into(),
        visual_score_names(),
        false,
    ));
    b.push(checkbox(
        ids::ISOLATE,
        1.8,
        "Isolate the object",
        "the camera sees a scene (a table top, a wall): take the supporting plane away and detect on the largest cluster left; the grasps also clear the rest",
        p.isolate,
    ));
    let [x, y, z] = p.approach_axis;
    b.push(number_input(
        ids::APPROACH,
        1.9,
        "Approach within (°)",
        &format!(
            "keep only grasps whose approach axis lies within this many degrees of ({x:.2}, {y:.2}, {z:.2}) in the camera's frame, the directions the arm reaches (180: any direction)"
        ),
        f64::from(p.approach_deg),
        [0.0, 1.0, 1.0, 180.0],
    ));
    b.push(button(
        ids::DETECT,
        2.0,
        "Detect on the newest cloud",
        None,
        false,
        "blue",
    ));
    b.push(dropdown(
        ids::GRASP,
        3.0,
        "Grasp",
        grasp_value(p),
        grasp_options(p),
        p.grasps.is_empty(),
    ));
    b.push(button(
        ids::SEND,
        4.0,
        "Send to robot",
        p.send_hint.as_deref(),
        send_disabled(p),
        "green",
    ));
    b
}

fn update(uuid: &str, updates: Vec<(&str, Value)>) -> Value {
    message(
        "GuiUpdateMessage",
        vec![("uuid", uuid.into()), ("updates", map(updates))],
    )
}

/// The control panel's changing parts, as updates to a panel already created.
pub fn panel_update(p: &Panel) -> Batch {
    let mut b = Batch::new();
    b.push(update(
        ids::STATUS,
        vec![("_markdown", p.status.as_str().into())],
    ));
    b.push(update(ids::TASK, vec![("value", p.task.name().into())]));
    b.push(update(
        ids::GENERATOR,
        vec![("value", p.generator.name().into())],
    ));
    b.push(update(
        ids::ROLLS,
        vec![("value", Value::F64(p.rolls as f64))],
    ));
    b.push(update(
        ids::DRAWS,
        vec![("value", Value::F64(p.draws as f64))],
    ));
    b.push(update(
        ids::ALPHA,
        vec![("value", Value::F64(f64::from(p.alpha)))],
    ));
    b.push(update(
        ids::VISUAL_SCORE,
        vec![("value", p.visual.name().into())],
    ));
    b.push(update(ids::ISOLATE, vec![("value", p.isolate.into())]));
    b.push(update(
        ids::APPROACH,
        vec![("value", Value::F64(f64::from(p.approach_deg)))],
    ));
    b.push(update(
        ids::GRASP,
        vec![
            ("options", strings(&grasp_options(p))),
            ("value", grasp_value(p).into()),
            ("disabled", p.grasps.is_empty().into()),
        ],
    ));
    b.push(update(
        ids::SEND,
        vec![
            ("disabled", send_disabled(p).into()),
            (
                "hint",
                p.send_hint.as_deref().map_or(Value::Nil, Value::from),
            ),
        ],
    ));
    b
}

/// Hide the client's built-in world axes, as viser's own server does: they sit at the cloud
/// frame's origin, the sensor, right where [`framing`] puts the eye.
pub fn hide_world_axes() -> Value {
    message(
        "SetSceneNodeVisibilityMessage",
        vec![
            ("name", "/WorldAxes".into()),
            ("visible", false.into()),
            ("owner", "".into()),
        ],
    )
}

/// The end of a connect's replay (viser's `ReplayDoneMessage`).
pub fn replay_done() -> Value {
    message("ReplayDoneMessage", vec![])
}

/// A scene node of the broadcast scope (`owner: ""`, not virtual) with its `props`.
fn scene_node(kind: &str, name: &str, props: Vec<(&str, Value)>) -> Value {
    message(
        kind,
        vec![
            ("name", name.into()),
            ("owner", "".into()),
            ("virtual", false.into()),
            ("props", map(props)),
        ],
    )
}

/// A point cloud node; `colors` is one colour per point or a single colour for all.
pub fn point_cloud(name: &str, points: &[[f32; 3]], colors: &[Rgb], point_size: f32) -> Batch {
    let mut b = Batch::new();
    let pts = b.f32s(points.iter().flatten().copied());
    let col = b.u8s(colors.iter().flatten().copied());
    b.push(scene_node(
        "PointCloudMessage",
        name,
        vec![
            ("points", pts),
            ("colors", col),
            ("point_size", Value::F64(f64::from(point_size))),
            ("point_shape", "rounded".into()),
            ("precision", "float32".into()),
            ("scale", Value::F64(1.0)),
            ("point_shading", "flat".into()),
        ],
    ));
    b
}

/// The camera cloud, in its own colours or grey.
pub fn camera_cloud(points: &[[f32; 3]], colors: Option<&[Rgb]>) -> Batch {
    match colors {
        Some(c) if c.len() == points.len() => point_cloud(nodes::CAMERA, points, c, 0.002),
        _ => point_cloud(nodes::CAMERA, points, &[CLOUD_GREY], 0.002),
    }
}

/// The networks' points coloured by the task's heatmap column (uniform grey without one).
pub fn heatmap(points: &[[f32; 3]], heat: Option<&[f32]>) -> Batch {
    let colors: Vec<Rgb> = match heat {
        Some(h) if h.len() == points.len() => h.iter().map(|&v| heat_color(v)).collect(),
        _ => vec![CLOUD_GREY],
    };
    point_cloud(nodes::HEATMAP, points, &colors, 0.005)
}

/// Gripper wireframes (6-DOF GraspNet style), one colour per grasp.
pub fn grippers(name: &str, grasps: &[GraspRecord], colors: &[Rgb], thickness: f32) -> Batch {
    let mut segments: Vec<[f32; 3]> = Vec::new();
    let mut seg_colors: Vec<u8> = Vec::new();
    for (i, g) in grasps.iter().enumerate() {
        let Ok(grasp) = g.to_grasp() else { continue };
        let wire = panda::wireframe(grasp.width);
        let flat: [[f32; 3]; 8] = std::array::from_fn(|k| wire[k / 2][k % 2]);
        segments.extend(transform_points(&grasp.pose, &flat));
        let c = colors
            .get(i)
            .or(colors.last())
            .copied()
            .unwrap_or(SELECTED_GREEN);
        seg_colors.extend(std::iter::repeat_n(c, 8).flatten());
    }
    let mut b = Batch::new();
    let pts = b.f32s(segments.iter().flatten().copied());
    let col = b.u8s(seg_colors);
    b.push(scene_node(
        "LineSegmentsMessage",
        name,
        vec![
            ("points", pts),
            ("thickness", Value::F64(f64::from(thickness))),
            ("colors", col),
            ("scale", Value::F64(1.0)),
            ("thickness_units", "screen".into()),
        ],
    ));
    b
}

/// The ranked grasps, shaded from orange (best) to pale (last).
pub fn ranked_grasps(grasps: &[GraspRecord]) -> Batch {
    let n = grasps.len().max(1) as f32;
    let colors: Vec<Rgb> = (0..grasps.len())
        .map(|i| {
            let t = i as f32 / n;
            [240, (120.0 + 100.0 * t) as u8, (40.0 + 170.0 * t) as u8]
        })
        .collect();
    grippers(nodes::GRASPS, grasps, &colors, 2.0)
}

/// Where the viewer's camera looks: at the cloud's centre, from the side of the sensor (the
/// cloud frame's origin), far enough back to see it whole; up is −y in a ROS optical frame
/// (`…optical_frame`, z forward, y down), +z otherwise.
pub fn framing(points: &[[f32; 3]], frame_id: &str) -> Batch {
    let mut b = Batch::new();
    let n = points.len().max(1) as f32;
    let c: [f32; 3] = std::array::from_fn(|k| points.iter().map(|p| p[k]).sum::<f32>() / n);
    let radius = points
        .iter()
        .map(|p| (0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f32>().sqrt())
        .fold(0.0f32, f32::max);
    let norm = c.iter().map(|v| v * v).sum::<f32>().sqrt();
    let dir = if norm > 1e-3 {
        c.map(|v| v / norm)
    } else {
        [1.0, 0.0, 0.0]
    };
    let dist = (3.0 * radius).max(0.3);
    let pos: [f32; 3] = std::array::from_fn(|k| c[k] - dir[k] * dist);
    let up = if frame_id.ends_with("optical_frame") {
        [0.0, -1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let vec3 = |v: [f32; 3]| Value::Array(v.iter().map(|&x| Value::F64(f64::from(x))).collect());
    b.push(message(
        "SetCameraUpDirectionMessage",
        vec![("position", vec3(up)), ("initial", false.into())],
    ));
    b.push(message(
        "SetCameraPositionMessage",
        vec![("position", vec3(pos)), ("initial", false.into())],
    ));
    b.push(message(
        "SetCameraLookAtMessage",
        vec![("look_at", vec3(c)), ("initial", false.into())],
    ));
    b
}

/// The selected grasp, thick and green, or its node removed when there is none.
pub fn selected(grasp: Option<&GraspRecord>) -> Batch {
    match grasp {
        Some(g) => grippers(
            nodes::SELECTED,
            std::slice::from_ref(g),
            &[SELECTED_GREEN],
            6.0,
        ),
        None => {
            let mut b = Batch::new();
            b.push(message(
                "RemoveSceneNodeMessage",
                vec![("name", nodes::SELECTED.into()), ("owner", "".into())],
            ));
            b
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::wire::testing::{decode_frame, get, kind};
    use super::*;
    use tograsp_core::grasp::json::GraspSet;
    use tograsp_core::grasp::Grasp;

    fn record() -> GraspRecord {
        let g = Grasp {
            pose: nalgebra::Isometry3::translation(0.1, 0.0, 0.0),
            width: 0.06,
            score: 0.8,
            task: Task::Pour,
        };
        GraspSet::from_grasps(&[g], None, None).grasps.remove(0)
    }

    #[test]
    fn grippers_are_four_segments_per_grasp_in_the_grasp_frame() {
        let b = grippers("/g", &[record(), record()], &[[1, 2, 3]], 2.0);
        let (top, bufs) = decode_frame(&b.encode(0.0));
        let msg = &get(&top, "messages").as_array().unwrap()[0];
        assert_eq!(get(msg, "type").as_str(), Some("LineSegmentsMessage"));
        assert_eq!(
            get(get(msg, "props"), "thickness_units").as_str(),
            Some("screen")
        );
        // 2 grasps × 4 segments × 2 ends × xyz as f32, and a colour per end.
        assert_eq!(bufs[0].len(), 2 * 8 * 3 * 4);
        assert_eq!(bufs[1].len(), 2 * 8 * 3);
        assert_eq!(&bufs[1][..3], &[1, 2, 3]);
        let f: Vec<f32> = bufs[0]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        // The stem starts at the gripper origin, moved by the pose; the palm bar spans the width.
        assert_eq!(&f[..3], &[0.1, 0.0, 0.0]);
        assert!((f[9] - f[6] - 0.06).abs() < 1e-6, "{f:?}");
    }

    #[test]
    fn the_view_looks_at_the_cloud_from_the_sensor_side() {
        let pts = [
            [0.0, 0.0, 0.9],
            [0.0, 0.0, 1.1],
            [0.1, 0.0, 1.0],
            [-0.1, 0.0, 1.0],
        ];
        let (top, _) = decode_frame(&framing(&pts, "camera_depth_optical_frame").encode(0.0));
        let msgs = get(&top, "messages").as_array().unwrap();
        let xyz = |m: &Value, f: &str| -> Vec<f64> {
            get(m, f)
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        assert_eq!(xyz(&msgs[0], "position"), vec![0.0, -1.0, 0.0]);
        let pos = xyz(&msgs[1], "position");
        assert!(pos[2] < 1.0 - 0.29 && pos[2] > 0.0, "{pos:?}");
        assert!((xyz(&msgs[2], "look_at")[2] - 1.0).abs() < 1e-6);
        let (top, _) = decode_frame(&framing(&pts, "base_link").encode(0.0));
        let up = &get(&top, "messages").as_array().unwrap()[0];
        assert_eq!(xyz(up, "position"), vec![0.0, 0.0, 1.0]);
    }

    /// A viewer's panel before any detection: both generators loaded, the bridge's defaults, no
    /// grasps, sending not allowed.
    fn fresh_panel() -> Panel {
        Panel {
            task: Task::Grasp,
            generator: Generator::Ien,
            generators: vec![Generator::Ien, Generator::Vae],
            rolls: 2,
            draws: 8,
            alpha: 0.5,
            visual: VisualScore::Nearest,
            isolate: false,
            approach_deg: 180.0,
            approach_axis: [0.0, 0.0, 1.0],
            grasps: vec![],
            choice: 0,
            can_send: false,
            send_hint: None,
            status: String::new(),
        }
    }

    #[test]
    fn the_panel_disables_sending_without_token_or_grasps() {
        let mut p = Panel {
            can_send: true,
            status: "waiting".into(),
            ..fresh_panel()
        };
        assert!(send_disabled(&p));
        assert_eq!(grasp_value(&p), "(no grasps yet)");
        p.grasps = vec![grasp_label(0, &record())];
        assert!(!send_disabled(&p));
        assert_eq!(p.grasps[0], "#1 · score 0.80 · 60 mm");
        p.can_send = false;
        assert!(send_disabled(&p));
        assert_eq!(panel(&p).len(), 13);
        assert_eq!(panel_update(&p).len(), 11);
    }

    #[test]
    fn the_isolation_is_a_checkbox_that_shows_the_shared_setting() {
        let checkbox_of = |batch: Batch, kind_of: &str| {
            let (top, _) = decode_frame(&batch.encode(0.0));
            get(&top, "messages")
                .as_array()
                .unwrap()
                .iter()
                .find(|m| kind(m) == kind_of && get(m, "uuid").as_str() == Some(ids::ISOLATE))
                .cloned()
                .expect("the isolation's checkbox")
        };
        let p = fresh_panel();
        let created = checkbox_of(panel(&p), "GuiCheckboxMessage");
        assert_eq!(get(&created, "value").as_bool(), Some(false));
        assert_eq!(
            get(get(&created, "props"), "label").as_str(),
            Some("Isolate the object")
        );
        let on = Panel {
            isolate: true,
            ..fresh_panel()
        };
        let update = checkbox_of(panel_update(&on), "GuiUpdateMessage");
        assert_eq!(get(get(&update, "updates"), "value").as_bool(), Some(true));
    }

    #[test]
    fn the_rolls_draws_and_approach_inputs_are_whole_numbers_within_the_detectors_range() {
        let p = Panel {
            task: Task::Pour,
            generator: Generator::Vae,
            generators: vec![Generator::Ien],
            rolls: 4,
            draws: 3,
            alpha: 0.7,
            approach_deg: 45.0,
            ..fresh_panel()
        };
        let (top, _) = decode_frame(&panel(&p).encode(0.0));
        let msgs = get(&top, "messages").as_array().unwrap();
        let (top, _) = decode_frame(&panel_update(&p).encode(0.0));
        let updates = get(&top, "messages").as_array().unwrap();
        // The evaluator's weight: a fraction, in steps of 0.05.
        let alpha = msgs
            .iter()
            .find(|m| kind(m) == "GuiNumberMessage" && get(m, "uuid").as_str() == Some(ids::ALPHA))
            .expect("the weight's input");
        assert_eq!(get(alpha, "value").as_f64(), Some(f64::from(0.7f32)));
        let props = get(alpha, "props");
        assert_eq!(get(props, "precision").as_i64(), Some(2));
        assert_eq!(
            (get(props, "min").as_f64(), get(props, "max").as_f64()),
            (Some(0.0), Some(1.0))
        );
        assert!(updates.iter().any(|m| kind(m) == "GuiUpdateMessage"
            && get(m, "uuid").as_str() == Some(ids::ALPHA)
            && get(get(m, "updates"), "value").as_f64() == Some(f64::from(0.7f32))));
        for (id, value, max) in [
            (ids::ROLLS, 4.0, tograsp_core::preprocess::roll::MAX_ROLLS),
            (ids::DRAWS, 3.0, tograsp_core::generator::MAX_DRAWS),
            (ids::APPROACH, 45.0, 180),
        ] {
            let input = msgs
                .iter()
                .find(|m| kind(m) == "GuiNumberMessage" && get(m, "uuid").as_str() == Some(id))
                .expect("a number input");
            assert_eq!(get(input, "value").as_f64(), Some(value), "{id}");
            let props = get(input, "props");
            assert_eq!(get(props, "precision").as_i64(), Some(0), "{id}");
            assert_eq!(get(props, "min").as_f64(), Some(1.0), "{id}");
            assert_eq!(get(props, "max").as_f64(), Some(max as f64), "{id}");
            let update = updates
                .iter()
                .find(|m| kind(m) == "GuiUpdateMessage" && get(m, "uuid").as_str() == Some(id))
                .expect("an update");
            assert_eq!(
                get(get(update, "updates"), "value").as_f64(),
                Some(value),
                "{id}"
            );
        }
    }

    #[test]
    fn the_generator_dropdown_offers_the_loaded_generators_and_shows_the_choice() {
        let mut p = Panel {
            task: Task::Pour,
            generator: Generator::Vae,
            ..fresh_panel()
        };
        let d = dropdown_of(&p, ids::GENERATOR);
        assert_eq!(get(&d, "value").as_str(), Some("vae"));
        assert_eq!(options_of(&d), vec!["ien", "vae"]);
        assert_eq!(get(get(&d, "props"), "disabled").as_bool(), Some(false));
        // Weights without the VAE: nothing to choose.
        p.generator = Generator::Ien;
        p.generators = vec![Generator::Ien];
        assert_eq!(
            get(get(&dropdown_of(&p, ids::GENERATOR), "props"), "disabled").as_bool(),
            Some(true)
        );
    }

    /// The dropdown `uuid` of `p`'s panel.
    fn dropdown_of(p: &Panel, uuid: &str) -> Value {
        let (top, _) = decode_frame(&panel(p).encode(0.0));
        get(&top, "messages")
            .as_array()
            .unwrap()
            .iter()
            .find(|m| kind(m) == "GuiDropdownMessage" && get(m, "uuid").as_str() == Some(uuid))
            .cloned()
            .unwrap_or_else(|| panic!("no dropdown {uuid}"))
    }

    fn options_of(d: &Value) -> Vec<String> {
        get(get(d, "props"), "options")
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|o| o.as_str().map(String::from))
            .collect()
    }

    #[test]
    fn the_visual_score_dropdown_offers_both_and_every_update_shows_the_choice() {
        let p = Panel {
            visual: VisualScore::Held,
            ..fresh_panel()
        };
        let d = dropdown_of(&p, ids::VISUAL_SCORE);
        assert_eq!(get(&d, "value").as_str(), Some("held"));
        assert_eq!(options_of(&d), vec!["nearest", "held"]);
        let (top, _) = decode_frame(&panel_update(&p).encode(0.0));
        let update = get(&top, "messages")
            .as_array()
            .unwrap()
            .iter()
            .find(|m| get(m, "uuid").as_str() == Some(ids::VISUAL_SCORE))
            .cloned()
            .expect("an update of the S_V dropdown");
        assert_eq!(get(get(&update, "updates"), "value").as_str(), Some("held"));
    }
}
