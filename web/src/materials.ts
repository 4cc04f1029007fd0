// Material sliders: reflectance per band in [0, 0.99] and an emission scale (0..4× of the
// emission first seen) for emitters. Edits are POSTed to /api/material, throttled to ~10 per
// second while dragging, and the final value is always sent on `change`.

import { ApiError, api, type MaterialEdit, type MaterialInfo, type SceneInfo } from "./api";

const THROTTLE_MS = 100;
const BAND_NAMES_3 = ["r", "g", "b"];

interface Row {
  info: MaterialInfo;
  reflect: HTMLInputElement[];
  reflectOut: HTMLOutputElement[];
  emission: HTMLInputElement | null;
  emissionOut: HTMLOutputElement | null;
  swatch: HTMLSpanElement;
  error: HTMLDivElement;
}

/** Throttle per key: at most one call per interval, the last value always goes out. */
class Throttle {
  private last = 0;
  private timer: number | undefined;
  private pending: (() => void) | null = null;

  call(fn: () => void, force: boolean): void {
    const now = performance.now();
    window.clearTimeout(this.timer);
    this.timer = undefined;
    if (force || now - this.last >= THROTTLE_MS) {
      this.last = now;
      this.pending = null;
      fn();
      return;
    }
    this.pending = fn;
    this.timer = window.setTimeout(() => {
      this.timer = undefined;
      const f = this.pending;
      this.pending = null;
      this.last = performance.now();
      f?.();
    }, THROTTLE_MS - (now - this.last));
  }
}

function srgbByte(linear: number): number {
  const x = Math.min(1, Math.max(0, linear));
  const s = x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055;
  return Math.round(s * 255);
}

export class MaterialPanel {
  private rows = new Map<string, Row>();
  private signature = "";
  /** Emission a scale of 1 stands for, per material (the first seen). */
  private baseEmission = new Map<string, number[]>();
  /** Last scale sent per material. */
  private scale = new Map<string, number>();
  private throttles = new Map<string, Throttle>();
  private bands = 3;

  constructor(readonly root: HTMLElement) {}

  /** Builds the sliders for a scene (again only when the set of materials changed). */
  setScene(scene: SceneInfo): void {
    const sig = JSON.stringify([scene.bands, scene.materials.map((m) => [m.name, m.reflectance.length, m.emission.length])]);
    for (const m of scene.materials) {
      const base = this.baseEmission.get(m.name);
      const s = this.scale.get(m.name) ?? 1;
      const expected = base?.map((e) => e * s);
      const same =
        expected !== undefined && expected.length === m.emission.length && expected.every((e, i) => Math.abs(e - m.emission[i]) <= 1e-6 * Math.max(1, Math.abs(e)));
      if (!same) {
        // first sight, or the scene file changed it: that emission is the new 1×
        this.baseEmission.set(m.name, m.emission.slice());
        this.scale.set(m.name, 1);
      }
    }
    this.bands = scene.bands;
    if (sig !== this.signature) {
      this.signature = sig;
      this.build(scene.materials);
    } else {
      for (const m of scene.materials) this.setValues(m);
    }
  }

  private build(materials: MaterialInfo[]): void {
    this.rows.clear();
    this.root.replaceChildren();
    for (const m of materials) {
      const box = document.createElement("div");
      box.className = "material";
      box.dataset.material = m.name;
      const head = document.createElement("div");
      head.className = "material-head";
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      const name = document.createElement("span");
      name.className = "material-name";
      name.textContent = m.name;
      head.append(swatch, name);
      box.append(head);

      const reflect: HTMLInputElement[] = [];
      const reflectOut: HTMLOutputElement[] = [];
      const n = Math.max(1, this.bands === 1 ? 1 : m.reflectance.length === 1 ? 1 : this.bands);
      for (let b = 0; b < n; b++) {
        const label = n === 1 ? "ρ" : `ρ ${BAND_NAMES_3[b] ?? b}`;
        const { row, input, out } = this.slider(label, 0, 0.99, 0.001);
        input.dataset.material = m.name;
        input.dataset.band = String(b);
        input.dataset.kind = "reflectance";
        input.id = `mat-${cssId(m.name)}-${n === 1 ? "rho" : BAND_NAMES_3[b] ?? b}`;
        input.addEventListener("input", () => this.edit(m.name, false));
        input.addEventListener("change", () => this.edit(m.name, true));
        reflect.push(input);
        reflectOut.push(out);
        box.append(row);
      }
      let emission: HTMLInputElement | null = null;
      let emissionOut: HTMLOutputElement | null = null;
      if (m.emission.some((e) => e > 0)) {
        const { row, input, out } = this.slider("emission ×", 0, 4, 0.01);
        input.dataset.material = m.name;
        input.dataset.kind = "emission";
        input.id = `mat-${cssId(m.name)}-emission`;
        input.addEventListener("input", () => this.edit(m.name, false));
        input.addEventListener("change", () => this.edit(m.name, true));
        emission = input;
        emissionOut = out;
        box.append(row);
      }
      const error = document.createElement("div");
      error.className = "inline-error";
      error.hidden = true;
      box.append(error);
      this.root.append(box);
      const r: Row = { info: m, reflect, reflectOut, emission, emissionOut, swatch, error };
      this.rows.set(m.name, r);
      this.setValues(m);
    }
  }

