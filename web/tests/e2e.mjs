#!/usr/bin/env node
// End-to-end test of `radiosity serve` and its page, in headless Chromium.
//
//   cargo build --release -p radiosity-cli      # the binary embeds the built page
//   (cd web && npm ci)                          # playwright-core + pngjs
//   node web/tests/e2e.mjs                      # from the repository root
//
// Environment:
//   RADIOSITY_BIN   the binary (default target/release/radiosity)
//   CHROMIUM        Chromium's executable (default /usr/bin/chromium; never downloaded)
//   E2E_OUT         folder for the images (cli.png, web.png, diff.png, ...; default a tmp dir)
//   RADIOSITY_WEB_DIR  passed through to the server: serve the page from that folder (e.g.
//                   web/dist after `npm run build`) instead of the copy compiled in
//   E2E_QUERY       extra URL parameters for the comparison of step 4 (e.g. `resolve=0`)
//
// Steps:
//   1. `radiosity render examples/cornell-box.toml --mode interpolate -o cli.png` (512×512,
//      clamp: the page interpolates the elements too)
//   2. `radiosity serve examples/cornell-box.toml --port 0 --no-watch`, URL read from stdout
//   3. Chromium, viewport 512×512, device scale 1, `?ui=0`
//   4. wait for convergence; the canvas must not be blank and must match cli.png
//   5. `?ui=1`: the red wall's red reflectance 0.63 → 0.1; the left of the image must lose red
//   6. the profile editor: a point added by a click, revolution, "Add to scene"; a new
//      generation converges with more elements, and the surface shows (seen from a raised view:
//      the server stands it behind the short block)
//   7. a summary of the numbers
//
// WebGL in headless Chromium without a GPU (Chromium 156, Debian 12, playwright-core 1.66):
// WebGL2 runs on ANGLE over SwiftShader (software Vulkan), EXT_color_buffer_float included.
// The test asks for it explicitly with `--use-angle=swiftshader --enable-unsafe-swiftshader`
// (playwright-core also adds the second by default; Chromium is phasing out the automatic
// SwiftShader fallback without it). Do not add `--use-gl=swiftshader`: with it this Chromium
// has no WebGL at all. The background-networking flags keep Chromium off the network.

import { spawn, spawnSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { PNG } from "pngjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "..", "..");
const bin = path.resolve(root, process.env.RADIOSITY_BIN || "target/release/radiosity");
const sceneFile = path.join(root, "examples", "cornell-box.toml");
const chromiumPath = process.env.CHROMIUM || "/usr/bin/chromium";
const extraQuery = process.env.E2E_QUERY ? `&${process.env.E2E_QUERY}` : "";
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "radiosity-e2e-"));
const outDir = path.resolve(process.env.E2E_OUT || path.join(tmp, "out"));
fs.mkdirSync(outDir, { recursive: true });

// Step: tolerances (measured, see the comments at each check)

// CLI image vs page, both at 512×512 from the scene's camera after convergence.
// Where they may differ: (a) the CLI interpolates a quad element bilinearly where the GPU splits
// it into two triangles and interpolates linearly on each (a faint pattern inside elements,
// ≤ 1-2 levels); (b) edges: the CLI averages 4 jittered stratified samples per pixel, the GPU
// 4 MSAA samples at fixed positions, so a pixel on a silhouette gets a different coverage;
// (c) the server's shooting (plus the ambient term) stops at unshot ≤ 1e-5, the CLI's
// Gauss-Seidel at a residual of 1e-6 (invisible at 8 bits).
// Measured (Chromium 156, SwiftShader, linear-radiance resolve): mean |Δ| 0.13 per channel,
// p99 2, 0.24 % of pixels off by more than 16 (all on silhouettes), max 221 (single edge
// pixels). Without the linear resolve (`?resolve=0`: tone mapping before the MSAA average):
// mean 0.22, p99 4, 0.44 %. For scale: the same images one pixel apart give mean 0.6-0.8,
// p99 17-26 and 1.3-1.7 % over 16; a tenth of a stop of exposure, or the wrong tone curve or
// transfer function, moves the mean by several levels. The limits sit at ~2-4× the measurement
// and below a one-pixel misregistration.
const TOL_MEAN = 0.5; // mean |Δ| per channel, 0-255
const TOL_P99 = 6; // 99th percentile of the per-pixel largest channel |Δ|
const TOL_FRAC16 = 0.0075; // fraction of pixels with a channel off by more than 16
const MIN_STDDEV = 10; // the page's image must not be blank (grey-level standard deviation)

