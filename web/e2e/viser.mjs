// End-to-end test of the viser endpoint with the official viser 1.1.1 web client, unchanged (its
// page from the viser wheel, served by the bridge at /viser/), in Debian's Chromium: the client
// must connect with its subprotocol, draw the camera cloud, show tograsp's control panel, take its
// camera-rolls setting, draw the heatmap and the grasps after "Detect", and "Send to robot" must reach the independent Python
// controller (eclipse-zenoh + rosbags) once, in the camera's frame, and its answer must show; then
// choosing Baseline1's VAE in the generator dropdown must detect again with it, ticking
// "Isolate the object" must detect again and report what the isolation kept, and choosing a task
// the mug does not afford (cut) must detect again with a warning that says so.
// Usage: node e2e/viser.mjs <tograsp-bridge> <python> <viser index.html> <cloud> <task> <screenshot.png>

import { mkdirSync } from "node:fs";
import { dirname, resolve } from "node:path";
import { freePort, launchChromium, processes, sleep, startBridge, startController, staticDir } from "./serve.mjs";

const [bin, python, client, cloud, task = "grasp", shot = "../out/e2e/viser.png"] = process.argv.slice(2);
const [httpPort, zBridge, zController] = [await freePort(), await freePort(), await freePort()];
const token = "viser-e2e-" + Math.random().toString(36).slice(2);
const procs = processes();
const { start, cleanup, fail } = procs;

const events = await startController(procs, python, zController);
await startBridge(procs, bin, ["--bind", `127.0.0.1:${httpPort}`, "--static", staticDir, "--token", token,
  "--viser-client", client, "--listen", `tcp/127.0.0.1:${zBridge}`, "--connect", `tcp/127.0.0.1:${zController}`],
  `http://127.0.0.1:${httpPort}/viser/`);
start(bin, ["camera", cloud, "--rate", "2", "--connect", `tcp/127.0.0.1:${zBridge}`]).stdout.resume();

/** Pixels of the 3D view in `png` (a page screenshot) that pass `test(r, g, b)`, counted in the page:
 * left of the control panel, below the notification, above the orientation gizmo. */
async function countPixels(page, png, test) {
  return page.evaluate(async ({ b64, test }) => {
    const pass = new Function("r", "g", "b", `return ${test};`);
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = new OffscreenCanvas(img.width, img.height);
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, img.width, img.height).data;
    let n = 0;
    for (let y = 160; y < img.height - 70; y++) {
      for (let x = 0; x < Math.min(img.width, 850); x++) {
        const i = 4 * (y * img.width + x);
        if (pass(d[i], d[i + 1], d[i + 2])) n++;
      }
    }
    return n;
  }, { b64: png.toString("base64"), test });
}
// Green: the selected gripper ([40, 200, 60], drawn lighter by the client) — though heat near 0.6
// is green too, so this alone does not tell the gripper from the heatmap.
const GREENISH = "g > r + 40 && g > b + 40";
// The heat map's cool half (dark blue [40, 40, 120] at 0, cyan [40, 140, 200] at 0.3, towards
// green at 0.55): hues from cyan to blue, which neither the grey camera cloud nor the grippers
// (orange to pale, and green) have. A heatmap over an object has some of it unless every point is
// above about 0.45.
const HEAT_COOL = "b > r + 50 && b + 15 > g";

