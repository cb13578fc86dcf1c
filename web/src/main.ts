// The operator's page: load a cloud (upload, drag-and-drop, a bundled demo, or the robot's camera
// through tograsp-bridge), pick a task, run the pipeline in the worker, see the heatmap and the
// ranked grasps, select one, export it or send it to the robot.

import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import type { BackendChoice, DetectResponse, FromWorker, GraspRecord, ToWorker } from "./protocol";
import { BridgeLink, bridgeUrl, type CameraCloud, type Delivery } from "./bridge";

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;
const status = (text: string, kind: "info" | "error" = "info") => {
  const s = $("status");
  s.textContent = text;
  s.className = kind;
};

// ---- worker plumbing: one promise per request ----
const worker = new Worker(new URL("./worker.js", import.meta.url), { type: "module" });
let nextId = 1;
const pending = new Map<number, { resolve: (m: FromWorker) => void; reject: (e: Error) => void }>();
let ready: ((m: FromWorker & { type: "ready" }) => void) | null = null;
let readyFail: ((e: Error) => void) | null = null;
worker.onmessage = (ev: MessageEvent<FromWorker>) => {
  const m = ev.data;
  if (m.type === "ready") return ready?.(m);
  const p = pending.get(m.id);
  if (m.id === -1 && m.type === "error") return readyFail?.(new Error(m.message));
  if (!p) return;
  pending.delete(m.id);
  if (m.type === "error") p.reject(new Error(m.message));
  else p.resolve(m);
};
worker.onerror = (e) => status(`worker failed: ${e.message}`, "error");
type Request = Extract<ToWorker, { id: number }> extends infer T ? (T extends { id: number } ? Omit<T, "id"> : never) : never;
function call<T extends FromWorker>(msg: Request, transfer: Transferable[] = []): Promise<T> {
  const id = nextId++;
  return new Promise<T>((resolve, reject) => {
    pending.set(id, { resolve: resolve as (m: FromWorker) => void, reject });
    worker.postMessage({ ...msg, id }, transfer);
  });
}

// ---- scene ----
const canvas = $("view") as HTMLCanvasElement;
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f5f8);
const camera = new THREE.PerspectiveCamera(45, 1, 0.001, 100);
camera.up.set(0, -1, 0); // camera clouds: y down
const controls = new OrbitControls(camera, canvas);
const cloudGroup = new THREE.Group();
const graspGroup = new THREE.Group();
/** Where the operator shift-clicked to pick the object the isolation keeps. */
const pickMarker = new THREE.Mesh(new THREE.SphereGeometry(0.004, 12, 8), new THREE.MeshBasicMaterial({ color: 0xd0208f }));
pickMarker.visible = false;
scene.add(cloudGroup, graspGroup, pickMarker);
function resize() {
  const r = canvas.parentElement!.getBoundingClientRect();
  renderer.setSize(r.width, r.height, false);
  camera.aspect = r.width / Math.max(1, r.height);
  camera.updateProjectionMatrix();
}
new ResizeObserver(resize).observe(canvas.parentElement!);
renderer.setAnimationLoop(() => {
  controls.update();
  renderer.render(scene, camera);
});

// ---- state ----
let wireframe: number[] = [];
let tasks: string[] = [];
/** Where a file's bytes come from (an upload, a demo's URL): read again when the units change. */
type Source = () => Promise<ArrayBuffer | null>;
/** The cloud in view, in metres; camera clouds carry the frame and stamp their grasps go back in,
 * files their source. */
let cloud: { points: Float32Array; name: string; frame?: { frame_id: string; stamp_ns: number }; source?: Source } | null = null;
let result: { response: DetectResponse; sampled: Float32Array; heat: Float32Array; task: string; tag: string } | null = null;
let detections = 0;
let selected = -1;
/** The point the isolation keeps the cluster nearest to (shift-click); none: the largest. */
let picked: [number, number, number] | null = null;
let lastMs = 0;

