// The WebSocket of server messages (`/api/live`), reconnected with exponential backoff.

import type { ServerMessage } from "./api";

export interface LiveHandlers {
  message(msg: ServerMessage): void;
  /** Connected (true) or lost, with the delay before the next try in ms (false). */
  state(connected: boolean, retryMs: number): void;
}

export class Live {
  private ws: WebSocket | null = null;
  private delay = 500;
  private timer: number | undefined;
  private closed = false;

  constructor(
    private readonly url: string,
    private readonly handlers: LiveHandlers,
  ) {
    this.connect();
  }

  private connect(): void {
    if (this.closed) return;
    let ws: WebSocket;
    try {
      ws = new WebSocket(this.url);
    } catch {
      this.retry();
      return;
    }
    this.ws = ws;
    ws.onopen = () => {
      this.delay = 500;
      this.handlers.state(true, 0);
    };
    ws.onmessage = (ev: MessageEvent) => {
      if (typeof ev.data !== "string") return;
      let msg: ServerMessage;
      try {
        msg = JSON.parse(ev.data) as ServerMessage;
      } catch {
        return;
      }
      if (msg && typeof msg === "object" && typeof msg.type === "string") this.handlers.message(msg);
    };
    ws.onclose = () => {
      if (this.ws === ws) {
        this.ws = null;
        this.retry();
      }
    };
    ws.onerror = () => {
      // onclose follows and schedules the retry
    };
  }

  private retry(): void {
    if (this.closed) return;
    const wait = this.delay;
    this.delay = Math.min(this.delay * 2, 10_000);
    this.handlers.state(false, wait);
    window.clearTimeout(this.timer);
    this.timer = window.setTimeout(() => this.connect(), wait);
  }

  close(): void {
    this.closed = true;
    window.clearTimeout(this.timer);
    this.ws?.close();
    this.ws = null;
  }
}
