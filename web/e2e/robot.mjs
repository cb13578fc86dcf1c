// End-to-end test of the whole loop on one machine, in Debian's Chromium: tograsp-bridge serves
// the app; an independent Python controller (eclipse-zenoh + rosbags, tests/peers/zenoh_peer.py)
// listens on Zenoh; the bridge's demo camera streams a real capture as PointCloud2. The page must
// show the camera cloud, run a task, send the selected grasp, and show the controller's
// acknowledgement; the controller must have received that grasp once, in the camera's frame. Then
// the bridge is killed and restarted: the page reconnects, and a grasp sent while it was down is
// delivered when it is back.
// Usage: node e2e/robot.mjs <tograsp-bridge binary> <python> <cloud file> <task> <screenshot.png>

import { mkdirSync } from "node:fs";
import { dirname, resolve } from "node:path";
import { freePort, launchChromium, processes, sleep, startBridge as serve, startController, staticDir } from "./serve.mjs";

const [bin, python, cloud, task = "grasp", shot = "../out/e2e/robot.png"] = process.argv.slice(2);
const [httpPort, zBridge, zController] = [await freePort(), await freePort(), await freePort()];
const token = "e2e-token-" + Math.random().toString(36).slice(2);
const procs = processes();
const { start, cleanup, fail } = procs;

// The controller: JSON lines on stdout.
const events = await startController(procs, python, zController);

const startBridge = () => serve(procs, bin, ["--bind", `127.0.0.1:${httpPort}`, "--static", staticDir, "--token", token,
  "--listen", `tcp/127.0.0.1:${zBridge}`, "--connect", `tcp/127.0.0.1:${zController}`], `http://127.0.0.1:${httpPort}/app/`);
let bridge = await startBridge();
const camera = start(bin, ["camera", cloud, "--rate", "2", "--connect", `tcp/127.0.0.1:${zBridge}`]);
camera.stdout.resume();

const browser = await launchChromium(["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]);
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 760 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${httpPort}/app/?token=${token}`);
  await page.waitForFunction(() => window.tograsp.bridge().canSend && window.tograsp.bridge().cameraClouds > 0 && !document.getElementById("run").disabled, null, { timeout: 90000 })
    .catch(async () => fail(`no camera cloud: ${await page.textContent("#status")} / ${await page.textContent("#bridge")}`));
  console.log(`ok: ${await page.textContent("#bridge")}; ${await page.textContent("#status")}`);
  await page.selectOption("#task", task);
  await page.click("#run");
  await page.waitForFunction(() => window.tograsp.listed() > 0 || document.getElementById("status").className === "error", null, { timeout: 120000 });
  const listed = await page.evaluate(() => window.tograsp.listed());
  if (listed === 0) fail(`no grasps: ${await page.textContent("#status")}`);
  console.log(`ok: ${listed} grasps on the camera cloud`);
  await page.click("#grasps li:nth-child(1)");
  await page.click("#send");
  await page.waitForFunction(() => window.tograsp.delivery()?.status === "accepted", null, { timeout: 30000 })
    .catch(async () => fail(`no acknowledgement: ${await page.textContent("#delivery")}`));
  const d = await page.evaluate(() => window.tograsp.delivery());
  console.log(`ok: ${await page.textContent("#delivery")}`);
  // The pose may be decoded a moment after the acknowledgement went out: wait for it, then a little
  // longer for any duplicate.
  for (let i = 0; i < 100 && !events.some((e) => e.event === "pose"); i++) await sleep(100);
  await sleep(500);
  const poses = events.filter((e) => e.event === "pose");
  const details = events.filter((e) => e.event === "detail" && e.detail.id === d.id);
  if (details.length !== 1 || poses.length !== 1) fail(`the controller got ${poses.length} poses and ${details.length} details for ${d.id}`);
  if (!poses[0].attachment_ok || poses[0].frame_id !== "camera_depth_optical_frame") fail(`pose: ${JSON.stringify(poses[0])}`);
  console.log(`ok: the controller got ${d.id} once in ${poses[0].frame_id} at ${poses[0].position.map((v) => v.toFixed(3))}`);
  mkdirSync(dirname(resolve(shot)), { recursive: true });
  await page.screenshot({ path: shot });
  console.log(`ok: screenshot ${shot}`);

  // The bridge goes away: the page says so; a grasp sent meanwhile waits and is delivered after.
  bridge.kill();
  await page.waitForFunction(() => !window.tograsp.bridge().connected, null, { timeout: 15000 })
    .catch(() => fail("the page did not notice the lost bridge"));
  console.log(`ok: ${await page.textContent("#bridge")}`);
  await page.click("#grasps li:nth-child(2)");
  await page.click("#send");
  console.log(`ok: ${await page.textContent("#delivery")}`);
  bridge = await startBridge();
  await page.waitForFunction((first) => { const x = window.tograsp.delivery(); return x && x.id !== first && x.status === "accepted"; }, d.id, { timeout: 60000 })
    .catch(async () => fail(`the queued grasp was not delivered: ${await page.textContent("#delivery")} / ${await page.textContent("#bridge")}`));
  console.log(`ok: reconnected; ${await page.textContent("#delivery")}`);
  if (errors.length) fail(`page errors: ${errors.join("; ")}`);
} finally {
  await browser.close();
  cleanup();
}
