// Profile editor: points in the unit square (x out from the axis or across, y up), the server's
// fitted cubic B-spline drawn over them, and the surface made from it in the scene.
//
// Click adds a point (into the polyline where it lengthens it least), drag moves one,
// double-click removes one. Once the surface is in the scene ("Add to scene", or a profile the
// scene already has), every change with at least 5 points is sent (debounced, one request in
// flight at a time, the latest points win).

import { ApiError, api, type ProfileFit, type ProfileKind } from "./api";

type Pt = [number, number];

/** A vase, bottom on the axis, for revolution. */
export const DEFAULT_POINTS: Pt[] = [
  [0.0, 0.0],
  [0.3, 0.02],
  [0.4, 0.16],
  [0.36, 0.36],
  [0.22, 0.54],
  [0.17, 0.68],
  [0.22, 0.82],
  [0.3, 0.92],
];

const MIN_POINTS = 5;
const MAX_POINTS = 256;
const DEBOUNCE_MS = 150;
const HIT_PX = 9;

export interface ProfileHandlers {
  /** A fit was accepted; the surface shows in `generation`. */
  fitted(fit: ProfileFit): void;
  removed(): void;
}

function el<K extends keyof HTMLElementTagNameMap>(tag: K, props: Partial<HTMLElementTagNameMap[K]> = {}, ...children: (Node | string)[]) {
  const e = document.createElement(tag);
  Object.assign(e, props);
  e.append(...children);
  return e;
}

export class ProfileEditor {
  readonly root: HTMLElement;
  private readonly canvas: HTMLCanvasElement;
  private readonly ctx: CanvasRenderingContext2D;
  private readonly kindSelect: HTMLSelectElement;
  private readonly addButton: HTMLButtonElement;
  private readonly removeButton: HTMLButtonElement;
  private readonly info: HTMLDivElement;
  private readonly errorBox: HTMLDivElement;
  private points: Pt[] = DEFAULT_POINTS.map((p) => [p[0], p[1]]);
  private kind: ProfileKind = "revolution";
  private curve: Pt[] | null = null;
  private live = false;
  private drag: { index: number; moved: boolean; pointer: number } | null = null;
  private hover = -1;
  private timer: number | undefined;
  private inFlight = false;
  private queued = false;
  private readonly size = 240;
  private readonly pad = 14;

  constructor(private readonly handlers: ProfileHandlers) {
    this.canvas = el("canvas", { className: "profile-canvas", id: "profile-canvas" });
    const ctx = this.canvas.getContext("2d");
    if (!ctx) throw new Error("no 2D canvas");
    this.ctx = ctx;
    this.kindSelect = el(
      "select",
      { id: "profile-kind", title: "surface made from the curve" },
      el("option", { value: "revolution", textContent: "Revolution" }),
      el("option", { value: "extrusion", textContent: "Extrusion (closed outline)" }),
      el("option", { value: "sweep", textContent: "Sweep (tube)" }),
    );
    this.addButton = el("button", { id: "profile-add", type: "button", textContent: "Add to scene", className: "primary" });
    this.removeButton = el("button", { id: "profile-remove", type: "button", textContent: "Remove surface" });
    const resetButton = el("button", { id: "profile-reset", type: "button", textContent: "Default points" });
    this.info = el("div", { className: "profile-info", id: "profile-info" });
    this.errorBox = el("div", { className: "inline-error", id: "profile-error", hidden: true });
    this.root = el(
      "div",
      { className: "profile-editor" },
      el("div", { className: "row" }, el("label", { htmlFor: "profile-kind", textContent: "Kind" }), this.kindSelect),
      this.canvas,
      el("div", { className: "hint", textContent: "click: add · drag: move · double-click: remove" }),
      this.info,
      this.errorBox,
      el("div", { className: "buttons" }, this.addButton, this.removeButton, resetButton),
    );

    this.canvas.style.width = `${this.size}px`;
    this.canvas.style.height = `${this.size}px`;
    const dpr = window.devicePixelRatio || 1;
    this.canvas.width = Math.round(this.size * dpr);
    this.canvas.height = Math.round(this.size * dpr);

    this.kindSelect.addEventListener("change", () => {
      this.kind = this.kindSelect.value as ProfileKind;
      this.curve = null;
      this.changed(true);
    });
    this.addButton.addEventListener("click", () => {
      this.live = true;
      this.changed(true);
    });
    this.removeButton.addEventListener("click", () => void this.remove());
    resetButton.addEventListener("click", () => {
      this.points = DEFAULT_POINTS.map((p) => [p[0], p[1]]);
      this.curve = null;
      this.changed(true);
    });
    this.canvas.addEventListener("pointerdown", (e) => this.onDown(e));
    this.canvas.addEventListener("pointermove", (e) => this.onMove(e));
    this.canvas.addEventListener("pointerup", (e) => this.onUp(e));
    this.canvas.addEventListener("pointercancel", (e) => this.onUp(e));
    this.canvas.addEventListener("pointerleave", () => {
      if (!this.drag) {
        this.hover = -1;
        this.draw();
      }
    });
    this.canvas.addEventListener("dblclick", (e) => this.onDouble(e));
    this.updateButtons();
    this.draw();
  }

