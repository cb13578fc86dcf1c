// The detection worker: loads one of tograsp-core's two WebAssembly builds and the weights, then
// parses clouds and runs detections off the page's thread, so the page never freezes. The WebGPU
// build (30 MB) is fetched only where the browser gives an adapter; everyone else gets the flex
// build (3 MB), which also runs flex faster than the WebGPU build does.

import * as flex from "../../static/app/pkg/tograsp_core.js";
import * as webgpu from "../../static/app/pkg-webgpu/tograsp_core.js";
import type { BackendChoice, FromWorker, ToWorker } from "./protocol";

type Core = typeof flex;
let core: Core | null = null;
let detector: flex.Detector | null = null;
/** The weights and backend choice of the last load, to load again with the VAE. */
let loadedWith: { ien: Uint8Array; evaluator: Uint8Array; affordance: Uint8Array | undefined; choice: BackendChoice } | null = null;
const post = (m: FromWorker, transfer: Transferable[] = []) =>
  (self as unknown as Worker).postMessage(m, transfer);

/** The networks on WebGPU when `choice` allows it and the browser gives an adapter, else on flex;
 * the backend's name says which, and why not WebGPU when it was wanted. */
async function load(ien: Uint8Array, evaluator: Uint8Array, affordance: Uint8Array | undefined, cvae: Uint8Array | undefined, choice: BackendChoice) {
  let why = "";
  if (choice !== "flex") {
    const gpu = (navigator as Navigator & { gpu?: { requestAdapter(): Promise<unknown> } }).gpu;
    const adapter = gpu ? await gpu.requestAdapter().catch(() => null) : null;
    if (adapter) {
      try {
        await webgpu.default({ module_or_path: new URL("./pkg-webgpu/tograsp_core_bg.wasm", import.meta.url) });
        const det = await webgpu.webgpuDetector(ien, evaluator, affordance, cvae);
        return { core: webgpu as unknown as Core, det: det as unknown as flex.Detector, backend: "WebGPU (burn wgpu)" };
      } catch (e) {
        why = `WebGPU failed: ${e instanceof Error ? e.message : String(e)}`;
      }
    } else {
      why = gpu ? "no WebGPU adapter" : "no WebGPU in this browser";
    }
    if (choice === "webgpu") throw new Error(why);
  }
  await flex.default({ module_or_path: new URL("./pkg/tograsp_core_bg.wasm", import.meta.url) });
  const det = new flex.Detector(ien, evaluator, affordance, cvae);
  return { core: flex, det, backend: `flex (CPU, wasm simd128)${why ? ` — ${why}` : ""}` };
}

self.onmessage = async (ev: MessageEvent<ToWorker>) => {
  const m = ev.data;
  const id = "id" in m ? m.id : -1;
  try {
    if (m.type === "init") {
      loadedWith = {
        ien: new Uint8Array(m.ien),
        evaluator: new Uint8Array(m.evaluator),
        affordance: m.affordance ? new Uint8Array(m.affordance) : undefined,
        choice: m.backend,
      };
      const w = loadedWith;
      const loaded = await load(w.ien, w.evaluator, w.affordance, undefined, w.choice);
      detector = loaded.det;
      core = loaded.core;
      post({
        type: "ready",
        hasAffordance: detector.hasAffordance(),
        generators: detector.generators,
        tasks: core.taskNames(),
        wireframe: Array.from(core.gripperWireframe(1.0)),
        backend: loaded.backend,
      });
    } else if (m.type === "vae") {
      if (!loadedWith || !detector) throw new Error("the networks are not loaded yet");
      const w = loadedWith;
      const loaded = await load(w.ien, w.evaluator, w.affordance, new Uint8Array(m.cvae), w.choice);
      detector.free();
      detector = loaded.det;
      core = loaded.core;
      post({ type: "vae", id, generators: detector.generators, backend: loaded.backend });
    } else if (m.type === "parse") {
      if (!core) throw new Error("the networks are not loaded yet");
      const c = core.parseCloud(new Uint8Array(m.bytes), m.name, m.units);
      const points = c.points;
      post({
        type: "cloud", id, points, format: c.format, dropped: c.dropped, total: c.total, decimated: c.decimated,
        units: c.units, unitsHint: c.unitsHint, unitsFitting: c.unitsFitting, tooSmall: c.tooSmall,
      }, [points.buffer]);
      c.free();
    } else if (m.type === "detect") {
      if (!detector) throw new Error("the networks are not loaded yet");
      const t0 = performance.now();
      const d = await detector.detect(m.points, m.request);
      const ms = performance.now() - t0;
      const sampled = d.sampled;
      const heat = d.heat;
      post({ type: "detection", id, response: JSON.parse(d.response), sampled, heat, ms }, [sampled.buffer, heat.buffer]);
      d.free();
    }
  } catch (e) {
    post({ type: "error", id, message: e instanceof Error ? e.message : String(e) });
  }
};