// Material edit: red reflectance of the red wall 0.63 → 0.1 makes the wall's red ~6× darker
// in linear terms; after sRGB, the left wall's mean red drops by well over a third.
const MIN_RED_DROP = 0.3; // relative drop of the mean red of the left wall region

// Profile: the default vase seen from the raised view covers ~1,500 pixels at 512×512 (its
// silhouette and its shadow change by far more than 16); re-meshing alone changes a few dozen.
const MIN_PROFILE_PIXELS = 500;

const CONVERGE_MS = 180_000;

// Step: helpers

const log = (...a) => console.log("[e2e]", ...a);

class Failure extends Error {}
function check(ok, message) {
  if (!ok) throw new Failure(message);
}

function readPng(file) {
  return PNG.sync.read(fs.readFileSync(file));
}

function pngFromDataUrl(url) {
  const b64 = url.slice(url.indexOf(",") + 1);
  return PNG.sync.read(Buffer.from(b64, "base64"));
}

function writePng(file, png) {
  fs.writeFileSync(file, PNG.sync.write(png));
}

function stddev(png) {
  const n = png.width * png.height;
  let s = 0;
  let s2 = 0;
  for (let i = 0; i < n; i++) {
    const g = (png.data[4 * i] + png.data[4 * i + 1] + png.data[4 * i + 2]) / 3;
    s += g;
    s2 += g * g;
  }
  const m = s / n;
  return Math.sqrt(Math.max(0, s2 / n - m * m));
}

/** Differences of two same-size images: per channel mean, p99 and fractions over thresholds. */
function compare(a, b, diffFile) {
  check(a.width === b.width && a.height === b.height, `image sizes differ: ${a.width}×${a.height} vs ${b.width}×${b.height}`);
  const n = a.width * a.height;
  const sum = [0, 0, 0];
  const maxes = new Uint16Array(n);
  let over16 = 0;
  let over4 = 0;
  const diff = new PNG({ width: a.width, height: a.height });
  for (let i = 0; i < n; i++) {
    let m = 0;
    for (let c = 0; c < 3; c++) {
      const d = Math.abs(a.data[4 * i + c] - b.data[4 * i + c]);
      sum[c] += d;
      if (d > m) m = d;
      diff.data[4 * i + c] = Math.min(255, d * 8);
    }
    diff.data[4 * i + 3] = 255;
    maxes[i] = m;
    if (m > 16) over16++;
    if (m > 4) over4++;
  }
  if (diffFile) writePng(diffFile, diff);
  const sorted = Array.from(maxes).sort((x, y) => x - y);
  const mean = sum.map((s) => s / n);
  return {
    mean: (mean[0] + mean[1] + mean[2]) / 3,
    meanRgb: mean,
    p99: sorted[Math.floor(0.99 * (n - 1))],
    p999: sorted[Math.floor(0.999 * (n - 1))],
    max: sorted[n - 1],
    frac16: over16 / n,
    frac4: over4 / n,
  };
}

/** Mean of channel c over a region given in fractions of the image ([x0, x1) × [y0, y1)). */
function regionMean(png, c, x0, x1, y0, y1) {
  let s = 0;
  let k = 0;
  for (let y = Math.floor(y0 * png.height); y < Math.floor(y1 * png.height); y++) {
    for (let x = Math.floor(x0 * png.width); x < Math.floor(x1 * png.width); x++) {
      s += png.data[4 * (y * png.width + x) + c];
      k++;
    }
  }
  return s / Math.max(1, k);
}

const fmt = (v, d = 3) => (typeof v === "number" ? v.toFixed(d) : String(v));

// Step: server

