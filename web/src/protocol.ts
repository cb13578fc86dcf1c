// The messages between the page and the detection worker (src/worker.ts).

/** The JSON a detection returns (tograsp-core api::DetectResponse). */
export interface DetectResponse {
  grasps: { schema: string; grasps: GraspRecord[] };
  parts: { coarse: number; visual: number | null }[];
  ranking: "fine" | "coarse";
  /** What the fine ranking's S_V measured: the paper's distance to the hottest points, or the heat held; null for S_C alone. */
  visual_score: "nearest" | "held" | null;
  /** The network that proposed the candidates. */
  generator: "ien" | "vae";
  /** `ien_ms` is the generator's time, the IEN's or the VAE's. */
  timings: { fps_ms: number; ien_ms: number; evaluator_ms: number; affordance_ms: number; ranking_ms: number };
  /** The coarse candidates, how many the request's approach cone dropped ("approach"; 0 without
   * one), how many the geometric checks dropped (closing on nothing, colliding), how many they
   * kept for the evaluator, how many of those the fine ranking left out for scoring below its S_C
   * threshold, and the counts in words ("256 candidates, 104 closed on nothing and 90 collided;
   * 12 scored below the S_C threshold"). */
  candidates: {
    proposed: number;
    off_approach: number;
    empty: number;
    colliding: number;
    kept: number;
    below_threshold: number;
    text: string;
  };
  input_points: number;
  dropped_points: number;
  decimated: boolean;
  /** What isolating the object did, when the request asked for it ("isolate"): the points kept
   * (the networks saw only these), the planes taken away, the clusters, and it all in words. */
  isolation: {
    kept: number;
    input: number;
    outside: number;
    planes: { normal: [number, number, number]; offset: number; points: number }[];
    clusters: number;
    stray: number;
    ms: number;
    text: string;
  } | null;
  /** The stray clusters left out of a cloud of one object (small clumps apart from it: flying
   * pixels, specks of the background), when there were any; null with "isolate" or
   * "keep_strays". */
  strays: { dropped: number; clusters: number; text: string } | null;
  /** The heatmap's reading of which tasks the cloud affords: each task's presence (the mean heat
   * of its 100 hottest points, in the heatmap's task order), whether the detected task's is below
   * the threshold, and then the warning in words; null without an affordance network. */
  presence: { values: number[]; absent: boolean; text: string | null } | null;
  backend: string;
}

/** One grasp (tograsp.grasps/v1). */
export interface GraspRecord {
  id: string;
  position: [number, number, number];
  orientation_xyzw: [number, number, number, number];
  width: number;
  score: number;
  task: string;
}

/** Which backend the worker loads the networks on: WebGPU when the browser gives an adapter
 * (`auto`), or one of them by name (`?backend=flex` / `?backend=webgpu` in the page URL). */
export type BackendChoice = "auto" | "webgpu" | "flex";

export type ToWorker =
  | { type: "init"; ien: ArrayBuffer; evaluator: ArrayBuffer; affordance: ArrayBuffer | null; backend: BackendChoice }
  /** Baseline1's VAE, fetched the first time a detection asks for it: the networks load again with it. */
  | { type: "vae"; id: number; cvae: ArrayBuffer }
  /** A cloud file's bytes, its coordinates in `units` (`m`, `cm`, `mm`): the points come back in metres. */
  | { type: "parse"; id: number; bytes: ArrayBuffer; name: string; units: string }
  | { type: "detect"; id: number; points: Float32Array; request: string };

export type FromWorker =
  | { type: "ready"; hasAffordance: boolean; generators: string[]; tasks: string[]; wireframe: number[]; backend: string }
  | { type: "vae"; id: number; generators: string[]; backend: string }
  | { type: "cloud"; id: number; points: Float32Array; format: string; dropped: number; total: number; decimated: boolean; units: string; unitsHint?: string; unitsFitting: string[]; tooSmall?: string }
  | { type: "detection"; id: number; response: DetectResponse; sampled: Float32Array; heat: Float32Array; ms: number }
  | { type: "error"; id: number; message: string };
