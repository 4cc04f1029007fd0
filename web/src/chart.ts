// Convergence chart: log10 of the unshot power (over the emitted power) against iterations (shots)
// of the current solve, drawn on a 2D canvas.

export class ConvergenceChart {
  private points: { it: number; log: number }[] = [];
  private readonly ctx: CanvasRenderingContext2D;
  private pending = false;

  constructor(private readonly canvas: HTMLCanvasElement) {
    const ctx = canvas.getContext("2d");
    if (!ctx) throw new Error("no 2D canvas");
    this.ctx = ctx;
    this.draw();
  }

  reset(): void {
    this.points = [];
    this.schedule();
  }

  add(iteration: number, unshot: number): void {
    const log = Math.log10(Math.max(unshot, 1e-12));
    const last = this.points[this.points.length - 1];
    if (last && last.it === iteration) {
      last.log = log;
    } else {
      this.points.push({ it: iteration, log });
    }
    // keep the chart light: thin out very long solves
    if (this.points.length > 4000) this.points = this.points.filter((_, i) => i % 2 === 0 || i === this.points.length - 1);
    this.schedule();
  }

  private schedule(): void {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  }

  draw(): void {
    const { canvas, ctx } = this;
    const dpr = window.devicePixelRatio || 1;
    const cssW = canvas.clientWidth || 260;
    const cssH = canvas.clientHeight || 120;
    if (canvas.width !== Math.round(cssW * dpr) || canvas.height !== Math.round(cssH * dpr)) {
      canvas.width = Math.round(cssW * dpr);
      canvas.height = Math.round(cssH * dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, cssW, cssH);
    const left = 34;
    const right = 8;
    const top = 8;
    const bottom = 18;
    const w = cssW - left - right;
    const h = cssH - top - bottom;

    const pts = this.points;
    const maxIt = Math.max(1, ...pts.map((p) => p.it));
    let lo = Math.min(-1, ...pts.map((p) => p.log));
    let hi = Math.max(0, ...pts.map((p) => p.log));
    lo = Math.floor(lo);
    hi = Math.ceil(hi);
    if (hi - lo < 1) lo = hi - 1;

    const x = (it: number) => left + (it / maxIt) * w;
    const y = (l: number) => top + ((hi - l) / (hi - lo)) * h;

    ctx.font = "10px system-ui, sans-serif";
    ctx.textBaseline = "middle";
    ctx.strokeStyle = "rgba(255,255,255,0.08)";
    ctx.fillStyle = "rgba(230,235,245,0.6)";
    ctx.lineWidth = 1;
    const step = Math.max(1, Math.ceil((hi - lo) / 5));
    for (let d = hi; d >= lo; d -= step) {
      const yy = Math.round(y(d)) + 0.5;
      ctx.beginPath();
      ctx.moveTo(left, yy);
      ctx.lineTo(left + w, yy);
      ctx.stroke();
      ctx.textAlign = "right";
      ctx.fillText(d === 0 ? "1" : `1e${d}`, left - 4, yy);
    }
    ctx.textAlign = "left";
    ctx.textBaseline = "alphabetic";
    ctx.fillText("0", left, cssH - 5);
    ctx.textAlign = "right";
    ctx.fillText(`${maxIt} shots`, left + w, cssH - 5);

    if (pts.length === 0) {
      ctx.textAlign = "center";
      ctx.fillText("waiting for frames…", left + w / 2, top + h / 2);
      return;
    }
    ctx.strokeStyle = "#5fb3ff";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    pts.forEach((p, i) => {
      if (i === 0) ctx.moveTo(x(p.it), y(p.log));
      else ctx.lineTo(x(p.it), y(p.log));
    });
    ctx.stroke();
    const last = pts[pts.length - 1];
    ctx.fillStyle = "#5fb3ff";
    ctx.beginPath();
    ctx.arc(x(last.it), y(last.log), 2.5, 0, Math.PI * 2);
    ctx.fill();
  }
}