function heatColor(v: number): [number, number, number] {
  // Blue → cyan → yellow → red, as the native pictures.
  const t = Math.min(1, Math.max(0, v));
  const stops: [number, number, number][] = [[0.23, 0.3, 0.75], [0.2, 0.75, 0.85], [0.95, 0.85, 0.2], [0.85, 0.15, 0.12]];
  const x = t * 3, i = Math.min(2, Math.floor(x)), f = x - i;
  return [0, 1, 2].map((k) => stops[i][k] * (1 - f) + stops[i + 1][k] * f) as [number, number, number];
}

function drawCloud() {
  cloudGroup.clear();
  if (!cloud) return;
  const geom = new THREE.BufferGeometry();
  geom.setAttribute("position", new THREE.BufferAttribute(cloud.points, 3));
  cloudGroup.add(new THREE.Points(geom, new THREE.PointsMaterial({ size: 0.002, color: 0xa0a4b0 })));
  if (result && result.heat.length > 0) {
    const col = tasks.indexOf(result.task);
    const n = result.heat.length / tasks.length;
    const pos = result.sampled.subarray(0, n * 3);
    const colors = new Float32Array(n * 3);
    for (let i = 0; i < n; i++) colors.set(heatColor(result.heat[i * tasks.length + col]), i * 3);
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    g.setAttribute("color", new THREE.BufferAttribute(colors, 3));
    cloudGroup.add(new THREE.Points(g, new THREE.PointsMaterial({ size: 0.0035, vertexColors: true })));
  }
}

function frameCloud() {
  if (!cloud) return;
  const box = new THREE.Box3().setFromBufferAttribute(new THREE.BufferAttribute(cloud.points, 3));
  const c = box.getCenter(new THREE.Vector3());
  const r = Math.max(0.05, box.getSize(new THREE.Vector3()).length() / 2);
  controls.target.copy(c);
  camera.position.set(c.x + r * 0.8, c.y - r * 0.8, c.z - r * 2.2);
  camera.near = r / 100;
  camera.far = r * 100;
  camera.updateProjectionMatrix();
}

function graspMatrix(g: GraspRecord) {
  const [x, y, z, w] = g.orientation_xyzw;
  return new THREE.Matrix4().compose(new THREE.Vector3(...g.position), new THREE.Quaternion(x, y, z, w), new THREE.Vector3(1, 1, 1));
}

function drawGrasps() {
  graspGroup.clear();
  if (!result) return;
  const gs = result.response.grasps.grasps;
  gs.forEach((g, i) => {
    const v = wireframe.map((c, k) => (k % 3 === 0 ? c * g.width : c));
    const geom = new THREE.BufferGeometry();
    geom.setAttribute("position", new THREE.Float32BufferAttribute(v, 3));
    geom.applyMatrix4(graspMatrix(g));
    // Colour by rank, as the native pictures: red is the best, blue the last shown.
    const [r, gg, b] = heatColor(1 - i / Math.max(1, gs.length - 1));
    const mat = new THREE.LineBasicMaterial({ color: i === selected ? 0x111111 : new THREE.Color(r, gg, b), linewidth: i === selected ? 3 : 1 });
    const line = new THREE.LineSegments(geom, mat);
    line.userData.index = i;
    graspGroup.add(line);
  });
}

function renderList() {
  const ol = $("grasps");
  ol.innerHTML = "";
  if (!result) return;
  result.response.grasps.grasps.forEach((g, i) => {
    const p = result!.response.parts[i];
    const li = document.createElement("li");
    li.className = i === selected ? "selected" : "";
    li.textContent = `score ${g.score.toFixed(3)}` +
      (p.visual !== null ? ` (S_C ${p.coarse.toFixed(2)}, S_V ${p.visual.toFixed(2)})` : "") +
      ` · width ${(g.width * 100).toFixed(1)} cm`;
    li.onclick = () => select(i);
    ol.appendChild(li);
  });
}

