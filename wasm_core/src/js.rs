//! The browser's API (wasm32 only), a thin wasm-bindgen layer over [`crate::api`] and
//! [`crate::io`]: the app's Web Worker calls these, so the page never blocks on them.
//!
//! ```js
//! const det = new Detector(ienBytes, evaluatorBytes, affordanceBytes, cvaeBytes /* each of the last two may be undefined */);
//! // or, where navigator.gpu gives an adapter: await webgpuDetector(ienBytes, …)
//! const cloud = parseCloud(fileBytes, "scan.pcd");          // flat xyz, dropped/decimated counts
//! const out = await det.detect(cloud.points, JSON.stringify({ task: "grasp", candidates: 256 }));
//! det.generators;                                           // ["ien", "vae"] with the VAE loaded
//! JSON.parse(out.response); out.heat; out.sampled;          // Float32Arrays
//! ```
//!
//! Detections are promises: on WebGPU every read of a network's output is an asynchronous copy
//! back from the GPU (a browser allows no other), and on flex the promise resolves at once.

use crate::api::{decimate, DetectRequest, Detector as Inner, MAX_INPUT_POINTS};
use crate::io::units::{Units, UnitsCheck};
use crate::io::{parse_cloud as parse, ParseLimits};
use crate::pipeline::Weights;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

