// In-browser benchmark: the served app in headless Chromium (Debian's, via playwright-core) runs
// the lite pipeline on a cloud for each backend (flex on the CPU, WebGPU — SwiftShader's software
// adapter here, through --enable-unsafe-webgpu) and candidate count, and prints per-stage
// milliseconds (the faster of `runs` runs) as Markdown tables. Each detection is `draws` rounds of
// the row's candidates (default 1, as `bench-pipeline` times them; the app's own default is 8
// rounds while fewer than ten grasps pass), and the row says how many were proposed and kept.
// Usage: node e2e/bench.mjs <cloud> [64,256,1024] [runs] [flex,webgpu] [draws]
// Compare with the native table: cargo run --release -p tograsp-train --bin tograsp-train -- bench-pipeline

import { existsSync } from "node:fs";
import { serveAndLaunch } from "./serve.mjs";

const [cloud, counts = "64,256,1024", runs = "2", backends = "flex,webgpu", draws = "1"] = process.argv.slice(2);
if (!cloud || !existsSync(cloud)) {
  console.error(`usage: node e2e/bench.mjs <cloud file> [counts] [runs] [backends] [draws]; no such file: ${cloud}`);
  process.exit(2);
}
// WebGPU needs its flag; flex alone runs in the browser as a user without a GPU has it.
const env = await serveAndLaunch(backends.includes("webgpu") ? ["--enable-unsafe-webgpu"] : []);
try {
  for (const backend of backends.split(",")) {
    const page = await env.browser.newPage();
    await page.goto(`${env.url}?backend=${backend}`);
    await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("ready"), null, { timeout: 60000 });
    await page.setInputFiles("#file", cloud);
    await page.waitForFunction(() => !document.getElementById("run").disabled, null, { timeout: 60000 });
    console.log(`browser pipeline (${await page.textContent("#backend")}), ${cloud}, task grasp, fine ranking on, up to ${draws} round(s); ms, the faster of ${runs} runs`);
    console.log("| candidates | proposed / kept | FPS | IEN | evaluator | affordance | ranking | total (stages) | worker call |\n|---|---|---|---|---|---|---|---|---|");
    for (const n of counts.split(",").map(Number)) {
      let best = null;
      for (let r = 0; r < Number(runs); r++) {
        await page.fill("#candidates", String(n));
        await page.fill("#draws", draws);
        const before = await page.evaluate(() => window.tograsp.timings());
        await page.click("#run");
        await page.waitForFunction((b) => { const t = window.tograsp.timings(); return t && JSON.stringify(t) !== JSON.stringify(b); }, before, { timeout: 300000 });
        const t = await page.evaluate(() => window.tograsp.timings());
        const total = t.fps_ms + t.ien_ms + t.evaluator_ms + t.affordance_ms + t.ranking_ms;
        const c = await page.evaluate(() => window.tograsp.candidates());
        if (!best || total < best.total) best = { ...t, total, counts: `${c.proposed} / ${c.kept}` };
      }
      const f = (x) => x.toFixed(1);
      console.log(`| ${n} | ${best.counts} | ${f(best.fps_ms)} | ${f(best.ien_ms)} | ${f(best.evaluator_ms)} | ${f(best.affordance_ms)} | ${f(best.ranking_ms)} | ${f(best.total)} | ${f(best.worker_ms)} |`);
    }
    await page.close();
  }
} finally {
  await env.close();
}