function select(i: number) {
  selected = i;
  drawGrasps();
  renderList();
  ($("export") as HTMLButtonElement).disabled = !result;
  updateSend();
}

// ---- actions ----
function showCloud(c: NonNullable<typeof cloud>) {
  cloud = c;
  result = null;
  selected = -1;
  picked = null;
  pickMarker.visible = false;
  drawCloud();
  drawGrasps();
  renderList();
  frameCloud();
  ($("run") as HTMLButtonElement).disabled = false;
  updateSend();
}

/** Read the cloud file `source` gives, its coordinates in the Units menu's units, and show it. */
async function loadCloud(source: Source, name: string) {
  status(`parsing ${name} …`);
  const t0 = performance.now();
  try {
    const bytes = await source();
    if (!bytes) throw new Error("the file could not be read");
    const units = ($("units") as HTMLSelectElement).value;
    const c = await call<Extract<FromWorker, { type: "cloud" }>>({ type: "parse", bytes, name, units }, [bytes]);
    if (c.points.length === 0) throw new Error("the file holds no points");
    showCloud({ points: c.points, name, source });
    const choose = (u: string[]) => (u.length ? ` If so, choose ${u.join(" or ")} under Units` : "");
    const extra = [
      c.dropped ? `${c.dropped} NaN/Inf points dropped` : "",
      c.decimated ? `decimated from ${c.total} to ${c.points.length / 3} points` : "",
      c.unitsHint ? `warning: ${c.unitsHint}${choose(c.unitsFitting)}` : "",
      c.tooSmall ? `warning: ${c.tooSmall}${choose(["m"])}` : "",
    ].filter(Boolean).join(", ");
    const read = c.units === "m" ? "" : `, read in ${c.units}`;
    status(`${name}: ${c.total} points (${c.format}${read}) in ${(performance.now() - t0).toFixed(0)} ms${extra ? "; " + extra : ""}`);
  } catch (e) {
    status(`${name}: ${(e as Error).message}`, "error");
  }
}

/** A file's cloud is read again in the units chosen; a camera's cloud is in metres already. */
($("units") as HTMLSelectElement).onchange = async () => {
  if (cloud?.source) await loadCloud(cloud.source, cloud.name);
  else if (cloud?.frame) status("camera clouds come in metres (ROS 2's units): Units applies to files");
};

/** What the generator menu calls each network the detector offers. */
const GENERATOR_NAMES: Record<string, string> = {
  ien: "IEN (the paper's)",
  vae: "VAE (Baseline1)",
};

/** Where the VAE's weights are served. */
const VAE_WEIGHTS = "../models/cvae-lite.bpk";
/** The generators the worker's networks have now. */
let generators: string[] = [];

/** Load the VAE into the worker the first time it is asked for. */
async function ensureGenerator(generator: string) {
  if (generators.includes(generator) || generator !== "vae") return;
  status("fetching the VAE's weights …");
  const cvae = await fetchBytes(VAE_WEIGHTS);
  if (!cvae) throw new Error(`${VAE_WEIGHTS} could not be fetched`);
  status("loading the VAE …");
  const r = await call<Extract<FromWorker, { type: "vae" }>>({ type: "vae", cvae }, [cvae]);
  generators = r.generators;
}

/** The fine ranking's weights from the page's α₁ (the evaluator's field, as typed): α₂ = 1 − α₁;
 * an empty field keeps the paper's 0.5 / 0.5. A value outside [0, 1] is refused and named in the
 * viser panel's words (`set_alpha` in bridge/src/viser/server.rs), instead of being quietly
 * moved to the nearest end. */
