// The detection worker: loads tograsp-core's WebAssembly build and the weights, then parses
// clouds and runs detections off the page's thread, so the page never freezes.

import init, { Detector, parseCloud, gripperWireframe, taskNames } from "../../static/app/pkg/tograsp_core.js";
import type { FromWorker, ToWorker } from "./protocol";

let detector: Detector | null = null;
const post = (m: FromWorker, transfer: Transferable[] = []) =>
  (self as unknown as Worker).postMessage(m, transfer);

self.onmessage = async (ev: MessageEvent<ToWorker>) => {
  const m = ev.data;
  const id = "id" in m ? m.id : -1;
  try {
    if (m.type === "init") {
      await init({ module_or_path: new URL("./pkg/tograsp_core_bg.wasm", import.meta.url) });
      detector = new Detector(
        new Uint8Array(m.ien),
        new Uint8Array(m.evaluator),
        m.affordance ? new Uint8Array(m.affordance) : undefined,
      );
      post({
        type: "ready",
        hasAffordance: detector.hasAffordance(),
        tasks: taskNames(),
        wireframe: Array.from(gripperWireframe(1.0)),
        backend: "flex (CPU, wasm simd128)",
      });
    } else if (m.type === "parse") {
      const c = parseCloud(new Uint8Array(m.bytes), m.name);
      const points = c.points;
      post({ type: "cloud", id, points, format: c.format, dropped: c.dropped, total: c.total, decimated: c.decimated }, [points.buffer]);
      c.free();
    } else if (m.type === "detect") {
      if (!detector) throw new Error("the networks are not loaded yet");
      const t0 = performance.now();
      const d = detector.detect(m.points, m.request);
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
