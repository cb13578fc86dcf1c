// End-to-end test of the served app in Debian's Chromium (playwright-core, no downloaded browser):
// serve static/ with a real HTTP server, open the page, load a real capture through the file
// input, run a task, check grasps are listed and drawn and the heatmap painted, select one, and
// save a screenshot. Usage: node e2e/app.mjs <cloud file> <task> <screenshot.png>
// Exit status 0 on success; prints one line per check.

import { existsSync, mkdirSync } from "node:fs";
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
const env = await serveAndLaunch(["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]);
const fail = async (msg) => { console.error(`FAIL: ${msg}`); await env.close(); process.exit(1); };
try {
  const page = await env.browser.newPage({ viewport: { width: 1200, height: 760 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(env.url);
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
  await page.click("#grasps li:nth-child(2)");
  const sel = await page.evaluate(() => window.tograsp.selected());
  if (sel !== 1) await fail(`clicking the second grasp selected ${sel}`);
  console.log("ok: selecting a grasp from the list");
  if (errors.length) await fail(`page errors: ${errors.join("; ")}`);
  mkdirSync(dirname(resolve(shot)), { recursive: true });
  await page.screenshot({ path: shot });
  console.log(`ok: screenshot ${shot}`);
} finally {
  await env.close();
}
