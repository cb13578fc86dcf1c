// The link to tograsp-bridge's websocket (tograsp.ws/v1, bridge/src/ws_protocol.rs): camera clouds
// in as binary frames, grasps out with the controller's acknowledgement. Reconnects on its own
// (1 s, doubling to 10 s); a grasp sent while the link is down waits and goes out, with the same
// id, when it is back, so a selection is never lost.

import type { GraspRecord } from "./protocol";

/** A camera cloud as the bridge relays it. */
export interface CameraCloud {
  frame_id: string;
  stamp_ns: number;
  points: Float32Array;
  decimated_from: number;
  seq: number;
}

/** The controller's answer to a send. */
export interface Delivery {
  id: string;
  status: "accepted" | "rejected" | "unanswered";
  attempts: number;
  message: string;
}

/** A grasp on its way: what the bridge's `send` message carries. */
export interface Outgoing {
  grasp: GraspRecord & { id: string };
  frame_id: string;
  stamp_ns: number;
}

export interface BridgeEvents {
  state(connected: boolean, canSend: boolean, text: string): void;
  cloud(c: CameraCloud): void;
  delivery(d: Delivery): void;
  error(message: string): void;
}

export function decodeCloud(buf: ArrayBuffer): CameraCloud {
  const view = new DataView(buf);
  const n = view.getUint32(0, true);
  const meta = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const start = 4 + n + ((4 - (n % 4)) % 4);
  if (meta.type !== "cloud" || start + meta.points * 12 > buf.byteLength) throw new Error("bad cloud frame");
  const points = new Float32Array(buf.slice(start, start + meta.points * 12));
  return { frame_id: meta.frame_id, stamp_ns: meta.stamp_ns, points, decimated_from: meta.decimated_from, seq: meta.seq };
}

export class BridgeLink {
  private ws: WebSocket | null = null;
  private backoff = 1000;
  private queue: Outgoing[] = [];
  canSend = false;
  connected = false;
  /** Whether this page was ever allowed to send (grasps sent while the link is down then queue). */
  everCanSend = false;

  constructor(private url: string, private on: BridgeEvents) {
    this.open();
  }

  private open() {
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onopen = () => {
      this.connected = true;
      this.backoff = 1000;
    };
    ws.onmessage = (ev) => {
      if (ev.data instanceof ArrayBuffer) {
        try {
          this.on.cloud(decodeCloud(ev.data));
        } catch (e) {
          this.on.error(`camera cloud: ${(e as Error).message}`);
        }
        return;
      }
      const m = JSON.parse(String(ev.data));
      if (m.type === "welcome") {
        this.canSend = m.can_send;
        this.everCanSend ||= m.can_send;
        this.on.state(true, m.can_send, `bridge connected · camera ${m.camera}${m.can_send ? "" : " · watch only (no token)"}`);
        // Grasps chosen while the link was down go out now, with their ids.
        const waiting = this.queue.splice(0);
        waiting.forEach((g) => this.send(g));
      } else if (m.type === "delivery") this.on.delivery(m as Delivery);
      else if (m.type === "error") this.on.error(m.message);
    };
    ws.onclose = () => {
      const was = this.connected;
      this.connected = false;
      this.canSend = false;
      this.on.state(false, false, `${was ? "bridge connection lost" : "bridge unreachable"}: reconnecting in ${this.backoff / 1000} s`);
      setTimeout(() => this.open(), this.backoff);
      this.backoff = Math.min(10000, this.backoff * 2);
    };
  }

  /** Send a grasp; queued until the link is up. Returns whether it went out now. */
  send(g: Outgoing): boolean {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) {
      this.ws.send(JSON.stringify({ type: "send", ...g }));
      return true;
    }
    if (!this.queue.some((q) => q.grasp.id === g.grasp.id)) this.queue.push(g);
    return false;
  }
}

/** The bridge's websocket URL for this page, or null when the page was not opened for a bridge. */
export function bridgeUrl(loc: Location): string | null {
  const q = new URLSearchParams(loc.search);
  const explicit = q.get("bridge");
  const token = q.get("token");
  if (!explicit && token === null) return null;
  const base = explicit && explicit !== "1" ? explicit : `${loc.protocol === "https:" ? "wss" : "ws"}://${loc.host}/ws`;
  return token ? `${base}${base.includes("?") ? "&" : "?"}token=${encodeURIComponent(token)}` : base;
}