function startServer() {
  return new Promise((resolve, reject) => {
    const child = spawn(bin, ["serve", sceneFile, "--port", "0", "--no-watch"], {
      cwd: root,
      stdio: ["ignore", "pipe", "pipe"],
      env: process.env,
    });
    let out = "";
    let err = "";
    const timer = setTimeout(() => {
      child.kill("SIGKILL");
      reject(new Failure(`the server printed no URL within 120 s\nstdout: ${out}\nstderr: ${err}`));
    }, 120_000);
    child.stdout.setEncoding("utf8");
    child.stderr.setEncoding("utf8");
    child.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:(\d+)\/?/);
      if (m) {
        clearTimeout(timer);
        resolve({ child, url: `http://127.0.0.1:${m[1]}/`, output: () => ({ out, err }), exited: () => exited });
      }
    });
    child.stderr.on("data", (d) => {
      err += d;
      if (err.length > 200_000) err = err.slice(-100_000);
    });
    child.on("error", (e) => {
      clearTimeout(timer);
      reject(new Failure(`could not start ${bin}: ${e.message}`));
    });
    let exited = null;
    child.on("exit", (code, sig) => {
      exited = code ?? sig;
      if (!stopping) log(`the server exited (${exited})`);
      clearTimeout(timer);
      reject(new Failure(`the server exited (${code ?? sig}) before printing its URL\nstdout: ${out}\nstderr: ${err}`));
    });
  });
}

let stopping = false;
function stopServer(child) {
  stopping = true;
  if (!child || child.exitCode !== null || child.signalCode !== null) return Promise.resolve();
  return new Promise((resolve) => {
    const kill = setTimeout(() => {
      try {
        child.kill("SIGKILL");
      } catch {}
    }, 3000);
    child.once("exit", () => {
      clearTimeout(kill);
      resolve();
    });
    try {
      child.kill("SIGTERM");
    } catch {
      clearTimeout(kill);
      resolve();
    }
  });
}

// Step: page helpers

const CHROMIUM_ARGS = [
  "--headless",
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--disable-default-apps",
  "--disable-extensions",
  "--mute-audio",
  // WebGL on the CPU (see the top of the file)
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
];

async function canvasPng(page) {
  // two animation frames: the last frame applied has been drawn
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const url = await page.evaluate(() => document.getElementById("view").toDataURL("image/png"));
  return pngFromDataUrl(url);
}

const viewerState = (page) => page.evaluate(() => ({ ...window.radiosityViewer }));

/** Waits until the page shows a converged frame of a generation ≥ minGeneration whose frames
 *  counter passed minFrames, and the iteration has stopped moving for `quietMs`. */
async function settle(page, { minGeneration = 0, minFrames = 0, timeout = CONVERGE_MS, quietMs = 1000 } = {}) {
  const t0 = Date.now();
  await page.waitForFunction(
    ([g, f]) => {
      const v = window.radiosityViewer;
      return v && v.generation >= g && v.frames > f && v.converged;
    },
    [minGeneration, minFrames],
    { timeout, polling: 100 },
  );
  let last = await viewerState(page);
  let since = Date.now();
  while (Date.now() - since < quietMs) {
    check(Date.now() - t0 < timeout, "the solution did not settle");
    await page.waitForTimeout(150);
    const now = await viewerState(page);
    if (now.iteration !== last.iteration || now.generation !== last.generation || !now.converged) since = Date.now();
    last = now;
  }
  return { state: last, ms: Date.now() - t0 };
}

// Step: the test

