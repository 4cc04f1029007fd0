// The 3D view: renderer, camera and orbit controls, the solution mesh and its element wireframe.

import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import type { ImageCamera, MeshInfo, SceneInfo, ToneMapping } from "./api";
import {
  backFragmentShader,
  backVertexShader,
  fragmentShader,
  postFragmentShader,
  postVertexShader,
  TONE_CODES,
  vertexShader,
  wireFragmentShader,
  wireVertexShader,
} from "./shaders";

export type FalseColour = "off" | "linear" | "log";

/** Decades below the maximum shown by the log false-colour scale. */
export const LOG_DECADES = 3;

export class View {
  readonly renderer: THREE.WebGLRenderer;
  readonly camera: THREE.PerspectiveCamera;
  private controls: OrbitControls | null = null;
  private readonly scene = new THREE.Scene();
  private readonly material: THREE.ShaderMaterial;
  private readonly backMaterial: THREE.ShaderMaterial;
  private readonly wireMaterial: THREE.ShaderMaterial;
  private geometry: THREE.BufferGeometry | null = null;
  private wireGeometry: THREE.BufferGeometry | null = null;
  private mesh: THREE.Mesh | null = null;
  private backMesh: THREE.Mesh | null = null;
  private wire: THREE.LineSegments | null = null;
  private radiance: THREE.BufferAttribute | null = null;
  private sceneInfo: SceneInfo | null = null;
  private center = new THREE.Vector3();
  private diagonal = 1;
  private dirty = true;
  private wireVisible = false;
  /** Linear radiance target (multisampled, half float) and the display pass over it; null
   *  where float targets do not work (the mesh shader then tone maps directly). */
  private target: THREE.WebGLRenderTarget | null = null;
  private readonly postScene = new THREE.Scene();
  private readonly postCamera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
  private postMaterial: THREE.ShaderMaterial | null = null;
  private readonly display = {
    exposureScale: { value: 1 },
    tone: { value: 0 },
    falseColour: { value: 0 },
    maxB: { value: 1 },
    logDecades: { value: LOG_DECADES },
  };
  /** Whether the linear-radiance resolve is used (see shaders.ts). */
  readonly linearResolve: boolean;
  /** Number of times the canvas was drawn (for tests: a value after a change means it is on screen). */
  drawn = 0;

  constructor(
    readonly canvas: HTMLCanvasElement,
    options: { linearResolve?: boolean } = {},
  ) {
    this.renderer = new THREE.WebGLRenderer({
      canvas,
      antialias: true,
      preserveDrawingBuffer: true,
      alpha: false,
      powerPreference: "high-performance",
    });
    this.renderer.toneMapping = THREE.NoToneMapping;
    this.renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
    this.renderer.setClearColor(0x000000, 1);
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.1, 1000);

    const ext = this.renderer.extensions;
    this.linearResolve =
      options.linearResolve !== false && (ext.has("EXT_color_buffer_float") || ext.has("EXT_color_buffer_half_float"));
    this.material = new THREE.ShaderMaterial({
      vertexShader,
      fragmentShader,
      uniforms: this.display,
      defines: this.linearResolve ? { LINEAR_OUT: 1 } : {},
      side: THREE.FrontSide,
    });
    if (this.linearResolve) {
      this.target = new THREE.WebGLRenderTarget(1, 1, {
        type: THREE.HalfFloatType,
        format: THREE.RGBAFormat,
        samples: 4,
        depthBuffer: true,
        stencilBuffer: false,
        minFilter: THREE.NearestFilter,
        magFilter: THREE.NearestFilter,
        generateMipmaps: false,
      });
      this.postMaterial = new THREE.ShaderMaterial({
        vertexShader: postVertexShader,
        fragmentShader: postFragmentShader,
        uniforms: { ...this.display, radianceTex: { value: this.target.texture } },
        depthTest: false,
        depthWrite: false,
      });
      const tri = new THREE.BufferGeometry();
      tri.setAttribute("position", new THREE.BufferAttribute(new Float32Array([-1, -1, 0, 3, -1, 0, -1, 3, 0]), 3));
      const quad = new THREE.Mesh(tri, this.postMaterial);
      quad.frustumCulled = false;
      this.postScene.add(quad);
    }
    // Back faces are drawn black and pushed back a little: the back of a one-sided polygon hides
    // what lies behind it, as in the CLI, while the coincident front face of a two-sided
    // polygon's other side wins the depth test. Only the back faces are offset: offsetting the
    // front faces too pushes a grazing face (a block's top) behind the back face that shares
    // its far edge, a dark line along silhouettes.
    this.backMaterial = new THREE.ShaderMaterial({
      vertexShader: backVertexShader,
      fragmentShader: backFragmentShader,
      side: THREE.BackSide,
      defines: this.linearResolve ? { LINEAR_OUT: 1 } : {},
      polygonOffset: true,
      polygonOffsetFactor: 1,
      polygonOffsetUnits: 4,
    });
    // The element edges lie on the surfaces: they are pulled towards the eye by 0.1% of their
    // distance (their projection does not move) so they win the depth test.
    this.wireMaterial = new THREE.ShaderMaterial({
      vertexShader: wireVertexShader,
      fragmentShader: wireFragmentShader,
      uniforms: { colour: { value: new THREE.Vector4(0.02, 0.024, 0.035, 0.5) } },
      transparent: true,
      depthWrite: false,
    });