function alphas(typed: string): { alpha_coarse: number; alpha_visual: number } | string {
  if (typed.trim() === "") return { alpha_coarse: 0.5, alpha_visual: 0.5 };
  const c = Number(typed);
  if (!Number.isFinite(c) || c < 0 || c > 1) return `the S_C weight α₁ must be in [0, 1], not ${typed.trim()}`;
  return { alpha_coarse: c, alpha_visual: 1 - c };
}

async function run() {
  if (!cloud) return;
  const weights = alphas(($("alpha") as HTMLInputElement).value);
  if (typeof weights === "string") {
    status(weights, "error");
    return;
  }
  const task = ($("task") as HTMLSelectElement).value;
  const generator = ($("generator") as HTMLSelectElement).value || "ien";
  const request = JSON.stringify({
    task,
    generator,
    candidates: Number(($("candidates") as HTMLInputElement).value),
    top_k: Number(($("topk") as HTMLInputElement).value),
    rolls: Number(($("rolls") as HTMLInputElement).value),
    depth_search_mm: Number(($("depth") as HTMLInputElement).value),
    draws: Number(($("draws") as HTMLInputElement).value),
    fine: ($("fine") as HTMLInputElement).checked,
    ...weights,
    visual_score: ($("visual-score") as HTMLSelectElement).value,
    ...(($("isolate") as HTMLInputElement).checked
      ? { isolate: { planes: Number(($("planes") as HTMLInputElement).value), ...(picked ? { near: picked } : {}) } }
      : {}),
    keep_strays: ($("keep-strays") as HTMLInputElement).checked,
    ...(($("approach") as HTMLInputElement).checked
      ? {
          approach: {
            direction: ($("approach-dir") as HTMLSelectElement).value.split(",").map(Number),
            max_angle_deg: Number(($("approach-deg") as HTMLInputElement).value),
          },
        }
      : {}),
  });
  const btn = $("run") as HTMLButtonElement;
  btn.disabled = true;
  try {
    await ensureGenerator(generator);
    status(`detecting ${task} grasps in the worker …`);
    const d = await call<Extract<FromWorker, { type: "detection" }>>({ type: "detect", points: cloud.points.slice(), request });
    detections += 1;
    const tag = `${Date.now().toString(36)}-${detections}`;
    result = { response: d.response, sampled: d.sampled, heat: d.heat, task, tag };
    lastMs = d.ms;
    selected = d.response.grasps.grasps.length ? 0 : -1;
    drawCloud();
    select(selected);
    const t = d.response.timings;
    $("timings").textContent = `FPS ${t.fps_ms.toFixed(0)} · ${d.response.generator.toUpperCase()} ${t.ien_ms.toFixed(0)} · evaluator ${t.evaluator_ms.toFixed(0)} · affordance ${t.affordance_ms.toFixed(0)} · ranking ${t.ranking_ms.toFixed(0)} ms — ${d.ms.toFixed(0)} ms in all, ${d.response.backend}, ranking ${d.response.ranking}${d.response.visual_score ? ` (S_V ${d.response.visual_score})` : ""}`;
    const iso = d.response.isolation;
    if (iso) $("timings").textContent = `isolation ${iso.ms.toFixed(0)} · ` + $("timings").textContent;
    const strays = d.response.strays ? `${d.response.strays.text}; ` : "";
    const checked = (iso ? `isolated the object: ${iso.text}; ` : "") + strays + `of ${d.response.candidates.text}`;
    const by = d.response.generator === "ien" ? "" : `, proposed by the ${d.response.generator.toUpperCase()}`;
    const c = d.response.candidates;
    const scene = iso ? "" : `; if the cloud is a scene (a table top, a wall), tick “isolate the object”`;
    const cone = c.off_approach > 0 ? ", or widen the approach cone" : "";
    const none = (c.below_threshold > 0 && c.below_threshold === c.kept
      ? `no grasp for ${task} scored high enough (${checked}): try another view of the object${cone}`
      : `no grasp held the object for ${task} (${checked}): try more candidates or draws${cone}`) + scene;
    const absent = d.response.presence?.text ? `; warning: ${d.response.presence.text}` : "";
    status((d.response.grasps.grasps.length ? `${d.response.grasps.grasps.length} grasps for ${task} (${checked}${by})` : none) + absent);
  } catch (e) {
    status(`detection failed: ${(e as Error).message}`, "error");
  } finally {
    btn.disabled = false;
  }
}

