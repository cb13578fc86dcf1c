// End-to-end test of the served app in Debian's Chromium (playwright-core, no downloaded browser):
// serve static/ with a real HTTP server, open the page, load a real capture through the file
// input, run a task, check grasps are listed and drawn and the heatmap painted, select one, run
// it for a task a mug does not afford (the status must warn), run it again with Baseline1's VAE
// as the generator, pick the bundled scene (a mug on a table) from the demo menu and detect on it
// with and without isolating the object, and save a screenshot; then a non-cloud file and a
// 10-million-point file must give clear messages without freezing the page or losing the grasps
// on screen, and a cloud in millimetres must be named. All of that on flex (?backend=flex);
// then the page opened without a choice must pick WebGPU (SwiftShader's adapter, through
// --enable-unsafe-webgpu), say so, and list grasps that agree with flex's best one.
// Usage: node e2e/app.mjs <cloud file> <task> <screenshot.png>
// Exit status 0 on success; prints one line per check.

import { existsSync, mkdirSync, unlinkSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, resolve } from "node:path";
import { serveAndLaunch, staticDir } from "./serve.mjs";

const [cloud, task = "grasp", shot = "../out/e2e/app.png"] = process.argv.slice(2);
if (!cloud || !existsSync(cloud)) {
  console.error(`usage: node e2e/app.mjs <cloud file> [task] [screenshot]; no such file: ${cloud}`);
  process.exit(2);
}
if (!existsSync(resolve(staticDir, "app/worker.js"))) {
  console.error("static/app is not built: run cargo xtask web");
  process.exit(2);
}
const env = await serveAndLaunch(["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--enable-unsafe-webgpu"]);
const fail = async (msg) => { console.error(`FAIL: ${msg}`); await env.close(); process.exit(1); };
try {
  const page = await env.browser.newPage({ viewport: { width: 1200, height: 760 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  // The VAE's weights are downloaded only once a detection asks for the VAE.
  let vaeFetches = 0;
  page.on("request", (r) => { if (r.method() === "GET" && r.url().endsWith("/cvae-lite.bpk")) vaeFetches += 1; });
  await page.goto(`${env.url}?backend=flex`);
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("ready"), null, { timeout: 60000 })
    .catch(async () => fail(`the page never got ready: ${await page.textContent("#status")}`));
  console.log(`ok: page ready (${await page.textContent("#backend")})`);
  await page.setInputFiles("#file", cloud);
  await page.waitForFunction(() => !document.getElementById("run").disabled, null, { timeout: 60000 })
    .catch(async () => fail(`the cloud did not load: ${await page.textContent("#status")}`));
  console.log(`ok: ${await page.textContent("#status")}`);
  await page.selectOption("#task", task);
  const t0 = Date.now();
  await page.click("#run");
  await page.waitForFunction(() => window.tograsp.listed() > 0 || document.getElementById("status").className === "error", null, { timeout: 120000 })
    .catch(async () => fail(`no grasps: ${await page.textContent("#status")}`));
  const state = await page.evaluate(() => ({ listed: window.tograsp.listed(), drawn: window.tograsp.drawn(), heat: window.tograsp.heatPoints(), status: window.tograsp.status() }));
  if (state.listed === 0) await fail(`no grasps: ${state.status}`);
  if (state.drawn !== state.listed) await fail(`${state.listed} grasps listed but ${state.drawn} drawn`);
  if ((await page.locator("#grasps li").count()) !== state.listed) await fail("the list does not show every grasp");
  console.log(`ok: ${state.listed} grasps listed and drawn, heatmap on ${state.heat} points, ${Date.now() - t0} ms; ${await page.textContent("#timings")}`);
  // The status says what the geometric checks made of the candidates, and the counts add up.
  const counts = /of (\d+) candidates, (\d+) closed on nothing and (\d+) collided/.exec(state.status);
  if (!counts) await fail(`the status does not say what the checks dropped: ${state.status}`);
  const [proposed, empty, colliding] = counts.slice(1).map(Number);
  // Those the fine ranking left out for their evaluator score, where it left any out.
  const below = Number(/; (\d+) scored below the S_C threshold/.exec(state.status)?.[1] ?? 0);
  const asked = Number(await page.inputValue("#candidates"));
  if (proposed !== asked || empty + colliding + below + state.listed > proposed) await fail(`candidate counts do not add up (${asked} asked, ${state.listed} listed): ${state.status}`);
  console.log(`ok: ${state.status}`);
  const flexBest = await page.evaluate(() => window.tograsp.grasps()[0]);
  await page.click("#grasps li:nth-child(2)");
  const sel = await page.evaluate(() => window.tograsp.selected());
  if (sel !== 1) await fail(`clicking the second grasp selected ${sel}`);
  console.log("ok: selecting a grasp from the list");
  // The evaluator's weight α₁: at 1 the heatmap no longer counts, so the re-ranking's best grasp
  // is the one the evaluator alone ranks first (the re-ranking switched off).
  const runAgain = async () => {
    const before = await page.evaluate(() => window.tograsp.detections());
    await page.click("#run");
    await page.waitForFunction((n) => window.tograsp.detections() > n || document.getElementById("status").className === "error", before, { timeout: 120000 })
      .catch(async () => fail(`no detection: ${await page.textContent("#status")}`));
    if ((await page.getAttribute("#status", "class")) === "error") await fail(`detection failed: ${await page.textContent("#status")}`);
    return page.evaluate(() => window.tograsp.grasps()[0]);
  };
  // An α₁ outside [0, 1] is refused and named, and nothing is detected.
  const detectionsBefore = await page.evaluate(() => window.tograsp.detections());
  await page.fill("#alpha", "1.5");
  await page.click("#run");
  const refused = { text: await page.textContent("#status"), cls: await page.getAttribute("#status", "class") };
  if (refused.cls !== "error" || !/α₁ must be in \[0, 1\], not 1\.5/.test(refused.text)) await fail(`α₁ = 1.5 was not refused: ${refused.text}`);
  if ((await page.evaluate(() => window.tograsp.detections())) !== detectionsBefore) await fail("α₁ = 1.5 still ran a detection");
  console.log(`ok: α₁ = 1.5 refused ("${refused.text}")`);
  await page.fill("#alpha", "1");
  const evaluatorWeighted = await runAgain();
  await page.uncheck("#fine");
  const evaluatorAlone = await runAgain();
  await page.check("#fine");
  await page.fill("#alpha", "0.5");
  if (!evaluatorWeighted || JSON.stringify(evaluatorWeighted.position) !== JSON.stringify(evaluatorAlone?.position)) {
    await fail(`with α₁ = 1 the best grasp should be the evaluator's own: ${JSON.stringify(evaluatorWeighted)} against ${JSON.stringify(evaluatorAlone)}`);
  }
  console.log(`ok: α₁ = 1 ranks as the evaluator alone (best grasp score ${evaluatorWeighted.score.toFixed(3)}; at 0.5 ${flexBest.score.toFixed(3)})`);
  // What S_V measures: the heat held between the pads ranks, and the timings say so; back to the
  // paper's, they say that.
  const scores = await page.$$eval("#visual-score option", (os) => os.map((o) => o.value));
  if (scores.join(",") !== "nearest,held") await fail(`the S_V menu offers ${scores}`);
  await page.selectOption("#visual-score", "held");
  const held = await runAgain();
  const heldTimings = await page.textContent("#timings");
  if (!held || !/ranking fine \(S_V held\)$/.test(heldTimings)) await fail(`the heat held did not rank: ${heldTimings}`);
  await page.selectOption("#visual-score", "nearest");
  await runAgain();
  if (!/ranking fine \(S_V nearest\)$/.test(await page.textContent("#timings"))) await fail(`the paper's S_V did not rank: ${await page.textContent("#timings")}`);
  console.log(`ok: S_V held ranks (best grasp score ${held.score.toFixed(3)}), and the paper's again`);
  // A task the mug does not afford: the heatmap shows none of it, and the status says so; the
  // task the test runs on gets no such warning.
  if (/warning/.test(await page.textContent("#status"))) await fail(`a warning for ${task}: ${await page.textContent("#status")}`);
  await page.selectOption("#task", "cut");
  await runAgain();
  const cutStatus = await page.textContent("#status");
  if (!/warning: the heatmap shows little of cut on this cloud \(presence 0\.\d\d, below 0\.3\): the object, or this view of it, may not afford cut; it reads .*grasp/.test(cutStatus)) await fail(`no warning for cut on a mug: ${cutStatus}`);
  console.log(`ok: cut on a mug: ${cutStatus}`);
  await page.selectOption("#task", task);
  // Baseline1's VAE as the generator: its own grasps, and the page says who proposed them.
  const generators = await page.$$eval("#generator option", (os) => os.map((o) => o.value));
  if (generators.join(",") !== "ien,vae") await fail(`the generator menu offers ${generators}`);
  if (vaeFetches !== 0) await fail(`the VAE's weights were fetched ${vaeFetches} times before anyone asked for the VAE`);
  await page.selectOption("#generator", "vae");
  await page.click("#run");
  await page.waitForFunction(() => /proposed by the VAE/.test(document.getElementById("status").textContent) || document.getElementById("status").className === "error", null, { timeout: 120000 })
    .catch(async () => fail(`no VAE detection: ${await page.textContent("#status")}`));
  const vae = await page.evaluate(() => ({ listed: window.tograsp.listed(), best: window.tograsp.grasps()[0], status: window.tograsp.status() }));
  if (vae.listed === 0 || !/proposed by the VAE/.test(vae.status)) await fail(`the VAE's detection: ${vae.status}`);
  if (JSON.stringify(vae.best.position) === JSON.stringify(flexBest.position)) await fail("the VAE's best grasp is the IEN's");
  if (!/^FPS \d+ · VAE \d+/.test(await page.textContent("#timings"))) await fail(`the timings do not name the VAE: ${await page.textContent("#timings")}`);
  if (vaeFetches !== 1) await fail(`the VAE's weights were fetched ${vaeFetches} times for one VAE detection`);
  console.log(`ok: ${vae.status} (its weights fetched once, when first asked for)`);
  await page.selectOption("#generator", "ien");
  // The bundled scene from the demo menu, which ticks "isolate the object" for it. Without the
  // isolation the networks find no object on the table and the page says what to tick; with it,
  // the mug's grasps, and the status says what was taken away.
  await page.selectOption("#demo", "demo/mug-on-table.pcd");
  await page.waitForFunction(() => /mug-on-table\.pcd: \d+ points/.test(document.getElementById("status").textContent), null, { timeout: 60000 })
    .catch(async () => fail(`the demo scene did not load: ${await page.textContent("#status")}`));
  if (!(await page.isChecked("#isolate"))) await fail("picking the demo scene did not tick the isolation");
  await page.uncheck("#isolate");
  await runAgain();
  const raw = await page.evaluate(() => ({ listed: window.tograsp.listed(), status: window.tograsp.status() }));
  if (raw.listed !== 0 || !/tick “isolate the object”/.test(raw.status)) await fail(`the scene without isolation: ${raw.listed} grasps, "${raw.status}"`);
  console.log(`ok: the scene as it is: ${raw.status}`);
  await page.check("#isolate");
  await runAgain();
  const scene = await page.evaluate(() => ({ listed: window.tograsp.listed(), status: window.tograsp.status() }));
  if (scene.listed === 0 || !/isolated the object: kept [\d,]+ of [\d,]+ points: 1 plane \([\d,]+ points\) taken away/.test(scene.status)) await fail(`the isolated scene: ${scene.listed} grasps, "${scene.status}"`);
  if (!/^isolation \d+ · FPS/.test(await page.textContent("#timings"))) await fail(`the timings do not show the isolation: ${await page.textContent("#timings")}`);
  console.log(`ok: ${scene.status}; ${await page.textContent("#timings")}`);
  // An approach cone: only grasps coming in within 45° of the camera's viewing direction (+z),
  // the others counted in the status line.
  await page.check("#approach");
  await page.fill("#approach-deg", "45");
  await page.selectOption("#approach-dir", "0,0,1");
  await runAgain();
  const coned = await page.evaluate(() => ({ grasps: window.tograsp.grasps(), status: window.tograsp.status() }));
  if (coned.grasps.length === 0 || !/\d+ approached from outside the cone/.test(coned.status)) await fail(`the approach cone: ${coned.grasps.length} grasps, "${coned.status}"`);
  for (const g of coned.grasps) {
    const [x, y, z, w] = g.orientation_xyzw;
    const approachZ = 1 - 2 * (x * x + y * y);
    if (approachZ < Math.cos((45 * Math.PI) / 180) - 1e-4) await fail(`grasp ${g.id} approaches ${((Math.acos(approachZ) * 180) / Math.PI).toFixed(1)}° from +z`);
  }
  console.log(`ok: within a 45° approach cone: ${coned.status}`);
  await page.uncheck("#approach");
  // Shift-click on the scene's point nearest the box beside the mug (the top of
  // train/src/demo.rs's SCENE_BOX, in the scene camera's frame, which sees part of the box):
  // the isolation then keeps the box, not the largest object.
  const boxTop = [-0.1058, -0.0666, 0.2365];
  const aim = await page.evaluate((p) => window.tograsp.nearestPoint(p), boxTop);
  const at = await page.evaluate((p) => window.tograsp.screenOf(p), aim);
  await page.keyboard.down("Shift");
  await page.mouse.click(at.x, at.y);
  await page.keyboard.up("Shift");
  const picked = await page.evaluate(() => window.tograsp.picked());
  if (!picked || !/^picked the point/.test(await page.textContent("#status"))) await fail(`shift-click picked nothing: ${await page.textContent("#status")}`);
  await runAgain();
  const box = await page.evaluate(() => window.tograsp.status());
  const kept = Number(/kept ([\d,]+) of/.exec(box)?.[1].replace(/,/g, "") ?? NaN);
  if (!(kept > 1000 && kept < 5000)) await fail(`the picked object is not the box: ${box}`);
  console.log(`ok: shift-click at (${picked.map((v) => v.toFixed(3))}) keeps the box: ${box}`);
  await page.uncheck("#isolate");
  // A file that is not a cloud: a clear message, the grasps on screen stay.
  const junk = resolve(tmpdir(), `tograsp-e2e-junk-${process.pid}.ply`);
  writeFileSync(junk, "this is not a point cloud\n");
  await page.setInputFiles("#file", junk);
  await page.waitForFunction(() => document.getElementById("status").className === "error", null, { timeout: 30000 })
    .catch(async () => fail(`no error for a non-cloud file: ${await page.textContent("#status")}`));
  if ((await page.evaluate(() => window.tograsp.listed())) !== scene.listed) await fail("a bad file swept the grasps away");
  console.log(`ok: non-cloud file: ${await page.textContent("#status")}`);
  // Ten million points (binary PLY, 120 MB): parsed in the worker while the page keeps drawing,
  // decimated with a message.
  const big = resolve(tmpdir(), `tograsp-e2e-10M-${process.pid}.ply`);
  const n = 10_000_000;
  const head = Buffer.from(`ply\nformat binary_little_endian 1.0\nelement vertex ${n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n`);
  const body = Buffer.alloc(n * 12);
  for (let i = 0; i < n; i++) {
    body.writeFloatLE((i % 1000) * 1e-4, i * 12);
    body.writeFloatLE(Math.floor(i / 1000) * 1e-5, i * 12 + 4);
    body.writeFloatLE(0.5 + (i % 7) * 1e-3, i * 12 + 8);
  }
  writeFileSync(big, Buffer.concat([head, body]));
  await page.evaluate(() => { window.__frames = 0; const tick = () => { window.__frames++; requestAnimationFrame(tick); }; requestAnimationFrame(tick); });
  await new Promise((r) => setTimeout(r, 2000));
  const idleRate = (await page.evaluate(() => window.__frames)) / 2;
  await page.evaluate(() => { window.__frames = 0; });
  const tBig = Date.now();
  await page.setInputFiles("#file", big);
  await page.waitForFunction(() => /tograsp-e2e-10M.*(decimated|:)/.test(document.getElementById("status").textContent) && !/parsing/.test(document.getElementById("status").textContent), null, { timeout: 120000 })
    .catch(async () => fail(`the 10M-point file: ${await page.textContent("#status")}`));
  const bigStatus = await page.textContent("#status");
  const frames = await page.evaluate(() => window.__frames);
  const secs = (Date.now() - tBig) / 1000;
  if (!/decimated from 10000000/.test(bigStatus)) await fail(`the 10M-point file: ${bigStatus}`);
  // The page keeps drawing while the worker parses: at least a quarter of its idle frame rate.
  if (frames < (secs * idleRate) / 4) await fail(`the page froze: ${frames} frames in ${secs.toFixed(1)} s (idle: ${idleRate} per s)`);
  console.log(`ok: 10M points in ${secs.toFixed(1)} s, page drew ${frames} frames meanwhile (idle ${idleRate}/s): ${bigStatus}`);
  unlinkSync(junk);
  unlinkSync(big);
  if (errors.length) await fail(`page errors: ${errors.join("; ")}`);
  mkdirSync(dirname(resolve(shot)), { recursive: true });
  await page.screenshot({ path: shot });
  console.log(`ok: screenshot ${shot}`);
  // A cloud in millimetres (a box 114 mm across, read as metres 114 m): loaded, and the status
  // says what its coordinates may be in.
  const mm = resolve(tmpdir(), `tograsp-e2e-mm-${process.pid}.xyz`);
  writeFileSync(mm, Array.from({ length: 400 }, (_, i) => `${(i % 20) * 6} ${Math.floor(i / 20) * 6} ${500 + (i % 7) * 3}\n`).join(""));
  await page.setInputFiles("#file", mm);
  await page.waitForFunction(() => /tograsp-e2e-mm.*:/.test(document.getElementById("status").textContent) && !/parsing/.test(document.getElementById("status").textContent), null, { timeout: 30000 })
    .catch(async () => fail(`the millimetre file: ${await page.textContent("#status")}`));
  const mmStatus = await page.textContent("#status");
  if (!/400 points.*spans 114\.0 m.*millimetres \(0\.11 m across\)/.test(mmStatus)) await fail(`a cloud in millimetres is not named: ${mmStatus}`);
  if (!/choose mm or cm under Units/.test(mmStatus)) await fail(`the warning does not name the Units menu's fix: ${mmStatus}`);
  console.log(`ok: a cloud in millimetres: ${mmStatus}`);
  // Units → mm reads the same file again, scaled to metres: the box's far corner is at
  // (0.114, 0.114, 0.5) m (its last row, 114 114 500), and nothing is warned of.
  const corner = [0.114, 0.114, 0.5];
  const reread = async (units) => {
    const before = await page.textContent("#status");
    await page.selectOption("#units", units);
    await page.waitForFunction((b) => { const t = document.getElementById("status").textContent; return t !== b && !/parsing/.test(t); }, before, { timeout: 30000 })
      .catch(async () => fail(`the file was not read again in ${units}: ${await page.textContent("#status")}`));
    return page.textContent("#status");
  };
  const inMm = await reread("mm");
  if (!/400 points \(xyz, read in mm\)/.test(inMm) || /warning/.test(inMm)) await fail(`read in mm: ${inMm}`);
  const near = await page.evaluate((c) => window.tograsp.nearestPoint(c), corner);
  if (!near || Math.hypot(...near.map((v, i) => v - corner[i])) > 1e-6) await fail(`read in mm, the box's corner is at ${near}, not ${corner}`);
  console.log(`ok: read in mm, the box's corner is at ${near.map((v) => v.toFixed(3)).join(", ")} m: ${inMm}`);
  // Read back as metres the warning comes back; a demo cloud (in metres) sets the menu to m.
  if (!/spans 114\.0 m/.test(await reread("m"))) await fail(`read in m again: ${await page.textContent("#status")}`);
  await page.selectOption("#units", "mm");
  await page.selectOption("#demo", "demo/mug.pcd");
  await page.waitForFunction(() => /^mug\.pcd: \d+ points/.test(document.getElementById("status").textContent), null, { timeout: 30000 })
    .catch(async () => fail(`the demo cloud did not load: ${await page.textContent("#status")}`));
  const demoStatus = await page.textContent("#status");
  if ((await page.inputValue("#units")) !== "m" || /warning/.test(demoStatus)) await fail(`a demo read with Units at mm: ${await page.inputValue("#units")}, ${demoStatus}`);
  console.log(`ok: a demo cloud resets Units to m: ${demoStatus}`);
  // A real knife capture from the demo menu: its stray clumps (flying pixels 5–15 cm off the
  // blade) are left out and said so, and the heatmap reads `cut` on it (with them in, it reads none).
  await page.selectOption("#demo", "demo/knife1.xyz");
  await page.waitForFunction(() => /^knife1\.xyz: \d+ points/.test(document.getElementById("status").textContent), null, { timeout: 30000 })
    .catch(async () => fail(`the knife did not load: ${await page.textContent("#status")}`));
  await page.selectOption("#task", "cut");
  await runAgain();
  const knife = await page.textContent("#status");
  if (!/left out 338 stray points in 6 small clusters 40 mm or more from the object/.test(knife) || /warning/.test(knife)) await fail(`cut on the real knife: ${knife}`);
  console.log(`ok: cut on a real knife: ${knife}`);
  // "keep stray clumps" keeps them in: nothing is left out, and the heatmap reads no cut.
  await page.check("#keep-strays");
  await runAgain();
  const withStrays = await page.textContent("#status");
  if (/stray/.test(withStrays) || !/warning: the heatmap shows little of cut/.test(withStrays)) await fail(`cut on the real knife, strays kept: ${withStrays}`);
  console.log(`ok: with its stray clumps kept: ${withStrays}`);
  await page.uncheck("#keep-strays");
  await page.selectOption("#task", task);
  unlinkSync(mm);

  // WebGPU: chosen by itself where the browser gives an adapter, named on the page, same answer.
  // The flex page is closed first: its SwiftShader drawing would otherwise share the CPU with
  // the WebGPU page's load (on a 2-core machine the load event then took over 30 s).
  await page.close();
  const gpu = await env.browser.newPage({ viewport: { width: 1200, height: 760 } });
  gpu.on("pageerror", (e) => errors.push(String(e)));
  await gpu.goto(env.url, { timeout: 120000 });
  await gpu.waitForFunction(() => document.getElementById("status").textContent.startsWith("ready"), null, { timeout: 120000 })
    .catch(async () => fail(`the WebGPU page never got ready: ${await gpu.textContent("#status")}`));
  const named = await gpu.textContent("#backend");
  if (!/WebGPU/.test(named) || /flex/.test(named)) await fail(`with an adapter the page should run on WebGPU: ${named}`);
  await gpu.setInputFiles("#file", cloud);
  await gpu.waitForFunction(() => !document.getElementById("run").disabled, null, { timeout: 60000 });
  await gpu.selectOption("#task", task);
  await gpu.click("#run");
  await gpu.waitForFunction(() => window.tograsp.listed() > 0 || document.getElementById("status").className === "error", null, { timeout: 300000 })
    .catch(async () => fail(`no grasps on WebGPU: ${await gpu.textContent("#status")}`));
  const gpuBest = await gpu.evaluate(() => window.tograsp.grasps()[0]);
  if (!gpuBest) await fail(`no grasps on WebGPU: ${await gpu.textContent("#status")}`);
  const d = Math.hypot(...gpuBest.position.map((v, k) => v - flexBest.position[k]));
  if (d > 2e-3 || Math.abs(gpuBest.score - flexBest.score) > 2e-3) {
    await fail(`WebGPU's best grasp differs from flex's: ${JSON.stringify(gpuBest)} vs ${JSON.stringify(flexBest)}`);
  }
  console.log(`ok: ${named}; best grasp within ${(d * 1000).toFixed(2)} mm of flex's; ${await gpu.textContent("#timings")}`);
  if (errors.length) await fail(`page errors: ${errors.join("; ")}`);
} finally {
  await env.close();
}
