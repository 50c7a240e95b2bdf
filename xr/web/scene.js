// The scene both omnidp pages draw (the WebXR page, the dataset viewer), in plain WebGL2.
// Frames: F is omnidp's floor frame (z up, x the robot's heading, origin on the floor under the
// pelvis); GL/WebXR axes are y up, -z forward. The cloud is drawn through floor_T_lidar.
const F_TO_GL = new Float32Array([0, 0, -1, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1]);  // column-major

function mul(a, b) {  // column-major 4x4
  const o = new Float32Array(16);
  for (let c = 0; c < 4; c++)
    for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
  return o;
}
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), nf = 1 / (near - far);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0]);
}
function lookAt(eye, at, up) {
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
  return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
}
function translation(x, y, z) { return new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, x, y, z, 1]); }
function rotationY(a) { const c = Math.cos(a), s = Math.sin(a); return new Float32Array([c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, 0, 0, 0, 1]); }
function scaling(x, y, z) { return new Float32Array([x, 0, 0, 0, 0, y, 0, 0, 0, 0, z, 0, 0, 0, 0, 1]); }

// The colour of a point at height h [m] above the floor (shared by the shader and the tests).
const COLOUR_STOPS = [[0.0, [0.20, 0.30, 1.00]], [0.4, [0.00, 0.85, 0.95]], [0.8, [0.20, 0.95, 0.20]],
                      [1.2, [1.00, 0.90, 0.10]], [1.8, [1.00, 0.25, 0.15]]];
function colourFor(h) {
  const s = COLOUR_STOPS;
  if (h <= s[0][0]) return s[0][1];
  for (let i = 1; i < s.length; i++)
    if (h <= s[i][0]) {
      const t = (h - s[i - 1][0]) / (s[i][0] - s[i - 1][0]);
      return s[i - 1][1].map((v, k) => v + (s[i][1][k] - v) * t);
    }
  return s[s.length - 1][1];
}
const COLOUR_GLSL = `
vec3 colourFor(float h) {
  ${COLOUR_STOPS.map((s, i) => `const vec3 c${i} = vec3(${s[1].map((v) => v.toFixed(3)).join(",")});`).join("\n  ")}
  if (h <= ${COLOUR_STOPS[0][0].toFixed(3)}) return c0;
  ${COLOUR_STOPS.slice(1).map((s, i) => `if (h <= ${s[0].toFixed(3)}) return mix(c${i}, c${i + 1}, (h - ${COLOUR_STOPS[i][0].toFixed(3)}) / ${(s[0] - COLOUR_STOPS[i][0]).toFixed(3)});`).join("\n  ")}
  return c${COLOUR_STOPS.length - 1};
}`;

function compile(gl, vs, fs) {
  const p = gl.createProgram();
  for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
    const s = gl.createShader(type);
    gl.shaderSource(s, "#version 300 es\nprecision highp float;\n" + src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error("shader: " + gl.getShaderInfoLog(s));
    gl.attachShader(p, s);
  }
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error("shader link: " + gl.getProgramInfoLog(p));
  const u = {};
  for (let i = 0; i < gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS); i++) {
    const name = gl.getActiveUniform(p, i).name;
    u[name] = gl.getUniformLocation(p, name);
  }
  return { p, u };
}

