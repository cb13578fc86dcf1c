// What the browser scripts share: serve static/ with a real HTTP server (python3 http.server) on
// a free 127.0.0.1 port and launch Debian's Chromium through playwright-core.

import { chromium } from "playwright-core";
import { spawn } from "node:child_process";
import { createServer } from "node:net";
import { resolve } from "node:path";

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