function exportJson() {
  if (!result) return;
  const blob = new Blob([JSON.stringify(result.response.grasps, null, 2)], { type: "application/json" });
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = `grasps-${result.task}.json`;
  a.click();
  URL.revokeObjectURL(a.href);
}

/** Where a click falls, in the view's normalised device coordinates. */
function pointerNdc(ev: MouseEvent) {
  const r = canvas.getBoundingClientRect();
  return new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
}

/** The cloud point that projects nearest `px` (within 2% of the view), the nearer to the
 * camera where several are as near. */
function cloudPointAt(px: THREE.Vector2): [number, number, number] | null {
  if (!cloud) return null;
  const p = cloud.points;
  const v = new THREE.Vector3();
  let best: [number, number, number] | null = null;
  let bestD = 0.02, bestZ = Infinity;
  for (let i = 0; i + 2 < p.length; i += 3) {
    v.set(p[i], p[i + 1], p[i + 2]).project(camera);
    if (v.z < -1 || v.z > 1) continue;
    const d = Math.hypot(v.x - px.x, v.y - px.y);
    if (d < bestD - 1e-4 || (Math.abs(d - bestD) <= 1e-4 && v.z < bestZ)) {
      bestD = d; bestZ = v.z; best = [p[i], p[i + 1], p[i + 2]];
    }
  }
  return best;
}

/** Shift-click: pick the object the isolation keeps (and tick the isolation), or, off the cloud,
 * go back to the largest cluster. */
function pick(px: THREE.Vector2) {
  picked = cloudPointAt(px);
  pickMarker.visible = picked !== null;
  if (picked) {
    pickMarker.position.set(...picked);
    ($("isolate") as HTMLInputElement).checked = true;
    status(`picked the point (${picked.map((v) => v.toFixed(3)).join(", ")}) m: the isolation keeps the object nearest it; press Run`);
  } else {
    status("no cloud point under the pointer: the isolation keeps the largest object");
  }
}

// Click in 3D: the grasp whose middle (between the pads) projects nearest the pointer; with
// shift, pick the object to isolate.
canvas.addEventListener("click", (ev) => {
  if (ev.shiftKey) return pick(pointerNdc(ev));
  if (!result) return;
  const px = pointerNdc(ev);
  let best = -1, bestD = 0.05;
  result.response.grasps.grasps.forEach((g, i) => {
    const m = new THREE.Vector3(0, 0, 0.09).applyMatrix4(graspMatrix(g)).project(camera);
    const d = Math.hypot(m.x - px.x, m.y - px.y);
    if (d < bestD) { bestD = d; best = i; }
  });
  if (best >= 0) select(best);
});

// ---- wiring ----
async function fetchBytes(url: string): Promise<ArrayBuffer | null> {
  const r = await fetch(url);
  return r.ok ? r.arrayBuffer() : null;
}

