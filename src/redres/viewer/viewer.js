// redres viewer.html: a 3-D replay of a run, drawn with plain WebGL 1 (no library, no network).
// The scene (window.REDRES_SCENE, written by redres.viewer) holds primitive parts placed in
// moving frames, and per run the frames of every pose. Drag to turn, wheel to zoom,
// shift-drag to pan, double-click to reset the view.
"use strict";
(function () {
  const S = window.REDRES_SCENE;
  const canvas = document.getElementById("view");
  const gl = canvas.getContext("webgl", { alpha: false, antialias: true, preserveDrawingBuffer: true });
  const status = document.getElementById("status");
  if (!gl) {
    status.textContent = "This browser has no WebGL: the 3-D view cannot be drawn.";
    return;
  }

  // -- shaders: Lambert shading with a light at the eye, two-sided; lines unlit ---------------
  const VS = "attribute vec3 p; attribute vec3 n; uniform mat4 mvp; uniform mat4 model;" +
    "varying vec3 vn; void main(){ vn = mat3(model) * n; gl_Position = mvp * vec4(p, 1.0); }";
  const FS = "precision mediump float; varying vec3 vn; uniform vec4 color; uniform vec3 eye;" +
    "uniform float lit; void main(){ float d = abs(dot(normalize(vn), eye));" +
    "float k = mix(1.0, 0.38 + 0.62 * d, lit); gl_FragColor = vec4(color.rgb * k, color.a); }";
  function shader(type, src) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src);
    gl.compileShader(s);
    return s;
  }
  const prog = gl.createProgram();
  gl.attachShader(prog, shader(gl.VERTEX_SHADER, VS));
  gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, FS));
  gl.linkProgram(prog);
  gl.useProgram(prog);
  const loc = {
    p: gl.getAttribLocation(prog, "p"), n: gl.getAttribLocation(prog, "n"),
    mvp: gl.getUniformLocation(prog, "mvp"), model: gl.getUniformLocation(prog, "model"),
    color: gl.getUniformLocation(prog, "color"), eye: gl.getUniformLocation(prog, "eye"),
    lit: gl.getUniformLocation(prog, "lit"),
  };

  // -- meshes of the primitives (z is the axis of cylinders and capsules) ------------------------
  function buffers(pos, nrm, idx) {
    const make = (target, data) => {
      const b = gl.createBuffer();
      gl.bindBuffer(target, b);
      gl.bufferData(target, data, gl.STATIC_DRAW);
      return b;
    };
    return {
      p: make(gl.ARRAY_BUFFER, new Float32Array(pos)), n: make(gl.ARRAY_BUFFER, new Float32Array(nrm)),
      i: make(gl.ELEMENT_ARRAY_BUFFER, new Uint16Array(idx)), count: idx.length,
    };
  }
  // A surface of revolution about z: profile [(r, z, nr, nz)], seg slices around.
  function lathe(profile, seg) {
    const pos = [], nrm = [], idx = [];
    for (const [r, z, nr, nz] of profile) {
      for (let j = 0; j <= seg; j++) {
        const a = (2 * Math.PI * j) / seg, c = Math.cos(a), s = Math.sin(a);
        pos.push(r * c, r * s, z);
        nrm.push(nr * c, nr * s, nz);
      }
    }
    const w = seg + 1;
    for (let i = 0; i + 1 < profile.length; i++) {
      for (let j = 0; j < seg; j++) {
        const a = i * w + j, b = a + w;
        idx.push(a, b, a + 1, a + 1, b, b + 1);
      }
    }
    return buffers(pos, nrm, idx);
  }
  function arc(r, z0, from, to, steps, out) {
    for (let i = 0; i <= steps; i++) {
      const t = from + ((to - from) * i) / steps;
      out.push([r * Math.cos(t), z0 + r * Math.sin(t), Math.cos(t), Math.sin(t)]);
    }
  }
  function sphere(r) {
    const prof = [];
    arc(r, 0, -Math.PI / 2, Math.PI / 2, 12, prof);
    return lathe(prof, 24);
  }
  function capsule(r, len) {
    const prof = [];
    arc(r, 0, -Math.PI / 2, 0, 6, prof);
    arc(r, len, 0, Math.PI / 2, 6, prof);
    return lathe(prof, 24);
  }
  function cylinder(r, h) {
    const z0 = -h / 2, z1 = h / 2;
    return lathe([[0, z0, 0, -1], [r, z0, 0, -1], [r, z0, 1, 0], [r, z1, 1, 0],
      [r, z1, 0, 1], [0, z1, 0, 1]], 36);
  }
  function box(sx, sy, sz) {
    const pos = [], nrm = [], idx = [];
    const h = [sx / 2, sy / 2, sz / 2];
    for (let axis = 0; axis < 3; axis++) {
      for (const sign of [-1, 1]) {
        const u = (axis + 1) % 3, v = (axis + 2) % 3, base = pos.length / 3;
        for (const [a, b] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
          const p = [0, 0, 0], n = [0, 0, 0];
          p[axis] = sign * h[axis]; p[u] = a * h[u]; p[v] = b * h[v]; n[axis] = sign;
          pos.push(...p); nrm.push(...n);
        }
        idx.push(base, base + 1, base + 2, base, base + 2, base + 3);
      }
    }
    return buffers(pos, nrm, idx);
  }
  // A triangle mesh from base64 little-endian float32 vertices and uint32 faces, drawn
  // unindexed with one normal per face (no index-size limit, facets as in the file).
  function decode(text, Kind) {
    const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
    return new Kind(bytes.buffer);
  }
  function triangles(part) {
    const v = decode(part.vertices, Float32Array), f = decode(part.faces, Uint32Array);
    const pos = new Float32Array(f.length * 3), nrm = new Float32Array(f.length * 3);
    for (let t = 0; t < f.length; t += 3) {
      const p = [0, 1, 2].map((k) => [v[3 * f[t + k]], v[3 * f[t + k] + 1], v[3 * f[t + k] + 2]]);
      const n = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
      for (let k = 0; k < 3; k++) { pos.set(p[k], 3 * (t + k)); nrm.set(n, 3 * (t + k)); }
    }
    const make = (data) => { const b = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, b); gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW); return b; };
    return { p: make(pos), n: make(nrm), count: f.length, arrays: true };
  }
  function meshOf(part) {
    switch (part.shape) {
      case "mesh": return triangles(part);
      case "sphere": return sphere(part.radius);
      case "capsule": return capsule(part.radius, part.length);
      case "cylinder": return cylinder(part.radius, part.height);
      default: return box(part.size[0], part.size[1], part.size[2]);
    }
  }
  // A polyline as a tube of square section, one segment after another, so that drawing the
  // first 36*i indices draws the first i segments (the tool path up to pose i).
  function tube(points, r) {
    const pos = [], nrm = [], idx = [];
    for (let i = 0; i + 1 < points.length; i++) {
      const a = points[i], b = points[i + 1], d = norm(sub(b, a));
      const helper = Math.abs(d[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
      const u = norm(cross(helper, d)), v = cross(d, u);
      const base = pos.length / 3;
      for (const end of [a, b]) {
        for (let k = 0; k < 4; k++) {
          const t = (Math.PI / 2) * k, c = Math.cos(t), s = Math.sin(t);
          const n = [c * u[0] + s * v[0], c * u[1] + s * v[1], c * u[2] + s * v[2]];
          pos.push(end[0] + r * n[0], end[1] + r * n[1], end[2] + r * n[2]);
          nrm.push(...n);
        }
      }
      for (let k = 0; k < 4; k++) {
        const k1 = (k + 1) % 4;
        idx.push(base + k, base + 4 + k, base + k1, base + k1, base + 4 + k, base + 4 + k1);
      }
      idx.push(base, base + 1, base + 2, base, base + 2, base + 3); // ends closed
      idx.push(base + 4, base + 5, base + 6, base + 4, base + 6, base + 7);
    }
    if (pos.length / 3 <= 65535) return buffers(pos, nrm, idx);
    // A path of more than 8191 segments: 16-bit indices would wrap, so draw it unindexed.
    const fp = new Float32Array(idx.length * 3), fn = new Float32Array(idx.length * 3);
    idx.forEach((k, i) => { fp.set(pos.slice(3 * k, 3 * k + 3), 3 * i); fn.set(nrm.slice(3 * k, 3 * k + 3), 3 * i); });
    const make = (data) => { const b = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, b); gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW); return b; };
    return { p: make(fp), n: make(fn), count: idx.length, arrays: true };
  }
  // -- 4x4 matrices, column-major as WebGL wants them --------------------------------------------
  function mul(a, b) {
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
    return o;
  }
  function fromRows(m) { // 12 or 16 numbers, row-major, to column-major 4x4
    const o = new Float32Array(16);
    for (let r = 0; r < 3; r++) for (let c = 0; c < 4; c++) o[c * 4 + r] = m[r * 4 + c];
    o[15] = 1;
    return o;
  }
  const IDENTITY = fromRows([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]);
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function lookAt(eye, target, up) {
    const f = norm(sub(target, eye)), s = norm(cross(f, up)), u = cross(s, f);
    return new Float32Array([s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
      -dot(s, eye), -dot(u, eye), dot(f, eye), 1]);
  }
  function perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2), d = near - far;
    return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / d, -1,
      0, 0, (2 * far * near) / d, 0]);
  }

  // -- the scene ----------------------------------------------------------------------------------
  const parts = S.parts.map((part) => ({ ...part, mesh: meshOf(part), localM: fromRows(part.local) }));
  const runs = S.runs.map((run) => ({ ...run }));
  const state = { run: 0, pose: 0, show: { collision: true, clearance: true, paths: true, robot: true } };
  // Bounds of everything: the camera looks at their centre.
  const every = S.desired.concat(...runs.map((r) => r.tool));
  for (const run of runs) for (const frame of run.frames[0]) every.push([frame[3], frame[7], frame[11]]);
  for (const part of parts) if (part.frame < 0) every.push([part.local[3], part.local[7], part.local[11]]);
  const lo = [0, 1, 2].map((i) => Math.min(...every.map((p) => p[i])));
  const hi = [0, 1, 2].map((i) => Math.max(...every.map((p) => p[i])));
  const center = lo.map((v, i) => (v + hi[i]) / 2);
  const radius = Math.max(0.05, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
  const HOME = S.planar ? { az: -Math.PI / 2, el: 1.0, dist: 2.6 * radius } :
    { az: (-50 * Math.PI) / 180, el: (20 * Math.PI) / 180, dist: 2.8 * radius };
  const cam = { ...HOME, target: center.slice() };
  // The desired path is a wider translucent tube, the tool's path a thinner opaque one inside
  // it: where the tool follows the path, both show.
  const desired = tube(S.desired, 0.006 * radius);
  for (const run of runs) run.toolLine = tube(run.tool, 0.0035 * radius);
  const stop = sphere(0.012 * radius);

  function draw() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, w, h);
    gl.clearColor(1, 1, 1, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    const ce = Math.cos(cam.el);
    const dir = [ce * Math.cos(cam.az), ce * Math.sin(cam.az), Math.sin(cam.el)];
    const eye = cam.target.map((v, i) => v + cam.dist * dir[i]);
    const up = Math.abs(Math.sin(cam.el)) > 0.999 ? [0, 1, 0] : [0, 0, 1];
    const vp = mul(perspective(0.7, w / Math.max(1, h), cam.dist / 100, cam.dist * 10),
      lookAt(eye, cam.target, up));
    gl.uniform3fv(loc.eye, new Float32Array(dir));
    const run = runs[state.run];
    const frames = run.frames[Math.min(state.pose, run.frames.length - 1)];
    const visible = (part) => state.show[part.group === "shell" ? "clearance" : part.group] !== false;
    const opaque = parts.filter((p) => p.color[3] >= 1 && visible(p));
    const clear = parts.filter((p) => p.color[3] < 1 && visible(p));
    gl.depthMask(true);
    for (const part of opaque) drawPart(part, frames, vp);
    // A planar arm lies in one plane: its paths run along the obstacles' outlines, inside
    // their extruded walls, so they are drawn over everything (no depth to get wrong there).
    if (S.planar) gl.disable(gl.DEPTH_TEST);
    if (state.show.paths) {
      const shown = Math.min(state.pose, run.tool.length - 1);
      drawMesh(run.toolLine, IDENTITY, vp, TOOL, 36 * shown);
      if (run.poses < S.n_poses) { // where the run stopped: a red ball at its last tool point
        const t = run.tool[run.poses];
        drawMesh(stop, fromRows([1, 0, 0, t[0], 0, 1, 0, t[1], 0, 0, 1, t[2]]), vp, [0.85, 0, 0, 1]);
      }
    }
    gl.depthMask(false); // translucent parts last, without hiding each other
    if (state.show.paths) drawMesh(desired, IDENTITY, vp, [0.13, 0.4, 0.67, 0.55]);
    gl.enable(gl.DEPTH_TEST);
    for (const part of clear) drawPart(part, frames, vp);
    gl.depthMask(true);
  }
  const TOOL = [0.88, 0.51, 0.08, 1];
  function drawPart(part, frames, vp) {
    const placed = part.frame < 0 ? IDENTITY : fromRows(frames[part.frame]);
    drawMesh(part.mesh, mul(placed, part.localM), vp, part.color);
  }
  function drawMesh(m, model, vp, color, count) {
    gl.uniformMatrix4fv(loc.mvp, false, mul(vp, model));
    gl.uniformMatrix4fv(loc.model, false, model);
    gl.uniform4fv(loc.color, new Float32Array(color));
    gl.uniform1f(loc.lit, 1);
    gl.bindBuffer(gl.ARRAY_BUFFER, m.p);
    gl.enableVertexAttribArray(loc.p);
    gl.vertexAttribPointer(loc.p, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, m.n);
    gl.enableVertexAttribArray(loc.n);
    gl.vertexAttribPointer(loc.n, 3, gl.FLOAT, false, 0, 0);
    const n = count === undefined ? m.count : Math.min(m.count, count);
    if (m.arrays) { gl.drawArrays(gl.TRIANGLES, 0, n); return; }
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, m.i);
    if (n > 0) gl.drawElements(gl.TRIANGLES, n, gl.UNSIGNED_SHORT, 0);
  }

  // -- controls -------------------------------------------------------------------------------
  const slider = document.getElementById("pose");
  const play = document.getElementById("play");
  const methods = document.getElementById("method");
  function readout() {
    const run = runs[state.run];
    const i = Math.min(state.pose, run.poses);
    let text = `pose ${i} / ${S.n_poses}`;
    const c = run.clearance[i];
    if (c !== null && c !== undefined) {
      text += `, clearance ${(c * 1000).toFixed(2)} mm (${S.clearance_kind}; d0 ${(S.d0 * 1000).toFixed(1)} mm)`;
    }
    const link = run.link_clearance ? run.link_clearance[i] : null;
    if (link !== null && link !== undefined) text += `, whole links ${(link * 1000).toFixed(2)} mm`;
    if (run.unmet[i]) text += " \u2014 pose not met";
    if (i === run.poses && run.poses < S.n_poses) text += ` \u2014 the run stopped here`;
    status.textContent = text;
    status.className = run.unmet[i] ? "bad" : "";
    let missed = S.visuals_missed ? ` (${S.visuals_missed} URDF visual(s) or collision element(s) could not be drawn)` : "";
    const odd = S.obstacles_not_drawn || [];
    if (odd.length) missed += ` (obstacles not drawn: ${odd.join(", ")})`;
    document.getElementById("title").textContent = run.title + missed;
  }
  function setPose(i) {
    state.pose = Math.max(0, Math.min(runs[state.run].poses, i | 0));
    slider.value = String(state.pose);
    readout();
    draw();
  }
  function setRun(k) {
    state.run = k;
    slider.max = String(runs[k].poses);
    methods.value = String(k);
    setPose(state.pose);
  }
  slider.addEventListener("input", () => setPose(Number(slider.value)));
  let timer = null;
  play.addEventListener("click", () => {
    if (timer !== null) { clearInterval(timer); timer = null; play.textContent = "\u25b6 play"; return; }
    if (state.pose >= runs[state.run].poses) setPose(0);
    play.textContent = "\u275a\u275a pause";
    timer = setInterval(() => {
      if (state.pose >= runs[state.run].poses) { clearInterval(timer); timer = null; play.textContent = "\u25b6 play"; return; }
      setPose(state.pose + 1);
    }, 80);
  });
  for (const box of document.querySelectorAll("input[data-group]")) {
    box.addEventListener("change", () => { state.show[box.dataset.group] = box.checked; draw(); });
  }
  runs.forEach((run, k) => {
    const o = document.createElement("option");
    o.value = String(k);
    o.textContent = run.label;
    methods.appendChild(o);
  });
  methods.addEventListener("change", () => setRun(Number(methods.value)));
  if (runs.length < 2) methods.style.display = "none";

  let drag = null;
  canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey }; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const k = cam.dist / canvas.clientHeight;
      const right = [-Math.sin(cam.az), Math.cos(cam.az), 0];
      cam.target = cam.target.map((v, i) => v - k * dx * right[i] + (i === 2 ? k * dy : 0));
    } else {
      cam.az -= dx * 0.01;
      cam.el = Math.max(-1.55, Math.min(1.55, cam.el + dy * 0.01));
    }
    draw();
  });
  canvas.addEventListener("wheel", (e) => { e.preventDefault(); cam.dist *= Math.exp(e.deltaY * 0.001); draw(); }, { passive: false });
  canvas.addEventListener("dblclick", () => { Object.assign(cam, HOME, { target: center.slice() }); draw(); });
  window.addEventListener("resize", draw);

  // For scripts and tests: the same functions the controls call.
  window.redresViewer = {
    setPose, setRun, draw, state,
    toggle(group, on) { state.show[group] = on; const b = document.querySelector(`input[data-group="${group}"]`); if (b) b.checked = on; draw(); },
  };
  const hash = /pose=(\d+)/.exec(location.hash);
  setRun(0);
  setPose(hash ? Number(hash[1]) : runs[0].poses);
})();