  /** The scene's current profile (after a reload or at start): show it, and edits go live. */
  setFromScene(profile: { kind: ProfileKind; points: [number, number][] } | null): void {
    if (this.drag || this.inFlight || this.timer !== undefined) return; // the user is editing
    if (profile) {
      this.points = profile.points.map((p) => [p[0], p[1]]);
      this.kind = profile.kind;
      this.kindSelect.value = profile.kind;
      if (!this.live) this.curve = null;
      this.live = true;
    } else if (this.live) {
      this.live = false;
      this.curve = null;
    }
    this.updateButtons();
    this.draw();
  }

  private updateButtons(): void {
    this.addButton.disabled = this.live;
    this.addButton.textContent = this.live ? "In scene (live)" : "Add to scene";
    this.removeButton.disabled = !this.live;
    if (this.points.length < MIN_POINTS) {
      this.info.textContent = `${this.points.length} points: at least ${MIN_POINTS} are needed for a fit`;
    } else if (!this.curve) {
      this.info.textContent = this.live ? "fitting…" : `${this.points.length} points`;
    }
  }

  // Step: coordinates

  private toPx(p: Pt): [number, number] {
    const s = this.size - 2 * this.pad;
    return [this.pad + p[0] * s, this.pad + (1 - p[1]) * s];
  }

  private fromEvent(e: MouseEvent): Pt {
    const r = this.canvas.getBoundingClientRect();
    const s = this.size - 2 * this.pad;
    const sx = (e.clientX - r.left) * (this.size / r.width);
    const sy = (e.clientY - r.top) * (this.size / r.height);
    const clamp = (v: number) => Math.min(1, Math.max(0, v));
    return [clamp((sx - this.pad) / s), clamp(1 - (sy - this.pad) / s)];
  }

  private nearest(e: MouseEvent): number {
    const r = this.canvas.getBoundingClientRect();
    const x = (e.clientX - r.left) * (this.size / r.width);
    const y = (e.clientY - r.top) * (this.size / r.height);
    let best = -1;
    let bestD = HIT_PX * HIT_PX;
    this.points.forEach((p, i) => {
      const [px, py] = this.toPx(p);
      const d = (px - x) ** 2 + (py - y) ** 2;
      if (d <= bestD) {
        bestD = d;
        best = i;
      }
    });
    return best;
  }

