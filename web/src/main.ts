// The page of `radiosity serve`: fetches the scene and mesh, follows the live solution over the
// WebSocket and wires the controls (docs/viewer.md).

import "./style.css";
import { ApiError, api, bakedGlbUrl, imageUrl, liveUrl, type FrameMessage, type SceneInfo, type ServerMessage, type ToneMapping } from "./api";
import { ConvergenceChart } from "./chart";
import { Legend, formatValue } from "./legend";
import { Live } from "./live";
import { MaterialPanel } from "./materials";
import { ProfileEditor } from "./profile";
import { View, type FalseColour } from "./view";

/** What tests read (`window.radiosityViewer`). */
interface ViewerState {
  generation: number;
  converged: boolean;
  /** Frames applied to the current mesh. */
  frames: number;
  iteration: number;
  unshot: number;
  /** Extra, for tests and debugging: times the canvas was drawn, and the connection. */
  drawn: number;
  connected: boolean;
  /** Whether samples are averaged in linear radiance before tone mapping (as the CLI does). */
  linearResolve: boolean;
}

declare global {
  interface Window {
    radiosityViewer: ViewerState;
  }
}

const state: ViewerState = {
  generation: -1,
  converged: false,
  frames: 0,
  iteration: 0,
  unshot: 1,
  drawn: 0,
  connected: false,
  linearResolve: false,
};
window.radiosityViewer = state;

/** What the banner shows: a scene error goes once a reload succeeds; others stay until closed. */
let bannerKind: "scene" | "other" | null = null;

const params = new URLSearchParams(window.location.search);
const showUi = params.get("ui") !== "0";
if (!showUi) document.body.classList.add("no-ui");

function $(id: string): HTMLElement {
  const e = document.getElementById(id);
  if (!e) throw new Error(`#${id} missing from index.html`);
  return e;
}
const $input = (id: string) => $(id) as HTMLInputElement;
const $select = (id: string) => $(id) as HTMLSelectElement;

// Step: view
const canvas = $("view") as HTMLCanvasElement;
let view: View;
try {
  // ?resolve=0: tone map in the mesh shader and let the canvas's MSAA average (for comparison)
  view = new View(canvas, { linearResolve: params.get("resolve") !== "0" });
} catch (err) {
  showBanner("WebGL is not available", `${String(err)} — try another browser or enable hardware acceleration`);
  throw err;
}
Object.defineProperty(state, "drawn", { get: () => view.drawn, enumerable: true });
state.linearResolve = view.linearResolve;
window.addEventListener("resize", () => {
  view.resize();
  chart.draw();
});

const chart = new ConvergenceChart($("chart") as HTMLCanvasElement);
const legend = new Legend($("legend"));
const materials = new MaterialPanel($("materials"));
const profile = new ProfileEditor({
  fitted: (fit) => setStatus(`profile fitted (rms ${fit.rms.toPrecision(2)}), re-meshing for generation ${fit.generation}…`),
  removed: () => setStatus("profile surface removed, re-meshing…"),
});
$("profile").append(profile.root);

// Step: display settings
let exposure = 0;
let tone: ToneMapping = "clamp";
let falseColour: FalseColour = "off";
let falseScale: "linear" | "log" = "log";
let maxB = 1;
let wireframe = false;

function applyDisplay(): void {
  view.setExposure(exposure);
  view.setTone(tone);
  view.setFalseColour(falseColour, maxB);
  legend.update(falseColour, maxB);
  $("exposure-value").textContent = `${exposure >= 0 ? "+" : ""}${exposure.toFixed(1)}`;
  ($("download-glb") as HTMLAnchorElement).href = bakedGlbUrl(exposure, tone);
  $input("wireframe").checked = wireframe;
  $input("false-colour").checked = falseColour !== "off";
  $select("false-scale").value = falseScale;
  $select("tone").value = tone;
  $input("exposure").value = String(exposure);
}