  private slider(label: string, min: number, max: number, step: number) {
    const row = document.createElement("label");
    row.className = "slider";
    const text = document.createElement("span");
    text.textContent = label;
    const input = document.createElement("input");
    input.type = "range";
    input.min = String(min);
    input.max = String(max);
    input.step = String(step);
    const out = document.createElement("output");
    row.append(text, input, out);
    return { row, input, out };
  }

  private setValues(m: MaterialInfo): void {
    const r = this.rows.get(m.name);
    if (!r) return;
    r.info = m;
    r.reflect.forEach((input, b) => {
      if (document.activeElement === input) return;
      const v = m.reflectance[Math.min(b, m.reflectance.length - 1)] ?? 0;
      input.value = String(Math.min(0.99, v));
      r.reflectOut[b].textContent = v.toFixed(3);
    });
    if (r.emission && r.emissionOut && document.activeElement !== r.emission) {
      const s = this.scale.get(m.name) ?? 1;
      r.emission.value = String(s);
      r.emissionOut.textContent = `${s.toFixed(2)}×`;
    }
    this.paintSwatch(r);
  }

  private paintSwatch(r: Row): void {
    const v = r.reflect.map((i) => Number(i.value));
    const rgb = v.length === 1 ? [v[0], v[0], v[0]] : v;
    r.swatch.style.background = `rgb(${rgb.map(srgbByte).join(",")})`;
    if (r.emission && Number(r.emission.value) > 0) r.swatch.classList.add("emits");
    else r.swatch.classList.remove("emits");
  }

  private edit(name: string, final: boolean): void {
    const r = this.rows.get(name);
    if (!r) return;
    const reflectance = r.reflect.map((i) => Number(i.value));
    r.reflect.forEach((input, b) => (r.reflectOut[b].textContent = Number(input.value).toFixed(3)));
    const edit: MaterialEdit = { name, reflectance: reflectance.length === 1 ? reflectance[0] : reflectance };
    if (r.emission && r.emissionOut) {
      const s = Number(r.emission.value);
      r.emissionOut.textContent = `${s.toFixed(2)}×`;
      this.scale.set(name, s);
      const base = this.baseEmission.get(name) ?? r.info.emission;
      edit.emission = base.map((e) => e * s);
    }
    this.paintSwatch(r);
    let t = this.throttles.get(name);
    if (!t) {
      t = new Throttle();
      this.throttles.set(name, t);
    }
    t.call(() => void this.post(r, edit), final);
  }

  private async post(r: Row, edit: MaterialEdit): Promise<void> {
    try {
      await api.material(edit);
      r.error.hidden = true;
    } catch (err) {
      r.error.hidden = false;
      r.error.replaceChildren();
      const strong = document.createElement("strong");
      strong.textContent = err instanceof Error ? err.message : String(err);
      r.error.append(strong);
      if (err instanceof ApiError && err.hint) {
        const hint = document.createElement("div");
        hint.textContent = err.hint;
        r.error.append(hint);
      }
    }
  }
}

/** A material name as an id fragment (letters, digits, - and _). */
export function cssId(name: string): string {
  return name.replace(/[^A-Za-z0-9_-]/g, "_");
}