  /** Where a new point lengthens the polyline (closed for extrusion) least. */
  private insertionIndex(p: Pt): number {
    const pts = this.points;
    const n = pts.length;
    if (n === 0) return 0;
    const dist = (a: Pt, b: Pt) => Math.hypot(a[0] - b[0], a[1] - b[1]);
    const closed = this.kind === "extrusion";
    let best = n;
    let bestCost = dist(pts[n - 1], p);
    if (!closed) {
      const c0 = dist(p, pts[0]);
      if (c0 < bestCost) {
        bestCost = c0;
        best = 0;
      }
    }
    const segs = closed ? n : n - 1;
    for (let i = 0; i < segs; i++) {
      const a = pts[i];
      const b = pts[(i + 1) % n];
      const cost = dist(a, p) + dist(p, b) - dist(a, b);
      if (cost < bestCost) {
        bestCost = cost;
        best = i + 1;
      }
    }
    return best;
  }

  // Step: pointer

  private onDown(e: PointerEvent): void {
    if (e.button !== 0) return;
    e.preventDefault();
    let i = this.nearest(e);
    if (i < 0) {
      if (this.points.length >= MAX_POINTS) {
        this.showError(`at most ${MAX_POINTS} points`, "remove a point first (double-click it)");
        return;
      }
      const p = this.fromEvent(e);
      i = this.insertionIndex(p);
      this.points.splice(i, 0, p);
      this.changed(false);
    }
    this.drag = { index: i, moved: false, pointer: e.pointerId };
    this.hover = i;
    this.canvas.setPointerCapture(e.pointerId);
    this.draw();
  }

  private onMove(e: PointerEvent): void {
    if (this.drag && this.drag.pointer === e.pointerId) {
      this.points[this.drag.index] = this.fromEvent(e);
      this.drag.moved = true;
      this.changed(false);
      return;
    }
    const h = this.nearest(e);
    if (h !== this.hover) {
      this.hover = h;
      this.canvas.style.cursor = h >= 0 ? "grab" : "crosshair";
      this.draw();
    }
  }

  private onUp(e: PointerEvent): void {
    if (!this.drag || this.drag.pointer !== e.pointerId) return;
    const moved = this.drag.moved;
    this.drag = null;
    if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
    if (moved) this.changed(false);
    this.draw();
  }

  private onDouble(e: MouseEvent): void {
    const i = this.nearest(e);
    if (i < 0) return;
    this.points.splice(i, 1);
    this.hover = -1;
    this.drag = null;
    this.changed(false);
  }

  // Step: server

  /** Points or kind changed: redraw, and send when live (at once or debounced). */
  private changed(now: boolean): void {
    this.clearError();
    this.updateButtons();
    this.draw();
    if (!this.live || this.points.length < MIN_POINTS) return;
    window.clearTimeout(this.timer);
    this.timer = window.setTimeout(
      () => {
        this.timer = undefined;
        void this.send();
      },
      now ? 0 : DEBOUNCE_MS,
    );
  }

  private async send(): Promise<void> {
    if (this.inFlight) {
      this.queued = true;
      return;
    }
    if (!this.live || this.points.length < MIN_POINTS) return;
    this.inFlight = true;
    const sent = this.points.map((p) => [p[0], p[1]] as Pt);
    try {
      const fit = await api.profile({ kind: this.kind, points: sent });
      if (this.live) {
        this.curve = fit.curve.map((p) => [p[0], p[1]] as Pt);
        this.info.textContent = `rms ${fit.rms.toPrecision(2)} · max ${fit.max.toPrecision(2)} · ${fit.control_points} control points`;
        this.handlers.fitted(fit);
      }
    } catch (err) {
      this.curve = null;
      if (err instanceof ApiError) this.showError(err.message, err.hint);
      else this.showError(`could not reach the server: ${String(err)}`, "is `radiosity serve` still running?");
    } finally {
      this.inFlight = false;
      this.updateButtons();
      this.draw();
      if (this.queued) {
        this.queued = false;
        void this.send();
      }
    }
  }