$input("exposure").addEventListener("input", () => {
  exposure = Number($input("exposure").value);
  applyDisplay();
});
$select("tone").addEventListener("change", () => {
  tone = $select("tone").value as ToneMapping;
  applyDisplay();
});
function setWireframe(on: boolean): void {
  wireframe = on;
  view.setWireframe(on);
  applyDisplay();
}
function setFalseColour(on: boolean): void {
  falseColour = on ? falseScale : "off";
  applyDisplay();
}
$input("wireframe").addEventListener("change", () => setWireframe($input("wireframe").checked));
$input("false-colour").addEventListener("change", () => setFalseColour($input("false-colour").checked));
$select("false-scale").addEventListener("change", () => {
  falseScale = $select("false-scale").value as "linear" | "log";
  if (falseColour !== "off") falseColour = falseScale;
  applyDisplay();
});
$("reset-view").addEventListener("click", () => view.resetView());
$("download-png").addEventListener("click", () => void downloadPng());
$("panel-toggle").addEventListener("click", () => {
  document.body.classList.toggle("panel-collapsed");
  $("panel-toggle").setAttribute("aria-expanded", String(!document.body.classList.contains("panel-collapsed")));
});
$("banner-close").addEventListener("click", () => hideBanner());

window.addEventListener("keydown", (e) => {
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  const t = e.target as HTMLElement | null;
  if (t && (t.tagName === "INPUT" || t.tagName === "SELECT" || t.tagName === "TEXTAREA" || t.isContentEditable)) {
    if (!(t instanceof HTMLInputElement && (t.type === "checkbox" || t.type === "range"))) return;
  }
  const k = e.key.toLowerCase();
  if (k === "w") setWireframe(!wireframe);
  else if (k === "f") setFalseColour(falseColour === "off");
  else if (k === "r") view.resetView();
  else return;
  e.preventDefault();
});

/** Downloads the current light as the core renders it from the view's camera (the image
 *  `radiosity render` makes: direct light per pixel by default); the page's own view
 *  interpolates the elements' colours instead. */
async function downloadPng(): Promise<void> {
  const button = $("download-png") as HTMLButtonElement;
  button.disabled = true;
  setStatus("rendering the image…");
  try {
    const res = await fetch(imageUrl(view.imageCamera(4096), exposure, tone));
    if (!res.ok) {
      const body = (await res.json().catch(() => ({}))) as { error?: string; hint?: string };
      showBanner(`image: ${body.error ?? res.statusText}`, body.hint ?? "");
      return;
    }
    const url = URL.createObjectURL(await res.blob());
    const a = document.createElement("a");
    a.href = url;
    a.download = "radiosity.png";
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10_000);
    setStatus("image downloaded");
  } catch (e) {
    showBanner(`image: ${String(e)}`, "check that radiosity serve is still running");
  } finally {
    button.disabled = false;
  }
}

// Step: messages and status
let connectionText = "connecting…";
let statusText = "";

let statusTimer: number | undefined;
/** A passing message in the status line (it goes after 8 s). */
function setStatus(text: string): void {
  statusText = text;
  window.clearTimeout(statusTimer);
  statusTimer = window.setTimeout(() => {
    statusText = "";
    renderStatus();
  }, 8000);
  renderStatus();
}

function renderStatus(): void {
  const parts = [connectionText];
  if (state.generation >= 0) {
    const solve = state.converged ? "converged" : "solving";
    parts.push(`${solve} · ${state.iteration} shots · unshot ${state.unshot.toExponential(2)}`);
  }
  if (statusText) parts.push(statusText);
  $("status").textContent = parts.join("  ·  ");
  $("status").classList.toggle("converged", state.converged);
}

function showBanner(message: string, hint: string, kind: "scene" | "other" = "other"): void {
  const b = document.getElementById("banner");
  if (!b) return;
  bannerKind = kind;
  ($("banner-message") as HTMLElement).textContent = message;
  ($("banner-hint") as HTMLElement).textContent = hint;
  b.hidden = false;
}

function hideBanner(): void {
  const b = document.getElementById("banner");
  if (b) b.hidden = true;
  bannerKind = null;
}

// Step: scene, mesh and frames of the current generation
let meshGeneration = -1;
let loading = false;
let reloadWanted = false;
/** The newest frame the socket brought, whatever mesh the page holds (the socket brings frames
 *  in order). Each freshly loaded mesh starts black and gets this one: frames applied while the
 *  mesh was being fetched went to the mesh it replaces. */
let latest: FrameMessage | null = null;
/** Frames the socket brought: an HTTP answer is only used when none came while it was asked. */
let received = 0;
let lastIteration = -1;
let scene: SceneInfo | null = null;