async function start() {
  status("loading the networks …");
  // Baseline1's VAE (6 MB) is fetched only when a detection first asks for it; here, only
  // whether the server has it.
  const [ien, evaluator, affordance, vaeServed] = await Promise.all([
    fetchBytes("../models/ien-lite.bpk"),
    fetchBytes("../models/evaluator-lite.bpk"),
    fetchBytes("../models/affordance-lite.bpk"),
    fetch(VAE_WEIGHTS, { method: "HEAD" }).then((r) => r.ok).catch(() => false),
  ]);
  if (!ien || !evaluator) return status("the weights (static/models) could not be fetched", "error");
  const info = await new Promise<Extract<FromWorker, { type: "ready" }>>((resolve, reject) => {
    ready = resolve;
    readyFail = reject;
    const asked = new URLSearchParams(location.search).get("backend");
    const backend: BackendChoice = asked === "flex" || asked === "webgpu" ? asked : "auto";
    const msg: ToWorker = { type: "init", ien, evaluator, affordance, backend };
    worker.postMessage(msg, [ien, evaluator, ...(affordance ? [affordance] : [])]);
  }).catch((e: Error) => {
    status(`the networks failed to load: ${e.message}`, "error");
    return null;
  });
  if (!info) return;
  wireframe = info.wireframe;
  tasks = info.tasks;
  $("backend").textContent = `backend: ${info.backend}${info.hasAffordance ? "" : " · no affordance network: ranking by S_C"}`;
  const sel = $("task") as HTMLSelectElement;
  sel.innerHTML = tasks.map((t) => `<option>${t}</option>`).join("");
  generators = info.generators;
  const offered = [...info.generators, ...(vaeServed && !info.generators.includes("vae") ? ["vae"] : [])];
  ($("generator") as HTMLSelectElement).innerHTML = offered
    .map((g) => `<option value="${g}">${GENERATOR_NAMES[g] ?? g}</option>`)
    .join("");
  if (!cloud) status("ready: drop a cloud (PLY, PCD, XYZ, NPY) or pick a demo");
  const demos = await fetch("demo/index.json").then((r) => (r.ok ? r.json() : [])).catch(() => []) as { name: string; url: string; scene?: boolean }[];
  const ds = $("demo") as HTMLSelectElement;
  ds.innerHTML = `<option value="">— demo clouds —</option>` + demos.map((d) => `<option value="${d.url}">${d.name}</option>`).join("");
  ds.onchange = async () => {
    if (!ds.value) return;
    const url = ds.value;
    // A scene among the demos comes with the isolation ticked; one object, without. Every demo
    // is in metres.
    ($("isolate") as HTMLInputElement).checked = demos.find((d) => d.url === url)?.scene === true;
    ($("units") as HTMLSelectElement).value = "m";
    await loadCloud(() => fetchBytes(url), url.split("/").pop() ?? url);
  };
}

($("file") as HTMLInputElement).onchange = async (ev) => {
  const f = (ev.target as HTMLInputElement).files?.[0];
  if (f) await loadCloud(() => f.arrayBuffer(), f.name);
};
const drop = $("viewport");
drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("drag"); });
drop.addEventListener("dragleave", () => drop.classList.remove("drag"));
drop.addEventListener("drop", async (e) => {
  e.preventDefault();
  drop.classList.remove("drag");
  const f = e.dataTransfer?.files[0];
  if (f) await loadCloud(() => f.arrayBuffer(), f.name);
});
// ---- the robot, through tograsp-bridge (when the page was opened with ?token= or ?bridge=) ----
let link: BridgeLink | null = null;
let latestCamera: CameraCloud | null = null;
let cameraClouds = 0;
let lastDelivery: Delivery | null = null;

function updateSend() {
  const b = $("send") as HTMLButtonElement;
  const allowed = !!link && (link.canSend || (!link.connected && link.everCanSend));
  const ok = allowed && !!(result && selected >= 0 && cloud?.frame);
  b.disabled = !ok;
  b.title = !cloud?.frame ? "only grasps computed on a camera cloud have a robot frame" : link?.canSend ? "" : "open the page with the bridge's token to send";
}

function useCamera(c: CameraCloud) {
  latestCamera = null;
  ($("latest") as HTMLButtonElement).hidden = true;
  showCloud({ points: c.points, name: `camera ${c.frame_id} #${c.seq}`, frame: { frame_id: c.frame_id, stamp_ns: c.stamp_ns } });
  status(`camera cloud #${c.seq}: ${c.points.length / 3} points${c.decimated_from > c.points.length / 3 ? ` (decimated from ${c.decimated_from})` : ""} in ${c.frame_id}: press Run`);
}

