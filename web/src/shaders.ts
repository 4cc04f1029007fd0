// Shaders of the solution mesh. The display pipeline is the CLI's (crates/radiosity/src/render):
// per channel v = L · 2^exposure, tone map (clamp | Reinhard | ACES), sRGB encode, written as is
// (three's colour-space and tone-mapping chunks are not included, and the renderer outputs
// linear-sRGB, so three does not convert anything).
//
// Where float render targets work, the mesh is drawn as linear radiance into a 4× multisampled
// half-float target; its resolve averages the samples of each pixel in linear radiance — the
// CLI's box filter of its samples, before tone mapping — and a full-screen pass then applies
// exposure, tone mapping and sRGB per pixel. Otherwise the mesh shader applies them itself and
// the canvas's MSAA averages after the encoding (brighter edges of over-exposed emitters differ).

export const TONE_CODES = { clamp: 0, reinhard: 1, aces: 2 } as const;

export const vertexShader = /* glsl */ `
attribute vec3 radiance;
varying vec3 vRadiance;
void main() {
  vRadiance = radiance;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}
`;

// Exposure, tone mapping, sRGB and false colour of a linear radiance L.
const displayChunk = /* glsl */ `
uniform float exposureScale;   // 2^exposure
uniform int tone;              // 0 clamp, 1 reinhard, 2 aces
uniform int falseColour;       // 0 off, 1 linear, 2 log
uniform float maxB;            // top of the false-colour scale (radiosity B)
uniform float logDecades;      // decades shown by the log scale

vec3 toneMap(vec3 v) {
  vec3 x = max(v, vec3(0.0));
  if (tone == 1) return x / (vec3(1.0) + x);
  if (tone == 2) return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
  return min(x, vec3(1.0));
}

float srgb1(float x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

vec3 srgbEncode(vec3 x) {
  return vec3(srgb1(x.r), srgb1(x.g), srgb1(x.b));
}

// Turbo (Mikhailov 2019), polynomial approximation; its output is display (sRGB) values.
vec3 turbo(float x) {
  const vec4 kr4 = vec4(0.13572138, 4.61539260, -42.66032258, 132.13108234);
  const vec4 kg4 = vec4(0.09140261, 2.19418839, 4.84296658, -14.18503333);
  const vec4 kb4 = vec4(0.10667330, 12.64194608, -60.58204836, 110.36276771);
  const vec2 kr2 = vec2(-152.94239396, 59.28637943);
  const vec2 kg2 = vec2(4.27729857, 2.82956604);
  const vec2 kb2 = vec2(-89.90310912, 27.34824973);
  x = clamp(x, 0.0, 1.0);
  vec4 v4 = vec4(1.0, x, x * x, x * x * x);
  vec2 v2 = v4.zw * v4.z;
  return clamp(vec3(dot(v4, kr4) + dot(v2, kr2), dot(v4, kg4) + dot(v2, kg2), dot(v4, kb4) + dot(v2, kb2)), 0.0, 1.0);
}

vec3 display(vec3 radiance) {
  if (falseColour != 0) {
    // radiosity B = pi L, luminance weights of Rec. 709
    float b = 3.14159265358979 * dot(max(radiance, vec3(0.0)), vec3(0.2126, 0.7152, 0.0722));
    float top = max(maxB, 1e-30);
    float t;
    if (falseColour == 1) {
      t = b / top;
    } else {
      t = b <= 0.0 ? 0.0 : (log(b / top) / log(10.0) + logDecades) / logDecades;
    }
    return turbo(t);
  }
  return srgbEncode(toneMap(radiance * exposureScale));
}
`;

/** The mesh: display colours directly, or (LINEAR_OUT) linear radiance for the resolve pass. */
export const fragmentShader = /* glsl */ `
precision highp float;
${displayChunk}
varying vec3 vRadiance;
void main() {
#ifdef LINEAR_OUT
  gl_FragColor = vec4(vRadiance, 1.0);
#else
  gl_FragColor = vec4(display(vRadiance), 1.0);
#endif
}
`;

/** The display pass over the resolved (box-filtered) linear radiance, one texel per pixel. */
export const postVertexShader = /* glsl */ `
void main() {
  gl_Position = vec4(position.xy, 0.0, 1.0);
}
`;

export const postFragmentShader = /* glsl */ `
precision highp float;
${displayChunk}
uniform sampler2D radianceTex;
void main() {
  // alpha: the coverage by front faces (the background and back faces leave 0)
  vec4 L = texelFetch(radianceTex, ivec2(gl_FragCoord.xy), 0);
  if (falseColour != 0) {
    gl_FragColor = vec4(L.a > 0.0 ? display(L.rgb / L.a) * min(L.a, 1.0) : vec3(0.0), 1.0);
  } else {
    gl_FragColor = vec4(display(L.rgb), 1.0);
  }
}
`;

/** Back faces: the CLI sees nothing through the back of a one-sided polygon (black). */
export const backFragmentShader = /* glsl */ `
precision highp float;
void main() {
#ifdef LINEAR_OUT
  gl_FragColor = vec4(0.0);
#else
  gl_FragColor = vec4(0.0, 0.0, 0.0, 1.0);
#endif
}
`;

export const backVertexShader = /* glsl */ `
void main() {
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}
`;

/** Element edges: pulled towards the eye by 0.1% of their distance, same projection. */
export const wireVertexShader = /* glsl */ `
void main() {
  vec4 mv = modelViewMatrix * vec4(position, 1.0);
  mv.xyz *= 0.999;
  gl_Position = projectionMatrix * mv;
}
`;

export const wireFragmentShader = /* glsl */ `
precision highp float;
uniform vec4 colour;
void main() {
  gl_FragColor = colour;
}
`;

/** The same turbo polynomial on the CPU (for the legend). Returns sRGB bytes. */
export function turbo(x: number): [number, number, number] {
  const t = Math.min(1, Math.max(0, x));
  const t2 = t * t;
  const t3 = t2 * t;
  const t4 = t2 * t2;
  const t5 = t4 * t;
  const c = (a: number[]) => a[0] + a[1] * t + a[2] * t2 + a[3] * t3 + a[4] * t4 + a[5] * t5;
  const r = c([0.13572138, 4.6153926, -42.66032258, 132.13108234, -152.94239396, 59.28637943]);
  const g = c([0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604]);
  const b = c([0.1066733, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973]);
  const q = (v: number) => Math.round(Math.min(1, Math.max(0, v)) * 255);
  return [q(r), q(g), q(b)];
}