async function load(): Promise<void> {
  if (loading) {
    reloadWanted = true;
    return;
  }
  loading = true;
  try {
    for (let attempt = 0; ; attempt++) {
      reloadWanted = false;
      const [s, mesh] = await Promise.all([api.scene(), api.mesh()]);
      if (s.generation !== mesh.generation && attempt < 5) continue; // changed between the two
      const firstScene = scene === null;
      scene = s;
      if (firstScene) {
        exposure = Math.min(6, Math.max(-6, s.render.exposure));
        tone = s.render.tone_mapping;
      }
      view.setScene(s, firstScene);
      view.setMesh(mesh);
      meshGeneration = mesh.generation;
      state.generation = mesh.generation;
      state.frames = 0;
      state.converged = false;
      lastIteration = -1;
      chart.reset();
      materials.setScene(s);
      profile.setFromScene(s.profile);
      $("scene-name").textContent = s.name;
      $("scene-info").textContent = `${s.elements.toLocaleString()} elements · generation ${s.generation}`;
      document.title = `${s.name} · radiosity`;
      if (s.error) showBanner(s.error.message, s.error.hint, "scene");
      else if (bannerKind === "scene") hideBanner();
      applyDisplay();
      if (!reloadWanted) break;
    }
    // the newest frame for this mesh: the socket's latest, else ask
    if (latest && latest.generation === meshGeneration) {
      applyFrame(latest);
    } else {
      try {
        const before = received;
        const f = await api.frame();
        // a frame the socket brought meanwhile is newer (and was applied)
        if (received === before && f.generation === meshGeneration) applyFrame(f);
      } catch {
        // the socket will bring one
      }
    }
    // a frame of a newer mesh came while this one was fetched
    if (latest && latest.generation > meshGeneration) reloadWanted = true;
  } catch (err) {
    if (err instanceof ApiError) showBanner(err.message, err.hint);
    else setStatus(`could not load the scene: ${String(err)}`);
    setTimeout(() => void load(), 2000);
  } finally {
    loading = false;
    renderStatus();
  }
  if (reloadWanted) void load();
}

function applyFrame(f: FrameMessage): void {
  if (f.generation !== meshGeneration) {
    // a newer mesh: `load` fetches it and applies the latest frame
    if (f.generation > meshGeneration) void load();
    return;
  }
  if (!view.setRadiance(f.radiance)) {
    // a frame that does not fit the mesh held: the mesh must be stale
    void load();
    return;
  }
  if (f.iteration < lastIteration) chart.reset(); // a new solve (a material edit)
  lastIteration = f.iteration;
  chart.add(f.iteration, f.unshot);
  maxB = f.max_radiosity;
  if (falseColour !== "off") {
    view.setFalseColour(falseColour, maxB);
    legend.update(falseColour, maxB);
  }
  state.frames += 1;
  state.iteration = f.iteration;
  state.unshot = f.unshot;
  state.converged = f.converged;
  $("frame-info").textContent = `${f.iteration} shots · ${f.elapsed.toFixed(2)} s · max B ${formatValue(f.max_radiosity)}`;
  renderStatus();
}

function onMessage(msg: ServerMessage): void {
  switch (msg.type) {
    case "frame":
      latest = msg;
      received += 1;
      // a frame of another generation waits for its mesh (`load` applies the latest)
      if (loading && msg.generation !== meshGeneration) return;
      applyFrame(msg);
      break;
    case "generation":
      if (msg.generation !== meshGeneration) {
        state.converged = false;
        void load();
      }
      break;
    case "error":
      showBanner(msg.message, msg.hint, "scene");
      break;
    case "status":
      setStatus(msg.text);
      break;
  }
}

let everConnected = false;
new Live(liveUrl(), {
  message: onMessage,
  state: (connected, retryMs) => {
    // back after a drop: the server may have restarted (its generations start again)
    if (connected && everConnected) {
      meshGeneration = -1;
      latest = null;
      void load();
    }
    if (connected) everConnected = true;
    state.connected = connected;
    connectionText = connected ? "live" : `disconnected, retrying in ${(retryMs / 1000).toFixed(1)} s`;
    $("status").classList.toggle("offline", !connected);
    renderStatus();
  },
});

applyDisplay();
void load();
