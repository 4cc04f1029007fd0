// Vite configuration of the `radiosity serve` page.
//
// The Rust build runs `npm ci && npm run build -- --outDir <dir> --emptyOutDir` and compiles the
// result into the binary; the server answers `/` and `/index.html` with index.html and
// `/assets/<file>` with the rest, so everything must land in index.html + assets/ (no public/
// folder, no external URLs).
//
// `npm run dev` serves the page with hot reload and forwards /api (HTTP and WebSocket) to a
// running `radiosity serve` (RADIOSITY_URL, default http://127.0.0.1:8080). The server checks Host
// and Origin, so the proxy rewrites both to the server's own.
import { defineConfig } from "vite";

const target = process.env.RADIOSITY_URL ?? "http://127.0.0.1:8080";

export default defineConfig({
  base: "./",
  publicDir: false,
  build: {
    outDir: "dist",
    assetsDir: "assets",
    target: "es2022",
    chunkSizeWarningLimit: 1500,
    sourcemap: false,
  },
  server: {
    proxy: {
      "/api": {
        target,
        ws: true,
        changeOrigin: true,
        headers: { origin: target.replace(/\/$/, "") },
      },
    },
  },
});