fn js_err(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// The loaded networks.
#[wasm_bindgen]
pub struct Detector {
    inner: Rc<Inner>,
}

/// One detection's result.
#[wasm_bindgen]
pub struct Detection {
    response: String,
    sampled: Vec<f32>,
    heat: Vec<f32>,
}

#[wasm_bindgen]
impl Detection {
    /// The JSON response (grasps, score parts, ranking, timings, counts, backend).
    #[wasm_bindgen(getter)]
    pub fn response(&self) -> String {
        self.response.clone()
    }
    /// The networks' points, flat xyz.
    #[wasm_bindgen(getter)]
    pub fn sampled(&self) -> Vec<f32> {
        self.sampled.clone()
    }
    /// Row-major points × 7 heatmap (empty without an affordance network).
    #[wasm_bindgen(getter)]
    pub fn heat(&self) -> Vec<f32> {
        self.heat.clone()
    }
}

#[wasm_bindgen]
impl Detector {
    /// Load burnpack weights (the affordance network and Baseline1's VAE may be absent).
    #[wasm_bindgen(constructor)]
    pub fn new(
        ien: Vec<u8>,
        evaluator: Vec<u8>,
        affordance: Option<Vec<u8>>,
        cvae: Option<Vec<u8>>,
    ) -> Result<Detector, JsError> {
        let weights = Weights {
            ien,
            evaluator,
            affordance,
            cvae,
        };
        Ok(Self {
            inner: Rc::new(Inner::from_weights(weights).map_err(js_err)?),
        })
    }

    /// The generators a request may name ("ien", and "vae" when its weights are loaded).
    #[wasm_bindgen(getter)]
    pub fn generators(&self) -> Vec<String> {
        self.inner
            .generators()
            .iter()
            .map(|g| g.name().to_string())
            .collect()
    }

    /// The backend the networks run on ("flex (CPU)" or "WebGPU").
    #[wasm_bindgen(getter)]
    pub fn backend(&self) -> String {
        self.inner.backend().to_string()
    }

    /// Whether the affordance network is loaded (fine ranking available).
    #[wasm_bindgen(js_name = hasAffordance)]
    pub fn has_affordance(&self) -> bool {
        self.inner.has_affordance()
    }

    /// Detect on flat xyz points with a JSON request: a promise of a [`Detection`].
    pub fn detect(&self, points: Vec<f32>, request: String) -> js_sys::Promise {
        let inner = Rc::clone(&self.inner);
        wasm_bindgen_futures::future_to_promise(async move {
            let req = DetectRequest::from_json(&request).map_err(js_err)?;
            let r = inner.detect_async(&points, &req).await.map_err(js_err)?;
            Ok(Detection {
                response: serde_json::to_string(&r.response).map_err(js_err)?,
                sampled: r.sampled,
                heat: r.heat,
            }
            .into())
        })
    }
}

/// Load the networks on WebGPU (burn's wgpu backend on the browser's adapter): rejects when no
/// adapter or device can be had, so the caller falls back to [`Detector::new`] (flex). Only in
/// builds with the `webgpu` feature.
#[cfg(feature = "webgpu")]
#[wasm_bindgen(js_name = webgpuDetector)]
pub async fn webgpu_detector(
    ien: Vec<u8>,
    evaluator: Vec<u8>,
    affordance: Option<Vec<u8>>,
    cvae: Option<Vec<u8>>,
) -> Result<Detector, JsError> {
    let device = burn::tensor::Device::wgpu_options()
        .init_async()
        .await
        .map_err(js_err)?;
    let weights = Weights {
        ien,
        evaluator,
        affordance,
        cvae,
    };
    let inner = Inner::from_weights_on(weights, device, "WebGPU").map_err(js_err)?;
    Ok(Detector {
        inner: Rc::new(inner),
    })
}

/// A parsed cloud file.
#[wasm_bindgen]
pub struct Cloud {
    points: Vec<f32>,
    format: String,
    dropped: usize,
    total: usize,
    decimated: bool,
    units: Units,
    check: UnitsCheck,
}

#[wasm_bindgen]
impl Cloud {
    /// Flat xyz of the finite points (decimated to 500k points when larger).
    #[wasm_bindgen(getter)]
    pub fn points(&self) -> Vec<f32> {
        self.points.clone()
    }
    /// The format read (ply, pcd, xyz, npy).
    #[wasm_bindgen(getter)]
    pub fn format(&self) -> String {
        self.format.clone()
    }
    /// Points dropped for a NaN or infinite coordinate.
    #[wasm_bindgen(getter)]
    pub fn dropped(&self) -> usize {
        self.dropped
    }
    /// Finite points in the file.
    #[wasm_bindgen(getter)]
    pub fn total(&self) -> usize {
        self.total
    }
    /// Whether `points` was decimated.
    #[wasm_bindgen(getter)]
    pub fn decimated(&self) -> bool {
        self.decimated
    }
    /// The units the file was read in (`m`, `cm`, `mm`); `points` are in metres.
    #[wasm_bindgen(getter)]
    pub fn units(&self) -> String {
        self.units.symbol().to_string()
    }
    /// What the cloud's coordinates may be in, when read as metres it is too big for a depth
    /// camera's frame ([`crate::io::units::units_hint`]); none for a cloud of a plausible size.
    #[wasm_bindgen(getter, js_name = unitsHint)]
    pub fn units_hint(&self) -> Option<String> {
        self.check.too_big.as_ref().map(|h| h.to_string())
    }
    /// The units that would give the cloud an object's or a scene's size, when
    /// [`unitsHint`](Cloud::units_hint) is set (`mm` first); empty otherwise.
    #[wasm_bindgen(getter, js_name = unitsFitting)]
    pub fn units_fitting(&self) -> Vec<String> {
        let fitting = self.check.too_big.iter().flat_map(|h| &h.fitting);
        fitting.map(|u| u.symbol().to_string()).collect()
    }
    /// Read in other units than metres, the cloud is too small to be an object (it may be in
    /// metres already: [`crate::io::units::scaled_too_small`]); the warning's words, or none.
    #[wasm_bindgen(getter, js_name = tooSmall)]
    pub fn too_small(&self) -> Option<String> {
        self.check.too_small.clone()
    }
}

/// Parse a PLY, PCD, XYZ/TXT or NPY file from its bytes (`name` breaks format ties), its
/// coordinates in `units` (`m`, the default, `cm` or `mm`): the points come out in metres.
#[wasm_bindgen(js_name = parseCloud)]
pub fn parse_cloud(
    bytes: &[u8],
    name: Option<String>,
    units: Option<String>,
) -> Result<Cloud, JsError> {
    let units: Units = match units.as_deref() {
        None | Some("") => Units::Metres,
        Some(s) => s.parse().map_err(|e: String| JsError::new(&e))?,
    };
    let mut parsed = parse(bytes, name.as_deref(), &ParseLimits::default()).map_err(js_err)?;
    let total = parsed.cloud.len();
    let check = units.read(&mut parsed.cloud.points);
    let (pts, decimated) = decimate(parsed.cloud.points, MAX_INPUT_POINTS);
    Ok(Cloud {
        points: pts.iter().flatten().copied().collect(),
        format: format!("{:?}", parsed.format).to_lowercase(),
        dropped: parsed.dropped_non_finite,
        total,
        decimated,
        units,
        check,
    })
}

/// The gripper drawn as 4 line segments (flat `[x0 y0 z0 x1 y1 z1] × 4`, gripper frame, metres)
/// at finger opening `width`.
#[wasm_bindgen(js_name = gripperWireframe)]
pub fn gripper_wireframe(width: f32) -> Vec<f32> {
    crate::grasp::panda::wireframe(width)
        .iter()
        .flatten()
        .flatten()
        .copied()
        .collect()
}

/// The task names, in the heatmap's column order.
#[wasm_bindgen(js_name = taskNames)]
pub fn task_names() -> Vec<String> {
    crate::grasp::Task::ALL
        .iter()
        .map(|t| t.name().to_string())
        .collect()
}