function sendSelected() {
  if (!link || !result || selected < 0 || !cloud?.frame) return;
  const g = result.response.grasps.grasps[selected];
  const id = `${result.tag}-${g.id}`;
  const went = link.send({ grasp: { ...g, id }, frame_id: cloud.frame.frame_id, stamp_ns: cloud.frame.stamp_ns });
  const d = $("delivery");
  d.className = "";
  d.textContent = went ? `grasp ${id} sent: waiting for the controller …` : `grasp ${id} queued: it goes out when the bridge is back`;
}

const url = bridgeUrl(window.location);
if (url) {
  $("robot").hidden = false;
  link = new BridgeLink(url, {
    state(connected, _canSend, text) {
      const b = $("bridge");
      b.textContent = text;
      b.className = connected ? "" : "down";
      updateSend();
    },
    cloud(c) {
      cameraClouds += 1;
      // The newest cloud replaces the view, unless the operator is looking at grasps: then it waits
      // behind a button, so a selection is never swept away.
      if (!result) useCamera(c);
      else {
        latestCamera = c;
        const l = $("latest") as HTMLButtonElement;
        l.hidden = false;
        l.textContent = `Use the latest camera cloud (#${c.seq})`;
      }
    },
    delivery(dv) {
      lastDelivery = dv;
      const d = $("delivery");
      d.className = dv.status;
      const tries = `${dv.attempts} attempt${dv.attempts === 1 ? "" : "s"}`;
      d.textContent = dv.status === "unanswered"
        ? `grasp ${dv.id}: no answer from the controller after ${tries}; press send to retry`
        : `controller ${dv.status} grasp ${dv.id} (${tries})${dv.message ? ": " + dv.message : ""}`;
    },
    error(message) {
      status(`bridge: ${message}`, "error");
    },
  });
}
$("latest").onclick = () => { if (latestCamera) useCamera(latestCamera); };
$("send").onclick = sendSelected;
$("run").onclick = run;
$("export").onclick = exportJson;
($("task") as HTMLSelectElement).onchange = () => { if (result) status("task changed: press Run"); };
start();

// For the end-to-end test and the console: what the page shows right now.
(window as unknown as { tograsp: object }).tograsp = {
  listed: () => result?.response.grasps.grasps.length ?? 0,
  grasps: () => result?.response.grasps.grasps ?? [],
  drawn: () => graspGroup.children.length,
  heatPoints: () => (result ? result.heat.length / Math.max(1, tasks.length) : 0),
  selected: () => selected,
  detections: () => detections,
  status: () => $("status").textContent,
  timings: () => (result ? { ...result.response.timings, worker_ms: lastMs } : null),
  candidates: () => result?.response.candidates ?? null,
  bridge: () => ({ connected: link?.connected ?? false, canSend: link?.canSend ?? false, cameraClouds }),
  delivery: () => lastDelivery,
  picked: () => picked,
  /** The cloud's point nearest `xyz` (its frame), for a test to aim at. */
  nearestPoint: (xyz: [number, number, number]) => {
    const p = cloud?.points ?? new Float32Array();
    let best: number[] | null = null, bestD = Infinity;
    for (let i = 0; i + 2 < p.length; i += 3) {
      const d = Math.hypot(p[i] - xyz[0], p[i + 1] - xyz[1], p[i + 2] - xyz[2]);
      if (d < bestD) { bestD = d; best = [p[i], p[i + 1], p[i + 2]]; }
    }
    return best;
  },
  /** Where `xyz` (the cloud's frame) shows in the page, in client pixels: for a test to click it. */
  screenOf: (xyz: [number, number, number]) => {
    const v = new THREE.Vector3(...xyz).project(camera);
    const r = canvas.getBoundingClientRect();
    return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height };
  },
};