  private async remove(): Promise<void> {
    window.clearTimeout(this.timer);
    this.timer = undefined;
    this.queued = false;
    this.live = false;
    this.curve = null;
    this.clearError();
    try {
      await api.removeProfile();
      this.handlers.removed();
    } catch (err) {
      if (err instanceof ApiError) this.showError(err.message, err.hint);
      else this.showError(`could not reach the server: ${String(err)}`, "");
    }
    this.updateButtons();
    this.draw();
  }

  private showError(message: string, hint: string): void {
    this.errorBox.hidden = false;
    this.errorBox.replaceChildren(el("strong", { textContent: message }), ...(hint ? [el("div", { textContent: hint })] : []));
  }

  private clearError(): void {
    this.errorBox.hidden = true;
    this.errorBox.replaceChildren();
  }

  // Step: drawing

  draw(): void {
    const { ctx, size, pad } = this;
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, size, size);
    ctx.fillStyle = "#0f1218";
    ctx.fillRect(0, 0, size, size);
    const s = size - 2 * pad;
    // grid
    ctx.strokeStyle = "rgba(255,255,255,0.06)";
    ctx.lineWidth = 1;
    for (let i = 0; i <= 10; i++) {
      const v = Math.round(pad + (i / 10) * s) + 0.5;
      ctx.beginPath();
      ctx.moveTo(v, pad);
      ctx.lineTo(v, pad + s);
      ctx.moveTo(pad, v);
      ctx.lineTo(pad + s, v);
      ctx.stroke();
    }
    ctx.strokeStyle = "rgba(255,255,255,0.25)";
    ctx.strokeRect(pad + 0.5, pad + 0.5, s, s);
    // floor
    ctx.strokeStyle = "rgba(255,255,255,0.35)";
    ctx.beginPath();
    ctx.moveTo(pad, pad + s + 0.5);
    ctx.lineTo(pad + s, pad + s + 0.5);
    ctx.stroke();
    // axis of revolution on the left edge
    if (this.kind === "revolution") {
      ctx.save();
      ctx.strokeStyle = "#f0b45a";
      ctx.setLineDash([5, 4]);
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.moveTo(pad + 0.5, pad - 6);
      ctx.lineTo(pad + 0.5, pad + s + 6);
      ctx.stroke();
      ctx.restore();
      ctx.save();
      ctx.fillStyle = "#f0b45a";
      ctx.font = "10px system-ui, sans-serif";
      ctx.translate(pad - 4, pad + s / 2);
      ctx.rotate(-Math.PI / 2);
      ctx.textAlign = "center";
      ctx.fillText("axis", 0, 0);
      ctx.restore();
    }
    // control polygon
    const pts = this.points;
    if (pts.length > 1) {
      ctx.save();
      ctx.strokeStyle = "rgba(200,210,230,0.35)";
      ctx.setLineDash([3, 3]);
      ctx.beginPath();
      pts.forEach((p, i) => {
        const [x, y] = this.toPx(p);
        if (i === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      });
      if (this.kind === "extrusion") ctx.closePath();
      ctx.stroke();
      ctx.restore();
    }
    // fitted curve
    if (this.curve && this.curve.length > 1) {
      ctx.strokeStyle = "#5fb3ff";
      ctx.lineWidth = 2;
      ctx.beginPath();
      this.curve.forEach((p, i) => {
        const [x, y] = this.toPx(p);
        if (i === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      });
      ctx.stroke();
    }
    // points
    pts.forEach((p, i) => {
      const [x, y] = this.toPx(p);
      ctx.beginPath();
      ctx.arc(x, y, i === this.hover ? 6 : 4.5, 0, Math.PI * 2);
      ctx.fillStyle = i === 0 ? "#f0b45a" : "#e8ecf4";
      ctx.fill();
      ctx.strokeStyle = "#0f1218";
      ctx.lineWidth = 1.5;
      ctx.stroke();
    });
  }
}