async function main() {
  const summary = {};
  check(fs.existsSync(bin), `no binary at ${bin} (cargo build --release -p radiosity-cli, or set RADIOSITY_BIN)`);
  check(fs.existsSync(chromiumPath), `no Chromium at ${chromiumPath} (apt-get install chromium, or set CHROMIUM)`);
  log(`binary ${bin}`);
  log(`images in ${outDir}`);

  // 1. the reference
  const cliPng = path.join(outDir, "cli.png");
  let t = Date.now();
  const r = spawnSync(bin, ["render", sceneFile, "--mode", "interpolate", "-o", cliPng], { cwd: root, encoding: "utf8", timeout: 600_000 });
  check(r.status === 0, `radiosity render failed (${r.status ?? r.signal}):\n${r.stdout}\n${r.stderr}`);
  summary.cliRenderS = (Date.now() - t) / 1000;
  const cli = readPng(cliPng);
  log(`CLI render ${fmt(summary.cliRenderS, 1)} s, ${cli.width}×${cli.height}`);

  let server = null;
  let browser = null;
  const pageErrors = [];
  const started = Date.now();
  let livePage = null;
  try {
    // 2. the server
    t = Date.now();
    server = await startServer();
    live.server = server.child;
    log(`server at ${server.url} (${Date.now() - t} ms)`);

    // 3. the browser
    browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: CHROMIUM_ARGS, timeout: 60_000 });
    live.browser = browser;
    const context = await browser.newContext({ viewport: { width: 512, height: 512 }, deviceScaleFactor: 1, acceptDownloads: false });
    const page = await context.newPage();
    livePage = page;
    page.on("pageerror", (e) => pageErrors.push(e.message));
    page.on("console", (m) => {
      if (m.type() === "error") pageErrors.push(`console (${((Date.now() - started) / 1000).toFixed(1)} s): ${m.text()}`);
    });

    // 4. converged view vs the CLI image
    t = Date.now();
    await page.goto(`${server.url}?ui=0${extraQuery}`, { waitUntil: "load" });
    const webgl = await page.evaluate(() => !!document.createElement("canvas").getContext("webgl2"));
    check(webgl, "no WebGL2 in this Chromium (see the flags at the top of this file)");
    const first = await settle(page);
    summary.convergeS = (Date.now() - t) / 1000;
    summary.firstState = first.state;
    log(`converged after ${fmt(summary.convergeS, 1)} s:`, JSON.stringify(first.state));
    const web = await canvasPng(page);
    writePng(path.join(outDir, "web.png"), web);
    summary.stddev = stddev(web);
    check(summary.stddev > MIN_STDDEV, `the canvas looks blank (grey-level std dev ${fmt(summary.stddev, 2)} ≤ ${MIN_STDDEV})`);
    check(web.width === cli.width && web.height === cli.height, `canvas is ${web.width}×${web.height}, the CLI image ${cli.width}×${cli.height}`);
    const d = compare(cli, web, path.join(outDir, "diff.png"));
    summary.match = d;
    log(
      `page vs CLI: mean |Δ| ${fmt(d.mean)} (r ${fmt(d.meanRgb[0])} g ${fmt(d.meanRgb[1])} b ${fmt(d.meanRgb[2])}), ` +
        `p99 ${d.p99}, p99.9 ${d.p999}, max ${d.max}, >16: ${fmt(100 * d.frac16, 3)} %, >4: ${fmt(100 * d.frac4, 2)} %`,
    );
    check(d.mean <= TOL_MEAN, `mean |Δ| ${fmt(d.mean)} > ${TOL_MEAN} (see ${outDir}/diff.png)`);
    check(d.p99 <= TOL_P99, `p99 ${d.p99} > ${TOL_P99} (see ${outDir}/diff.png)`);
    check(d.frac16 <= TOL_FRAC16, `${fmt(100 * d.frac16)} % of pixels off by > 16 (limit ${100 * TOL_FRAC16} %)`);

    // 5. a material edit
    t = Date.now();
    await page.goto(`${server.url}?ui=1`, { waitUntil: "load" });
    const before = await settle(page);
    const imgBefore = await canvasPng(page);
    writePng(path.join(outDir, "ui-before.png"), imgBefore);
    const slider = page.locator("#mat-red-r");
    await slider.waitFor({ state: "attached", timeout: 10_000 });
    const initial = Number(await slider.inputValue());
    check(Math.abs(initial - 0.63) < 0.006, `the red wall's red reflectance slider starts at ${initial}, not 0.63`);
    // drag in steps (input events, throttled by the page), then the final value (change)
    await slider.evaluate(async (el) => {
      for (const v of [0.5, 0.35, 0.2, 0.1]) {
        el.value = String(v);
        el.dispatchEvent(new Event("input", { bubbles: true }));
        await new Promise((r) => setTimeout(r, 40));
      }
      el.dispatchEvent(new Event("change", { bubbles: true }));
    });
    // red of the left wall: x 3-18 %, y 20-75 % of the image (see cli.png)
    const wall = (png) => regionMean(png, 0, 0.03, 0.18, 0.2, 0.75);
    const redBefore = wall(imgBefore);
    let imgAfter = null;
    let redAfter = redBefore;
    let frames = before.state.frames;
    const deadline = Date.now() + CONVERGE_MS;
    // the first converged frames after the edit may still be the old solution: wait for more
    // until the red drops, or no new frame comes for 10 s
    while (Date.now() < deadline) {
      let s;
      try {
        s = await settle(page, { minFrames: frames, timeout: frames === before.state.frames ? Math.max(1000, deadline - Date.now()) : 10_000 });
      } catch (e) {
        if (frames === before.state.frames) throw e;
        break; // no newer frame: measure what is there
      }
      frames = s.state.frames;
      imgAfter = await canvasPng(page);
      redAfter = wall(imgAfter);
      if (1 - redAfter / redBefore >= MIN_RED_DROP) break;
    }
    summary.materialS = (Date.now() - t) / 1000;
    writePng(path.join(outDir, "ui-material.png"), imgAfter);
    summary.redBefore = redBefore;
    summary.redAfter = redAfter;
    summary.materialMean = compare(imgBefore, imgAfter, path.join(outDir, "diff-material.png")).mean;
    log(`material edit: left wall red ${fmt(redBefore, 1)} → ${fmt(redAfter, 1)} (${fmt(100 * (1 - redAfter / redBefore), 1)} % drop), mean |Δ| ${fmt(summary.materialMean)}, ${fmt(summary.materialS, 1)} s`);
    check(1 - redAfter / redBefore >= MIN_RED_DROP, `the left wall's red dropped by ${fmt(100 * (1 - redAfter / redBefore), 1)} % only (< ${100 * MIN_RED_DROP} %)`);
    const sent = await page.locator("#mat-red-r").inputValue();
    check(Math.abs(Number(sent) - 0.1) < 1e-6, `the slider reads ${sent}`);

    // 6. the profile editor
    t = Date.now();
    const gen0 = (await viewerState(page)).generation;
    await page.locator("#profile-kind").selectOption("revolution");
    const pointsBefore = await page.locator("#profile-info").textContent();
    // a click on an empty spot of the panel adds a point (top right, away from the vase)
    const box = await page.locator("#profile-canvas").boundingBox();
    check(box !== null, "the profile canvas is not visible");
    await page.locator("#profile-canvas").scrollIntoViewIfNeeded();
    const box2 = await page.locator("#profile-canvas").boundingBox();
    await page.mouse.click(box2.x + box2.width * 0.4, box2.y + box2.height * 0.06);
    const pointsAfter = await page.locator("#profile-info").textContent();
    log(`profile panel: "${pointsBefore}" → "${pointsAfter}"`);
    check(/^9 points/.test(pointsAfter ?? ""), `a click did not add a point ("${pointsBefore}" → "${pointsAfter}")`);
    // The server stands the surface where the floor has the most room: in the Cornell box that
    // is behind the short block, hidden from the scene's camera. Orbit up ~28° (a drag of 40 px
    // on the free top of the canvas; the panel covers the bottom at this size) so the floor
    // behind the blocks shows, and compare before and after from that view.
    await page.mouse.move(200, 60);
    await page.mouse.down();
    await page.mouse.move(200, 80, { steps: 4 });
    await page.mouse.move(200, 100, { steps: 4 });
    await page.mouse.up();
    const floorBefore = await canvasPng(page);
    writePng(path.join(outDir, "ui-profile-before.png"), floorBefore);
    const elementsBefore = await page.evaluate(() => fetch("api/scene").then((r) => r.json()).then((s) => s.elements));
    const fitAnswer = page.waitForResponse((res) => res.url().includes("/api/profile") && res.request().method() === "POST", { timeout: 30_000 });
    await page.locator("#profile-add").click();
    const res = await fitAnswer;
    const fit = await res.json();
    check(res.status() === 200, `POST /api/profile answered ${res.status()}: ${JSON.stringify(fit)}`);
    check(Array.isArray(fit.curve) && fit.curve.length > 1, `POST /api/profile gave no curve: ${JSON.stringify(fit).slice(0, 300)}`);
    log(`profile fit: ${fit.curve.length} curve points, rms ${fmt(fit.rms, 5)}, max ${fmt(fit.max, 5)}, ${fit.control_points} control points, generation ${fit.generation}`);
    const s6 = await settle(page, { minGeneration: Math.max(gen0 + 1, fit.generation ?? 0) });
    summary.profileS = (Date.now() - t) / 1000;
    const floorAfter = await canvasPng(page);
    writePng(path.join(outDir, "ui-profile.png"), floorAfter);
    const dp = compare(floorBefore, floorAfter, path.join(outDir, "diff-profile.png"));
    const elementsAfter = await page.evaluate(() => fetch("api/scene").then((r) => r.json()).then((s) => s.elements));
    summary.profileChanged = Math.round(dp.frac16 * floorAfter.width * floorAfter.height);
    summary.profileGeneration = s6.state.generation;
    const info = await page.locator("#profile-info").textContent();
    log(
      `profile surface: generation ${gen0} → ${s6.state.generation}, elements ${elementsBefore} → ${elementsAfter}, ` +
        `${summary.profileChanged} pixels changed by > 16 (mean |Δ| ${fmt(dp.mean)}), "${info}", ${fmt(summary.profileS, 1)} s`,
    );
    check(elementsAfter > elementsBefore, `the scene has ${elementsAfter} elements after adding the surface, ${elementsBefore} before`);
    check(summary.profileChanged >= MIN_PROFILE_PIXELS, `only ${summary.profileChanged} pixels changed by > 16 (< ${MIN_PROFILE_PIXELS}; see ${outDir}/diff-profile.png)`);

    check(pageErrors.length === 0, `the page reported errors:\n${pageErrors.join("\n")}`);

    // 7. summary
    console.log("\nradiosity serve e2e: PASS");
    console.log(`  reference render        ${fmt(summary.cliRenderS, 1)} s`);
    console.log(`  page load → converged   ${fmt(summary.convergeS, 1)} s  (${summary.firstState.frames} frames, ${summary.firstState.iteration} shots, unshot ${summary.firstState.unshot})`);
    console.log(`  page vs CLI             mean |Δ| ${fmt(d.mean)} /255 (limit ${TOL_MEAN}), p99 ${d.p99} (limit ${TOL_P99}), > 16: ${fmt(100 * d.frac16, 3)} % (limit ${100 * TOL_FRAC16} %), max ${d.max}`);
    console.log(`  material edit           left wall red ${fmt(summary.redBefore, 1)} → ${fmt(summary.redAfter, 1)}, ${fmt(summary.materialS, 1)} s`);
    console.log(`  profile surface         ${summary.profileChanged} pixels changed by > 16 (limit ${MIN_PROFILE_PIXELS}), ${fmt(summary.profileS, 1)} s`);
    console.log(`  images                  ${outDir}`);
  } catch (e) {
    if (livePage) {
      const diag = await livePage
        .evaluate(() => ({ state: { ...window.radiosityViewer }, status: document.getElementById("status")?.textContent, url: location.href }))
        .catch(() => null);
      if (diag) console.error(`page at failure: ${JSON.stringify(diag)}`);
    }
    if (pageErrors.length) console.error(`page errors:\n${pageErrors.join("\n")}`);
    if (server) {
      // the server's own latest frame: tells a stalled solve from frames lost on the way
      const f = await fetch(`${server.url}api/frame`, { signal: AbortSignal.timeout(10_000) })
        .then((r) => r.json())
        .then((j) => ({ generation: j.generation, iteration: j.iteration, elapsed: j.elapsed, unshot: j.unshot, converged: j.converged }))
        .catch((err) => `no answer (${err})`);
      console.error(`server's latest frame: ${JSON.stringify(f)}`);
    }
    if (server && !(e instanceof Failure && /server/.test(e.message))) {
      const { err } = server.output();
      if (err.trim()) console.error(`server stderr (tail):\n${err.slice(-4000)}`);
    }
    throw e;
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await stopServer(server.child);
  }
}

// Ctrl-C or a kill of the test: stop the server and the browser too
const live = { server: null, browser: null };
let exiting = false;
for (const sig of ["SIGINT", "SIGTERM", "SIGHUP"]) {
  process.on(sig, async () => {
    if (exiting) return;
    exiting = true;
    console.error(`[e2e] ${sig}: stopping the server and the browser`);
    try {
      live.server?.kill("SIGKILL");
    } catch {}
    await Promise.race([live.browser?.close().catch(() => {}), new Promise((r) => setTimeout(r, 3000))]);
    process.exit(130);
  });
}

main().then(
  () => process.exit(0),
  (e) => {
    console.error(`\nradiosity serve e2e: FAIL\n  ${e instanceof Failure ? e.message : e.stack || e}`);
    console.error(`  images in ${outDir}`);
    process.exit(1);
  },
);
