// What the browser scripts share: serve static/ with a real HTTP server (python3 http.server) on
// a free 127.0.0.1 port, launch Debian's Chromium through playwright-core, and start the bridge
// and the independent Python controller.

import { chromium } from "playwright-core";
import { spawn } from "node:child_process";
import { createServer } from "node:net";
import { resolve } from "node:path";
import { createInterface } from "node:readline";

/** The served tree: the app at /app/, the weights at /models/. */
export const staticDir = resolve(import.meta.dirname, "../../static");

/** A TCP port on 127.0.0.1 that was free a moment ago. */
export function freePort() {
  return new Promise((ok) => {
    const s = createServer().listen(0, "127.0.0.1", () => { const p = s.address().port; s.close(() => ok(p)); });
  });
}

/** Debian's Chromium through playwright-core, with extra `args`. */
export function launchChromium(args = []) {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    args: ["--no-sandbox", "--disable-dev-shm-usage", ...args],
  });
}

/** Start the server and the browser; `close()` stops both. */
export async function serveAndLaunch(args = []) {
  const port = await freePort();
  const server = spawn("python3", ["-m", "http.server", String(port), "--bind", "127.0.0.1", "--directory", staticDir], { stdio: "ignore" });
  for (let i = 0; i < 50; i++) {
    try { await fetch(`http://127.0.0.1:${port}/app/`); break; } catch { await new Promise((r) => setTimeout(r, 100)); }
  }
  const browser = await launchChromium(args);
  return {
    url: `http://127.0.0.1:${port}/app/`,
    browser,
    close: async () => { server.kill(); await browser.close(); },
  };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** The child processes of one test: `start` spawns (stdout piped), `fail` stops them all and exits. */
export function processes() {
  const children = [];
  const cleanup = () => children.forEach((c) => c.kill());
  return {
    start(cmd, args) {
      const c = spawn(cmd, args, { stdio: ["pipe", "pipe", "inherit"] });
      children.push(c);
      return c;
    },
    cleanup,
    fail(msg) { console.error(`FAIL: ${msg}`); cleanup(); process.exit(1); },
  };
}

/** The independent Python controller (tests/peers/zenoh_peer.py) listening on `port`; its JSON
 * events collect in the returned array. */
export async function startController(procs, python, port) {
  const events = [];
  const peer = resolve(import.meta.dirname, "../../tests/peers/zenoh_peer.py");
  const c = procs.start(python, [peer, "controller", `tcp/127.0.0.1:${port}`, "--listen"]);
  createInterface({ input: c.stdout }).on("line", (l) => {
    try { events.push(JSON.parse(l)); } catch { console.error(`controller (not JSON): ${l.slice(0, 300)}`); }
  });
  for (let i = 0; i < 100 && !events.some((e) => e.event === "ready"); i++) await sleep(100);
  if (!events.some((e) => e.event === "ready")) procs.fail("the controller never got ready");
  return events;
}

/** `tograsp-bridge serve` with `args`, once `url` answers. */
export async function startBridge(procs, bin, args, url) {
  const b = procs.start(bin, ["serve", ...args]);
  b.stdout.resume();
  for (let i = 0; i < 100; i++) {
    try { await fetch(url); return b; } catch { await sleep(100); }
  }
  procs.fail("the bridge did not serve");
}