const browser = await launchChromium(["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]);
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  const ws = `ws://127.0.0.1:${httpPort}/viser?token=${token}`;
  await page.goto(`http://127.0.0.1:${httpPort}/viser/?websocket=${encodeURIComponent(ws)}`);
  const status = () => page.evaluate(() => document.body.innerText.replace(/\s+/g, " "));
  await page.waitForSelector("#tograsp-detect", { timeout: 60000 }).catch(async () => fail(`no control panel: ${await status()}`));
  await page.waitForFunction(() => /camera \S+: \d+ clouds/.test(document.body.innerText), null, { timeout: 60000 })
    .catch(async () => fail(`no camera status: ${await status()}`));
  console.log("ok: the viser client connected and shows the panel and the camera status");
  await sleep(1500);
  const before = await page.screenshot();

  // Choose the task (a Mantine select: open it, pick the option), then detect.
  if (task !== "grasp") {
    await page.click("#tograsp-task");
    await page.getByRole("option", { name: task, exact: true }).click();
  }
  // One camera roll (a Mantine number input, whose changes the client sends at once): the
  // detection must say it used it.
  await page.fill("#tograsp-rolls", "1");
  await page.keyboard.press("Tab");
  await sleep(500);
  await page.click("#tograsp-detect");
  await page.waitForFunction((t) => new RegExp(`detection \\d+ for ${t}: \\d+ grasps`).test(document.body.innerText), task, { timeout: 180000 })
    .catch(async () => fail(`no detection: ${await status()}`));
  const detection = (await status()).match(/detection \d+ for \w+: .*?heat [0-9.]+–[0-9.]+/)?.[0];
  if (!detection?.includes("1 camera roll,")) fail(`the detection did not use the 1 camera roll set in the panel: ${detection}`);
  if (!/of \d+ candidates, \d+ closed on nothing and \d+ collided/.test(detection)) fail(`the detection does not say what the geometric checks dropped: ${detection}`);
  console.log(`ok: ${detection}`);
  await page.waitForFunction(() => !document.getElementById("tograsp-send")?.disabled, null, { timeout: 10000 })
    .catch(async () => fail(`send stays disabled: ${await status()}`));
  await sleep(1500);
  const after = await page.screenshot();
  // Before: the grey camera cloud. After: the sampled points in heat colours and the selected
  // gripper drawn thick in green.
  const green = [await countPixels(page, before, GREENISH), await countPixels(page, after, GREENISH)];
  const heat = [await countPixels(page, before, HEAT_COOL), await countPixels(page, after, HEAT_COOL)];
  if (green[1] < 100 || green[0] > 20) fail(`the selected grasp is not drawn: green pixels ${green[0]} → ${green[1]}`);
  if (heat[1] < 2000 || heat[0] > 20) fail(`the heatmap is not drawn: cool heat pixels ${heat[0]} → ${heat[1]}`);
  console.log(`ok: the scene shows the heatmap (${heat[1]} pixels) and the selected grasp (${green[1]} pixels; ${heat[0]} and ${green[0]} before detection)`);

  await page.click("#tograsp-send");
  await page.waitForFunction(() => /controller accepted/.test(document.body.innerText), null, { timeout: 30000 })
    .catch(async () => fail(`no acknowledgement: ${await status()}`));
  for (let i = 0; i < 100 && !events.some((e) => e.event === "pose"); i++) await sleep(100);
  await sleep(500);
  const poses = events.filter((e) => e.event === "pose");
  const details = events.filter((e) => e.event === "detail");
  if (poses.length !== 1 || details.length !== 1 || !details[0].detail.id.startsWith("viser-")) {
    fail(`the controller got ${poses.length} poses and details ${JSON.stringify(details.map((d) => d.detail.id))}; page: ${await status()}; controller: ${JSON.stringify(events.map((e) => e.event))}`);
  }
  if (!poses[0].attachment_ok || poses[0].frame_id !== "camera_depth_optical_frame") fail(`pose: ${JSON.stringify(poses[0])}`);
  console.log(`ok: the controller got ${details[0].detail.id} (${details[0].detail.task}) once in ${poses[0].frame_id} at ${poses[0].position.map((v) => v.toFixed(3))}`);
  // Baseline1's VAE from the generator dropdown: with grasps on screen, choosing it detects again.
  await page.click("#tograsp-generator");
  await page.getByRole("option", { name: "vae", exact: true }).click();
  await page.waitForFunction(() => /detection \d+ for \w+: \d+ grasps \(\w+ ranking( with S_V \w+)?, proposed by the VAE\)/.test(document.body.innerText), null, { timeout: 180000 })
    .catch(async () => fail(`no VAE detection after choosing it: ${await status()}`));
  console.log(`ok: ${(await status()).match(/detection \d+ for \w+: [^;]*proposed by the VAE[^;]*/)?.[0]}`);
  // What S_V measures, from its dropdown: the next detection ranks with the heat held.
  await page.click("#tograsp-visual-score");
  await page.getByRole("option", { name: "held", exact: true }).click();
  // "Isolate the object" (a Mantine checkbox): with grasps on screen, ticking it detects again.
  await page.getByLabel("Isolate the object").check();
  await page.waitForFunction(() => /isolated the object: kept [\d,]+ of [\d,]+ points/.test(document.body.innerText), null, { timeout: 180000 })
    .catch(async () => fail(`no isolated detection after ticking the box: ${await status()}`));
  if (!/fine ranking with S_V held, proposed by the \w+\) on \d+ points; isolated the object/.test(await status())) fail(`the isolated detection did not rank with the heat held: ${await status()}`);
  console.log(`ok: ${(await status()).match(/isolated the object: [^;]*/)?.[0]}, ranked with S_V held`);
  mkdirSync(dirname(resolve(shot)), { recursive: true });
  await page.screenshot({ path: shot });
  console.log(`ok: screenshot ${shot}`);
  // A task a mug does not afford, from the task dropdown: detected again, and the status warns.
  if (/warning/.test(await status())) fail(`a warning for ${task}: ${await status()}`);
  await page.click("#tograsp-task");
  await page.getByRole("option", { name: "cut", exact: true }).click();
  await page.waitForFunction(() => /detection \d+ for cut: /.test(document.body.innerText), null, { timeout: 180000 })
    .catch(async () => fail(`no detection for cut after choosing it: ${await status()}`));
  if (!/warning: the heatmap shows little of cut on this cloud \(presence 0\.\d\d, below 0\.3\): the object, or this view of it, may not afford cut/.test(await status())) fail(`no warning for cut on a mug: ${await status()}`);
  console.log(`ok: ${(await status()).match(/warning: [^;]*/)?.[0]}`);
  if (errors.length) fail(`page errors: ${errors.join("; ")}`);
} finally {
  await browser.close();
  cleanup();
}
