// The protocol of `radiosity serve` (version 1, docs/viewer.md): types and HTTP helpers.

export type Vec3 = [number, number, number];
export type ToneMapping = "clamp" | "reinhard" | "aces";
export type ProfileKind = "revolution" | "extrusion" | "sweep";

export interface MaterialInfo {
  name: string;
  reflectance: number[];
  emission: number[];
}

export interface SceneInfo {
  name: string;
  generation: number;
  bands: number;
  camera: { eye: Vec3; look_at: Vec3; up: Vec3; fov_y_deg: number; width: number; height: number };
  render: { exposure: number; tone_mapping: ToneMapping };
  materials: MaterialInfo[];
  bounds: { min: Vec3; max: Vec3 };
  elements: number;
  profile: { kind: ProfileKind; points: [number, number][] } | null;
  error: { message: string; hint: string } | null;
}

export interface MeshInfo {
  generation: number;
  positions: number[];
  indices: number[];
  wire: number[];
}

export interface FrameMessage {
  type: "frame";
  generation: number;
  iteration: number;
  elapsed: number;
  unshot: number;
  converged: boolean;
  max_radiosity: number;
  radiance: number[];
}

export type ServerMessage =
  | FrameMessage
  | { type: "generation"; generation: number }
  | { type: "error"; message: string; hint: string }
  | { type: "status"; text: string };

export interface MaterialEdit {
  name: string;
  reflectance?: number[] | number;
  emission?: number[] | number;
}

export interface ProfileEdit {
  kind: ProfileKind;
  points: [number, number][];
}

export interface ProfileFit {
  curve: [number, number][];
  rms: number;
  max: number;
  control_points: number;
  generation: number;
}

/** An answer that was not 2xx, with the server's `{"error", "hint"}` when it sent one. */
export class ApiError extends Error {
  constructor(
    readonly status: number,
    message: string,
    readonly hint: string,
  ) {
    super(message);
  }
}

async function answer<T>(res: Response): Promise<T> {
  const text = await res.text();
  let body: unknown = undefined;
  try {
    body = text ? JSON.parse(text) : undefined;
  } catch {
    body = undefined;
  }
  if (!res.ok) {
    const b = (body ?? {}) as { error?: string; hint?: string };
    throw new ApiError(res.status, b.error ?? `${res.status} ${res.statusText || "error"}`, b.hint ?? "");
  }
  return body as T;
}

export async function getJson<T>(path: string): Promise<T> {
  return answer<T>(await fetch(path, { cache: "no-store" }));
}

export async function sendJson<T>(method: "POST" | "DELETE", path: string, body?: unknown): Promise<T> {
  const init: RequestInit = { method, cache: "no-store" };
  if (body !== undefined) {
    init.headers = { "Content-Type": "application/json" };
    init.body = JSON.stringify(body);
  }
  return answer<T>(await fetch(path, init));
}

export const api = {
  scene: () => getJson<SceneInfo>("api/scene"),
  mesh: () => getJson<MeshInfo>("api/mesh"),
  frame: () => getJson<FrameMessage>("api/frame"),
  material: (edit: MaterialEdit) => sendJson<{ ok: boolean }>("POST", "api/material", edit),
  profile: (edit: ProfileEdit) => sendJson<ProfileFit>("POST", "api/profile", edit),
  removeProfile: () => sendJson<{ ok: boolean }>("DELETE", "api/profile"),
};

/** URL of the baked GLB at the given exposure and tone mapping. */
export function bakedGlbUrl(exposure: number, tone: ToneMapping): string {
  return `api/baked.glb?exposure=${encodeURIComponent(exposure.toFixed(2))}&tone=${tone}`;
}

/** A camera for the server's renderer (the image download). */
export interface ImageCamera {
  eye: Vec3;
  look_at: Vec3;
  up: Vec3;
  fov: number;
  width: number;
  height: number;
}

/** The current light rendered by the core from `camera` (GET /api/image.png). */
export function imageUrl(camera: ImageCamera, exposure: number, tone: ToneMapping): string {
  const v = (p: Vec3) => p.map((x) => x.toPrecision(9)).join(",");
  const q = new URLSearchParams({
    eye: v(camera.eye),
    look_at: v(camera.look_at),
    up: v(camera.up),
    fov: camera.fov.toPrecision(9),
    width: String(camera.width),
    height: String(camera.height),
    exposure: exposure.toFixed(2),
    tone,
  });
  return `api/image.png?${q.toString()}`;
}

/** ws(s)://host/api/live, next to the page. */
export function liveUrl(): string {
  const u = new URL("api/live", window.location.href);
  u.protocol = u.protocol === "https:" ? "wss:" : "ws:";
  u.search = "";
  u.hash = "";
  return u.toString();
}