class Renderer {
  constructor(gl) {
    this.gl = gl;
    // Points: int16 LiDAR-frame positions, scaled, placed by floor_T_lidar, coloured by height.
    this.points = compile(gl, `
      layout(location = 0) in vec3 q;
      uniform mat4 viewProj, toGl, floorFromLidar; uniform float scale, pointPx, byDistance;
      out vec3 colour;
      ${COLOUR_GLSL}
      void main() {
        vec4 f = floorFromLidar * vec4(q * scale, 1.0);
        // By height over the floor, or by distance from the LiDAR (0..1.3 m over the same ramp).
        colour = colourFor(byDistance > 0.5 ? length(q * scale) * 1.4 : f.z);
        gl_Position = viewProj * toGl * f;
        gl_PointSize = clamp(pointPx / max(gl_Position.w, 0.1), 1.5, 6.0);
      }`, `
      in vec3 colour; out vec4 o;
      void main() { o = vec4(colour, 1.0); }`);
    // Lines and markers: positions in F with a colour each.
    this.lines = compile(gl, `
      layout(location = 0) in vec3 p; layout(location = 1) in vec3 c;
      uniform mat4 viewProj, toGl; uniform float pointPx;
      out vec3 colour;
      void main() { colour = c; gl_Position = viewProj * toGl * vec4(p, 1.0); gl_PointSize = clamp(pointPx / max(gl_Position.w, 0.1), 4.0, 24.0); }`, `
      in vec3 colour; out vec4 o;
      void main() { o = vec4(colour, 1.0); }`);
    // The HUD: a textured quad.
    this.quad = compile(gl, `
      layout(location = 0) in vec2 p;
      uniform mat4 mvp; out vec2 uv;
      void main() { uv = vec2(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5); gl_Position = mvp * vec4(p, 0.0, 1.0); }`, `
      in vec2 uv; uniform sampler2D tex; out vec4 o;
      void main() { o = texture(tex, uv); }`);
    this.cloudVao = gl.createVertexArray();
    this.cloudBuf = gl.createBuffer();
    gl.bindVertexArray(this.cloudVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.cloudBuf);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.SHORT, false, 0, 0);
    this.cloudCount = 0;
    this.cloudScale = 0.001;
    this.lineVao = gl.createVertexArray();
    this.lineBuf = gl.createBuffer();
    gl.bindVertexArray(this.lineVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuf);
    gl.enableVertexAttribArray(0);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 24, 0);
    gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 24, 12);
    this.quadVao = gl.createVertexArray();
    gl.bindVertexArray(this.quadVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    this.hudTex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.hudTex);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }
  uploadCloud(c) {
    const gl = this.gl;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.cloudBuf);
    gl.bufferData(gl.ARRAY_BUFFER, c.points, gl.DYNAMIC_DRAW);
    this.cloudCount = c.count;
    this.cloudScale = c.scale;
  }
  uploadHud(canvas) {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, this.hudTex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, canvas);
  }
  // One view: viewProj maps GL world (WebXR local-floor, or the monitor's scene) to clip space;
  // anchor places F in it.
  // what: { floorFromLidar (16 numbers; null: no cloud drawn), lines, markers (Float32Array of
  // [x y z r g b] per vertex, in F), byDistance (colour by distance from the LiDAR, not height) }.
  drawScene(viewProj, anchor, pointPx, what) {
    const gl = this.gl;
    gl.enable(gl.DEPTH_TEST);
    const toGl = mul(anchor, F_TO_GL);
    if (this.cloudCount > 0 && what.floorFromLidar) {
      gl.useProgram(this.points.p);
      gl.uniformMatrix4fv(this.points.u.viewProj, false, viewProj);
      gl.uniformMatrix4fv(this.points.u.toGl, false, toGl);
      gl.uniformMatrix4fv(this.points.u.floorFromLidar, false, new Float32Array(what.floorFromLidar));
      gl.uniform1f(this.points.u.scale, this.cloudScale);
      gl.uniform1f(this.points.u.pointPx, pointPx);
      gl.uniform1f(this.points.u.byDistance, what.byDistance ? 1 : 0);
      gl.bindVertexArray(this.cloudVao);
      gl.drawArrays(gl.POINTS, 0, this.cloudCount);
    }
    const { lines, markers } = what;
    gl.useProgram(this.lines.p);
    gl.uniformMatrix4fv(this.lines.u.viewProj, false, viewProj);
    gl.uniformMatrix4fv(this.lines.u.toGl, false, toGl);
    gl.uniform1f(this.lines.u.pointPx, pointPx * 3);
    gl.bindVertexArray(this.lineVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuf);
    gl.bufferData(gl.ARRAY_BUFFER, lines, gl.STREAM_DRAW);
    gl.drawArrays(gl.LINES, 0, lines.length / 6);
    if (markers.length) {
      gl.bufferData(gl.ARRAY_BUFFER, markers, gl.STREAM_DRAW);
      gl.drawArrays(gl.POINTS, 0, markers.length / 6);
    }
    gl.bindVertexArray(null);
  }
  drawHud(mvp) {
    const gl = this.gl;
    gl.disable(gl.DEPTH_TEST);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    gl.useProgram(this.quad.p);
    gl.uniformMatrix4fv(this.quad.u.mvp, false, mvp);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.hudTex);
    gl.uniform1i(this.quad.u.tex, 0);
    gl.bindVertexArray(this.quadVao);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
    gl.bindVertexArray(null);
    gl.disable(gl.BLEND);
  }
}

// Lines of the floor grid (0.5 m, ±3 m) and the heading at F's origin, into `line(a, b, colour)`.
function floorLines(line) {
  const grey = [0.35, 0.35, 0.38];
  for (let i = -3; i <= 3; i += 0.5) { line([i, -3, 0], [i, 3, 0], grey); line([-3, i, 0], [3, i, 0], grey); }
  line([0, 0, 0.002], [0.4, 0, 0.002], [0.9, 0.9, 0.9]);  // the robot's heading
}

// Mouse orbit around a target in F for a canvas: drag to turn, wheel to zoom, double-click to go
// home. viewProj(): GL world (F through F_TO_GL) to clip space.
class Orbit {
  constructor(canvas, home) {
    this.canvas = canvas;
    this.home = home;
    this.reset();
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener("pointerup", () => { drag = null; });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      this.azimuth -= (e.clientX - drag.x) * 0.008;
      this.elevation = Math.max(-0.2, Math.min(1.5, this.elevation + (e.clientY - drag.y) * 0.008));
      drag = { x: e.clientX, y: e.clientY };
    });
    canvas.addEventListener("wheel", (e) => { e.preventDefault(); this.distance = Math.max(0.3, Math.min(20, this.distance * Math.exp(e.deltaY * 0.001))); }, { passive: false });
    canvas.addEventListener("dblclick", () => this.reset());
  }
  reset() { Object.assign(this, { ...this.home, target: [...this.home.target] }); }
  viewProj() {
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    const ce = Math.cos(this.elevation), t = this.target;
    // The eye behind the target (-x at azimuth 0), on a sphere; in F, then to GL.
    const eyeF = [t[0] - this.distance * ce * Math.cos(this.azimuth), t[1] - this.distance * ce * Math.sin(this.azimuth), t[2] + this.distance * Math.sin(this.elevation)];
    const g = (p) => [-p[1], p[2], -p[0]];
    return mul(perspective(60 * Math.PI / 180, w / Math.max(h, 1), 0.05, 100), lookAt(g(eyeF), g(t), [0, 1, 0]));
  }
}

// Where a point p (in F) lands on a canvas drawn with viewProj m: CSS pixels of the page.
function projectToCanvas(m, canvas, p) {
  const v = [-p[1], p[2], -p[0], 1];
  const c = [0, 1, 2, 3].map((r) => m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2] + m[12 + r] * v[3]);
  const rect = canvas.getBoundingClientRect();
  return { x: rect.left + (c[0] / c[3] * 0.5 + 0.5) * rect.width, y: rect.top + (0.5 - c[1] / c[3] * 0.5) * rect.height, w: c[3] };
}