    this.resize();
    this.renderer.setAnimationLoop(() => this.tick());
  }

  resize(): void {
    const w = Math.max(1, this.canvas.clientWidth || window.innerWidth);
    const h = Math.max(1, this.canvas.clientHeight || window.innerHeight);
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(w, h, false);
    if (this.target) {
      const size = this.renderer.getDrawingBufferSize(new THREE.Vector2());
      this.target.setSize(size.x, size.y);
    }
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  /** Camera and bounds of a (new) scene; `resetCamera` also moves to the scene's camera. */
  setScene(info: SceneInfo, resetCamera: boolean): void {
    const first = this.sceneInfo === null;
    this.sceneInfo = info;
    const min = new THREE.Vector3(...info.bounds.min);
    const max = new THREE.Vector3(...info.bounds.max);
    this.center.copy(min).add(max).multiplyScalar(0.5);
    this.diagonal = Math.max(min.distanceTo(max), 1e-6);
    if (first || resetCamera) this.resetView();
    this.dirty = true;
  }

  /** The camera of the view for the server's renderer: the canvas's drawing size, scaled down
   *  to `maxSide` pixels on its longer side. */
  imageCamera(maxSide: number): ImageCamera {
    const size = this.renderer.getDrawingBufferSize(new THREE.Vector2());
    const scale = Math.min(1, maxSide / Math.max(size.x, size.y, 1));
    const target = this.controls ? this.controls.target : this.center;
    const p = this.camera.position;
    const u = this.camera.up;
    return {
      eye: [p.x, p.y, p.z],
      look_at: [target.x, target.y, target.z],
      up: [u.x, u.y, u.z],
      fov: this.camera.fov,
      width: Math.max(1, Math.round(size.x * scale)),
      height: Math.max(1, Math.round(size.y * scale)),
    };
  }

  /** Back to the scene's camera (also the first view). */
  resetView(): void {
    const info = this.sceneInfo;
    if (!info) return;
    const c = info.camera;
    this.camera.fov = c.fov_y_deg;
    this.camera.up.set(...c.up).normalize();
    this.camera.position.set(...c.eye);
    this.camera.lookAt(new THREE.Vector3(...c.look_at));
    // OrbitControls takes its orbit axis from camera.up when made: make them again
    this.controls?.dispose();
    const controls = new OrbitControls(this.camera, this.canvas);
    controls.target.set(...c.look_at);
    controls.enablePan = true;
    controls.enableZoom = true;
    controls.enableDamping = false;
    controls.screenSpacePanning = true;
    controls.zoomToCursor = false;
    controls.addEventListener("change", () => {
      this.dirty = true;
    });
    controls.update();
    this.controls = controls;
    this.updateClipping();
    this.dirty = true;
  }

  /** The mesh of a generation; radiance starts at zero until the first frame. */
  setMesh(mesh: MeshInfo): void {
    const nv = Math.floor(mesh.positions.length / 3);
    const positions = new Float32Array(mesh.positions);
    const geometry = new THREE.BufferGeometry();
    const pos = new THREE.BufferAttribute(positions, 3);
    geometry.setAttribute("position", pos);
    const radiance = new THREE.BufferAttribute(new Float32Array(nv * 3), 3);
    radiance.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute("radiance", radiance);
    const big = nv > 65535;
    geometry.setIndex(new THREE.BufferAttribute(big ? new Uint32Array(mesh.indices) : new Uint16Array(mesh.indices), 1));
    geometry.computeBoundingSphere();

    const wireGeometry = new THREE.BufferGeometry();
    wireGeometry.setAttribute("position", pos);
    wireGeometry.setIndex(new THREE.BufferAttribute(big ? new Uint32Array(mesh.wire) : new Uint16Array(mesh.wire), 1));

    this.disposeMesh();
    this.geometry = geometry;
    this.wireGeometry = wireGeometry;
    this.radiance = radiance;
    this.mesh = new THREE.Mesh(geometry, this.material);
    this.backMesh = new THREE.Mesh(geometry, this.backMaterial);
    this.wire = new THREE.LineSegments(wireGeometry, this.wireMaterial);
    this.wire.visible = this.wireVisible;
    this.mesh.frustumCulled = false;
    this.backMesh.frustumCulled = false;
    this.wire.frustumCulled = false;
    this.wire.renderOrder = 1;
    this.scene.add(this.backMesh, this.mesh, this.wire);
    this.dirty = true;
  }

  private disposeMesh(): void {
    for (const o of [this.mesh, this.backMesh, this.wire]) if (o) this.scene.remove(o);
    this.geometry?.dispose();
    this.wireGeometry?.dispose();
    this.mesh = this.backMesh = this.wire = null;
    this.geometry = this.wireGeometry = null;
    this.radiance = null;
  }

  /** Vertices of the current mesh (0 without one). */
  get vertexCount(): number {
    return this.radiance ? this.radiance.count : 0;
  }

  /** New per-vertex radiance (3 per vertex); false when it does not fit the mesh. */
  setRadiance(values: number[]): boolean {
    const attr = this.radiance;
    if (!attr || values.length !== attr.array.length) return false;
    (attr.array as Float32Array).set(values);
    attr.needsUpdate = true;
    this.dirty = true;
    return true;
  }

  setExposure(stops: number): void {
    this.display.exposureScale.value = Math.pow(2, stops);
    this.dirty = true;
  }

  setTone(tone: ToneMapping): void {
    this.display.tone.value = TONE_CODES[tone] ?? 0;
    this.dirty = true;
  }

  setFalseColour(mode: FalseColour, maxB: number): void {
    this.display.falseColour.value = mode === "off" ? 0 : mode === "linear" ? 1 : 2;
    this.display.maxB.value = maxB > 0 && Number.isFinite(maxB) ? maxB : 1;
    this.dirty = true;
  }

  setWireframe(on: boolean): void {
    this.wireVisible = on;
    if (this.wire) this.wire.visible = on;
    this.dirty = true;
  }

  /** Near and far planes from the scene bounds and the camera's distance to them. */
  private updateClipping(): void {
    const d = this.camera.position.distanceTo(this.center);
    const far = d + this.diagonal * 2;
    const near = Math.max(this.diagonal * 1e-3, d - this.diagonal * 1.5, far * 1e-5);
    if (near !== this.camera.near || far !== this.camera.far) {
      this.camera.near = near;
      this.camera.far = far;
      this.camera.updateProjectionMatrix();
    }
  }

  invalidate(): void {
    this.dirty = true;
  }

  private tick(): void {
    if (!this.dirty) return;
    this.dirty = false;
    this.updateClipping();
    if (this.target) {
      this.renderer.setRenderTarget(this.target);
      this.renderer.setClearColor(0x000000, 0);
      this.renderer.render(this.scene, this.camera);
      this.renderer.setRenderTarget(null);
      this.renderer.setClearColor(0x000000, 1);
      this.renderer.render(this.postScene, this.postCamera);
    } else {
      this.renderer.render(this.scene, this.camera);
    }
    this.drawn++;
  }
}
