// Legend of the false-colour view: the turbo gradient and tick labels of radiosity B.

import { turbo } from "./shaders";
import { LOG_DECADES, type FalseColour } from "./view";

export function formatValue(v: number): string {
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-2) return v.toExponential(1).replace("e+", "e");
  if (a >= 100) return v.toFixed(0);
  if (a >= 10) return v.toFixed(1);
  return v.toFixed(2);
}

export class Legend {
  private readonly bar: HTMLCanvasElement;
  private readonly ticks: HTMLDivElement;
  private readonly title: HTMLDivElement;

  constructor(readonly root: HTMLElement) {
    root.classList.add("legend");
    this.title = document.createElement("div");
    this.title.className = "legend-title";
    this.bar = document.createElement("canvas");
    this.bar.className = "legend-bar";
    this.bar.width = 256;
    this.bar.height = 1;
    this.ticks = document.createElement("div");
    this.ticks.className = "legend-ticks";
    root.append(this.title, this.bar, this.ticks);
    const ctx = this.bar.getContext("2d");
    if (ctx) {
      const img = ctx.createImageData(256, 1);
      for (let i = 0; i < 256; i++) {
        const [r, g, b] = turbo(i / 255);
        img.data.set([r, g, b, 255], i * 4);
      }
      ctx.putImageData(img, 0, 0);
    }
  }

  update(mode: FalseColour, maxB: number): void {
    this.root.hidden = mode === "off";
    if (mode === "off") return;
    const top = maxB > 0 && Number.isFinite(maxB) ? maxB : 1;
    this.title.textContent = `radiosity B, ${mode === "log" ? "log" : "linear"} scale`;
    const labels: { t: number; text: string }[] = [];
    if (mode === "linear") {
      for (let i = 0; i <= 4; i++) labels.push({ t: i / 4, text: formatValue((top * i) / 4) });
    } else {
      for (let d = 0; d <= LOG_DECADES; d++) {
        labels.push({ t: d / LOG_DECADES, text: formatValue(top * Math.pow(10, d - LOG_DECADES)) });
      }
    }
    this.ticks.replaceChildren(
      ...labels.map(({ t, text }) => {
        const s = document.createElement("span");
        s.textContent = text;
        s.style.left = `${(t * 100).toFixed(2)}%`;
        return s;
      }),
    );
  }
}
