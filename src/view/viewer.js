// vk-posetrack's viewer of a run (src/view/mod.rs says why it is plain Canvas 2D). The data is
// the JSON in #data (src/view/scene.rs names its fields). Nothing here loads anything.
'use strict';
(function () {
  const errors = [];
  const violations = [];
  window.addEventListener('error', (e) => errors.push('error: ' + e.message));
  window.addEventListener('unhandledrejection', (e) => errors.push('unhandled: ' + e.reason));
  document.addEventListener('securitypolicyviolation', (e) => violations.push(e.blockedURI + ' (' + e.violatedDirective + ')'));
  for (const level of ['error', 'warn']) {
    const original = console[level].bind(console);
    console[level] = (...args) => { errors.push(level + ': ' + args.join(' ')); original(...args); };
  }

  const D = JSON.parse(document.getElementById('data').textContent);
  const $ = (id) => document.getElementById(id);
  const N = D.frames.length;
  const COLOURS = { bone: '#ffb300', joint: '#ffe600', truth: '#4aa3ff', outline: '#00e5ff', shadow: 'rgba(0,0,0,0.45)', grid: '#2c3038', axisX: '#a33', axisY: '#3a3', frustum: '#8a8f99', frustumOn: '#ffffff' };
  const S = { frame: 0, camera: 0, playing: false, speed: 1, truth: D.has_truth, surface: true, last: null, acc: 0, draws: [], played: 0, missed: 0, ready: null };

  // --- Projection into a camera, as camera::Projector::project (distortion included).
  function project(cam, p) {
    const r = cam.rot, t = cam.trans;
    const qx = r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + t[0];
    const qy = r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + t[1];
    const qz = r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + t[2];
    if (qz < D.near) return null;
    const x = qx / qz, y = qy / qz;
    const [k1, k2, p1, p2, k3] = cam.dist;
    let xd, yd;
    if (cam.fisheye) {
      const rr = Math.hypot(x, y);
      if (rr < 1e-8) { xd = x; yd = y; } else {
        const th = Math.atan(rr), t2 = th * th;
        const td = th * (1 + t2 * (k1 + t2 * (k2 + t2 * (p1 + t2 * p2))));
        xd = x * td / rr; yd = y * td / rr;
      }
    } else {
      const r2 = x * x + y * y, radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
      xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
      yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    }
    return [cam.f[0] * xd + cam.skew * yd + cam.c[0], cam.f[1] * yd + cam.c[1]];
  }

  // --- The 3-D view: an orbiting pinhole of our own, world Z up.
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => mul(a, 1 / (Math.hypot(a[0], a[1], a[2]) || 1));

  // Where everything is: the subject over the take, and the cameras.
  const extent = (function () {
    const pts = [];
    for (let k = 0; k < N; k += Math.max(1, Math.floor(N / 50))) pts.push(...D.frames[k].joints);
    const subject = pts.reduce((s, p) => add(s, p), [0, 0, 0]).map((x) => x / pts.length);
    for (const c of D.cameras) pts.push(c.centre);
    let r = 1.5;
    for (const p of pts) r = Math.max(r, Math.hypot(p[0] - subject[0], p[1] - subject[1]));
    return { subject, radius: r };
  })();
  const orbit = { target: [extent.subject[0], extent.subject[1], Math.max(0.8, extent.subject[2])], az: -2.2, el: 0.45, dist: 1.4 * extent.radius + 1 };

  function eyeBasis() {
    const ce = Math.cos(orbit.el);
    const eye = add(orbit.target, mul([ce * Math.cos(orbit.az), ce * Math.sin(orbit.az), Math.sin(orbit.el)], orbit.dist));
    const fwd = norm(sub(orbit.target, eye));
    const right = norm(cross(fwd, [0, 0, 1]));
    return { eye, fwd, right, up: cross(right, fwd) };
  }

  const world = { canvas: $('world'), basis: null, f: 1, w: 1, h: 1 };
  const NEAR3 = 0.05;
  const toView = (p) => { const d = sub(p, world.basis.eye); return [dot(d, world.basis.right), dot(d, world.basis.up), dot(d, world.basis.fwd)]; };
  const toScreen = (v) => [world.w / 2 + world.f * v[0] / v[2], world.h / 2 - world.f * v[1] / v[2]];

  function segment(ctx, a, b) {
    let va = toView(a), vb = toView(b);
    if (va[2] < NEAR3 && vb[2] < NEAR3) return;
    // Cut at the near plane where one end is behind it.
    if (va[2] < NEAR3 || vb[2] < NEAR3) {
      const t = (NEAR3 - va[2]) / (vb[2] - va[2]);
      const m = add(va, mul(sub(vb, va), t));
      if (va[2] < NEAR3) va = m; else vb = m;
    }
    const sa = toScreen(va), sb = toScreen(vb);
    ctx.moveTo(sa[0], sa[1]);
    ctx.lineTo(sb[0], sb[1]);
  }

  function strokeSegments(ctx, segs, colour, width) {
    ctx.beginPath();
    for (const [a, b] of segs) segment(ctx, a, b);
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.stroke();
  }

  function bones(joints) {
    const segs = [];
    D.parents.forEach((p, j) => { if (p >= 0) segs.push([joints[p], joints[j]]); });
    return segs;
  }

  // A camera's frustum: its centre and its image's corners at `depth` metres (no distortion).
  function frustum(cam, depth) {
    const r = cam.rot, corners = [[0, 0], [cam.width, 0], [cam.width, cam.height], [0, cam.height]];
    const world = corners.map(([u, v]) => {
      const y = (v - cam.c[1]) / cam.f[1], x = (u - cam.c[0] - cam.skew * y) / cam.f[0];
      const q = [x * depth, y * depth, depth];
      return add(cam.centre, [r[0] * q[0] + r[3] * q[1] + r[6] * q[2], r[1] * q[0] + r[4] * q[1] + r[7] * q[2], r[2] * q[0] + r[5] * q[1] + r[8] * q[2]]);
    });
    const segs = world.map((w) => [cam.centre, w]);
    for (let i = 0; i < 4; i++) segs.push([world[i], world[(i + 1) % 4]]);
    return { segs, top: [world[0], world[1]] };
  }

  // The bytes of base64 text (the outlines and the cages: little-endian integers, view/*.rs).
  function bytes(b64) {
    const bin = atob(b64), view = new DataView(new ArrayBuffer(bin.length));
    for (let i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
    return view;
  }

  // --- The model's surface, where the page has it (view/surface.rs): the frame's cage refined
  // by the stencil as cpu::subdivide::apply_stencil does, the faces towards the eye shaded in a
  // few levels, each level one half-transparent path (a few fills a frame, not one a face; the
  // skeleton shows through).
  const surf = D.surface;
  let surfaceCache = { frame: -1, verts: null };
  function surfaceOf(k) {
    if (surfaceCache.frame === k) return surfaceCache.verts;
    const fr = D.frames[k], dv = bytes(fr.cage);
    const root = fr.joints[0], cage = new Float64Array(3 * surf.cage_vertices);
    for (let i = 0; i < cage.length; i++) cage[i] = root[i % 3] + dv.getInt16(2 * i, true) * surf.step;
    const verts = [];
    for (let r = 0; r + 1 < surf.offsets.length; r++) {
      let x = 0, y = 0, z = 0;
      for (let e = surf.offsets[r]; e < surf.offsets[r + 1]; e++) {
        const c = 3 * surf.indices[e], w = surf.weights[e];
        x += cage[c] * w; y += cage[c + 1] * w; z += cage[c + 2] * w;
      }
      verts.push([x, y, z]);
    }
    surfaceCache = { frame: k, verts };
    return verts;
  }

  function drawSurface(ctx, k) {
    const verts = surfaceOf(k), view = verts.map(toView), eye = world.basis.eye, faces = [];
    for (const f of surf.faces) {
      const p = f.map((i) => verts[i]), v = f.map((i) => view[i]);
      if (v.some((q) => q[2] < NEAR3)) continue;
      // The diagonals' cross product points out of a face counter-clockwise from outside.
      const n = norm(cross(sub(p[2], p[0]), sub(p[3], p[1])));
      const centre = mul(add(add(p[0], p[1]), add(p[2], p[3])), 0.25), toEye = norm(sub(eye, centre));
      const facing = dot(n, toEye);
      if (facing <= 0) continue;
      faces.push([Math.min(LEVELS - 1, Math.floor(facing * LEVELS)), v]);
    }
    report.faces = faces.length;
    const paths = Array.from({ length: LEVELS }, () => new Path2D());
    for (const [level, v] of faces) {
      const path = paths[level];
      v.forEach((q, i) => { const s = toScreen(q); if (i) path.lineTo(s[0], s[1]); else path.moveTo(s[0], s[1]); });
      path.closePath();
    }
    paths.forEach((path, level) => {
      const shade = 0.35 + 0.65 * (level + 0.5) / LEVELS;
      ctx.fillStyle = 'rgba(' + Math.round(175 * shade) + ',' + Math.round(195 * shade) + ',' + Math.round(220 * shade) + ',0.55)';
      ctx.fill(path);
    });
  }
  const LEVELS = 6;

  const report = { world: [], cameras: [] };
  const hash = new URLSearchParams(location.hash.slice(1));
  const reporting = hash.has('report');

  function drawWorld() {
    const c = world.canvas, dpr = window.devicePixelRatio || 1;
    world.w = c.clientWidth; world.h = c.clientHeight;
    if (c.width !== Math.round(world.w * dpr) || c.height !== Math.round(world.h * dpr)) { c.width = Math.round(world.w * dpr); c.height = Math.round(world.h * dpr); }
    const ctx = c.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = '#1b1e23';
    ctx.fillRect(0, 0, world.w, world.h);
    world.basis = eyeBasis();
    world.f = world.h / (2 * Math.tan(0.45));
    ctx.lineCap = 'round';
    // The floor: a grid of half metres round the subject, and the world's X (red) and Y (green).
    const g = Math.ceil(extent.radius + 1), cx = Math.round(extent.subject[0]), cy = Math.round(extent.subject[1]), grid = [];
    for (let i = -2 * g; i <= 2 * g; i++) {
      grid.push([[cx + i / 2, cy - g, 0], [cx + i / 2, cy + g, 0]]);
      grid.push([[cx - g, cy + i / 2, 0], [cx + g, cy + i / 2, 0]]);
    }
    strokeSegments(ctx, grid, COLOURS.grid, 1);
    strokeSegments(ctx, [[[0, 0, 0], [1, 0, 0]]], COLOURS.axisX, 2);
    strokeSegments(ctx, [[[0, 0, 0], [0, 1, 0]]], COLOURS.axisY, 2);
    // The cameras, the shown one in white; its name at its centre.
    report.cameras = [];
    ctx.font = '12px system-ui, sans-serif';
    D.cameras.forEach((cam, v) => {
      const on = v === S.camera, fr = frustum(cam, 0.12 * extent.radius + 0.2);
      strokeSegments(ctx, fr.segs, on ? COLOURS.frustumOn : COLOURS.frustum, on ? 2 : 1);
      strokeSegments(ctx, [fr.top], on ? COLOURS.frustumOn : COLOURS.frustum, on ? 4 : 3);
      const vc = toView(cam.centre);
      if (vc[2] > NEAR3) {
        const s = toScreen(vc);
        ctx.fillStyle = on ? COLOURS.frustumOn : COLOURS.frustum;
        ctx.fillText(cam.name, s[0] + 6, s[1] - 6);
        report.cameras.push({ camera: v, at: s });
      }
    });
    const fr = D.frames[S.frame];
    // The skeleton's shadow on the floor, the truth, then the tracked skeleton and its joints.
    strokeSegments(ctx, bones(fr.joints.map((p) => [p[0], p[1], 0])), COLOURS.shadow, 4);
    if (S.surface && surf && fr.cage) drawSurface(ctx, S.frame);
    if (S.truth && fr.truth) strokeSegments(ctx, bones(fr.truth), COLOURS.truth, 2.5);
    strokeSegments(ctx, bones(fr.joints), COLOURS.bone, 3.5);
    report.world = fr.joints.map((p) => {
      const v = toView(p);
      if (v[2] < NEAR3) return null;
      const s = toScreen(v);
      ctx.beginPath();
      ctx.arc(s[0], s[1], 3.5, 0, 2 * Math.PI);
      ctx.fillStyle = COLOURS.joint;
      ctx.fill();
      return s;
    });
  }

  // --- The camera panel: the picture of the frame (or the last one before it that has one),
  // the model's outline there, and the skeleton of this frame projected.
  const images = new Map();
  const outlines = new Map();

  function pictureFrame(k) {
    const p = k - (k % D.picture_every);
    return D.frames[p] && D.frames[p].pictures ? p : null;
  }

  function image(p, v) {
    const key = p + '/' + v;
    let img = images.get(key);
    if (!img) {
      img = new Image();
      img.onload = () => { if (pictureFrame(S.frame) === p && S.camera === v) { drawCamera(); if (reporting) writeReport(); } };
      img.src = D.frames[p].pictures[v].src;
      images.set(key, img);
      // A long take's pictures are not all kept decoded.
      if (images.size > 64) images.delete(images.keys().next().value);
    }
    return img;
  }

  function outline(p, v) {
    const key = p + '/' + v;
    if (!outlines.has(key)) {
      const view = bytes(D.frames[p].pictures[v].outline), px = new Uint16Array(view.byteLength / 2);
      for (let i = 0; i < px.length; i++) px[i] = view.getUint16(2 * i, true);
      outlines.set(key, px);
      if (outlines.size > 256) outlines.delete(outlines.keys().next().value);
    }
    return outlines.get(key);
  }

  const panel = { canvas: $('camera'), scale: [1, 1], joints: [], picture: false };

  function drawCamera() {
    const cam = D.cameras[S.camera], c = panel.canvas, dpr = window.devicePixelRatio || 1;
    if (!cam) { c.style.display = 'none'; $('camnote').textContent = D.no_pictures ? 'no cameras: ' + D.no_pictures : 'no cameras'; return; }
    // The column's width, or less for a portrait camera, so that the picture fits the column's height.
    const right = $('right'), tall = Math.max(120, right.clientHeight - 140);
    const w = Math.round(Math.min(right.clientWidth - 20, tall * cam.width / cam.height)), h = Math.round(w * cam.height / cam.width);
    c.style.width = w + 'px'; c.style.height = h + 'px';
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
    const ctx = c.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = '#000';
    ctx.fillRect(0, 0, w, h);
    const p = pictureFrame(S.frame);
    panel.picture = false;
    let note = D.no_pictures ? 'no pictures: ' + D.no_pictures : '';
    if (p !== null) {
      const img = image(p, S.camera);
      if (img.complete && img.naturalWidth > 0) {
        ctx.imageSmoothingEnabled = cam.picture_width < w;
        ctx.drawImage(img, 0, 0, w, h);
        panel.picture = true;
      }
      const px = outline(p, S.camera), sx = w / cam.picture_width, sy = h / cam.picture_height;
      ctx.fillStyle = COLOURS.outline;
      for (let i = 0; i + 1 < px.length; i += 2) ctx.fillRect(px[i] * sx, px[i + 1] * sy, Math.max(1, sx), Math.max(1, sy));
      if (S.playing && !panel.picture) S.missed++;
      note = p === S.frame ? 'model outline (cyan) and skeleton of this frame' : 'picture and outline of frame ' + D.frames[p].name + '; skeleton of this frame';
    }
    $('camnote').textContent = note;
    panel.scale = [w / cam.width, h / cam.height];
    const fr = D.frames[S.frame];
    const uv = fr.joints.map((j) => project(cam, j));
    const at = uv.map((q) => (q ? [q[0] * panel.scale[0], q[1] * panel.scale[1]] : null));
    const line = (pts, colour, width) => {
      ctx.beginPath();
      D.parents.forEach((par, j) => { if (par >= 0 && pts[par] && pts[j]) { ctx.moveTo(...pts[par]); ctx.lineTo(...pts[j]); } });
      ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.stroke();
    };
    if (S.truth && fr.truth) line(fr.truth.map((j) => { const q = project(cam, j); return q ? [q[0] * panel.scale[0], q[1] * panel.scale[1]] : null; }), COLOURS.truth, 1.5);
    line(at, COLOURS.bone, 2);
    ctx.fillStyle = COLOURS.joint;
    for (const q of at) if (q) { ctx.beginPath(); ctx.arc(q[0], q[1], 2.5, 0, 2 * Math.PI); ctx.fill(); }
    panel.uv = uv;
    // Keep the decoder ahead of playback.
    if (p !== null) for (let k = 1; k <= 6; k++) { const q = pictureFrame(Math.min(N - 1, S.frame + k * D.picture_every)); if (q !== null) image(q, S.camera); }
  }

  // --- The numbers of the frame.
  const fmt = (x, d) => (x === null || x === undefined ? '–' : x.toFixed(d));
  // Every name from the run goes into HTML as text: a frame named like markup stays a name.
  const esc = (s) => String(s).replace(/[&<>"']/g, (ch) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[ch]));
  const camName = (v) => esc(D.cameras[v] ? D.cameras[v].name : 'camera ' + v);

  function drawInfo() {
    const fr = D.frames[S.frame], rows = [];
    rows.push(['frame', esc(fr.name) + ' (' + (S.frame + 1) + ' of ' + N + ')']);
    rows.push(['fitness', fmt(fr.fitness, 4)]);
    const flags = [fr.carried ? 'carried (fewer than two views)' : null, fr.recovered ? 're-searched (recovery)' : null].filter(Boolean);
    rows.push(['views', fr.views + (D.cameras.length ? ' of ' + D.cameras.length : '') + (flags.length ? ' · ' + flags.join(' · ') : '')]);
    if (fr.cut.length) rows.push(['cut by the border', fr.cut.map(camName).join(', ')]);
    if (fr.empty && fr.empty.length) rows.push(['empty silhouette', fr.empty.map(camName).join(', ')]);
    const p = pictureFrame(S.frame);
    const iou = p !== null ? D.frames[p].iou : null;
    D.cameras.forEach((c, v) => {
      const x = iou ? iou[v] : null, cls = x === null ? '' : x >= D.good_iou ? 'good' : x >= D.failed_iou ? 'poor' : 'failed';
      const fit = c.fit_iou === null ? '' : ' (take ' + fmt(c.fit_iou, 2) + ')';
      rows.push(['IoU ' + esc(c.name) + (p !== null && p !== S.frame ? ' @' + esc(D.frames[p].name) : ''), '<span class="' + cls + '">' + (iou ? (x === null ? 'empty' : fmt(x, 3)) : '–') + '</span>' + fit]);
    });
    if (fr.error_cm) {
      const mean = D.table3.reduce((s, j) => s + fr.error_cm[j], 0) / D.table3.length;
      let worst = 0;
      fr.error_cm.forEach((e, j) => { if (e > fr.error_cm[worst]) worst = j; });
      rows.push(['error (16 joints)', fmt(mean, 1) + ' cm · worst ' + esc(D.joint_names[worst]) + ' ' + fmt(fr.error_cm[worst], 1) + ' cm']);
    }
    $('info').innerHTML = rows.map(([k, v]) => '<tr><td>' + k + '</td><td>' + v + '</td></tr>').join('');
  }

  // --- The timeline: fitness bars coloured by the frame's worst IoU, and rows for the frames
  // searched again, carried, and with views cut or empty.
  const GUTTER = 84;
  // A strip is painted once per size into a canvas of its own, then copied under the cursor on
  // every draw: a long take's thousands of frames cost nothing while it plays. Where there are
  // more frames than columns, a column shows its frames' worst (lowest IoU, largest error).
  const strips = new Map();
  function drawStrip(c, paint) {
    if (!c.dataset.h) c.dataset.h = c.height; // the height the page gives it
    const dpr = window.devicePixelRatio || 1, w = c.clientWidth, h = +c.dataset.h;
    const cols = Math.max(1, Math.min(N, Math.floor(w - GUTTER))), dx = (w - GUTTER) / cols;
    const at = (k) => Math.min(cols - 1, Math.floor((k * cols) / N));
    let cached = strips.get(c);
    if (!cached || cached.w !== w || cached.dpr !== dpr) {
      const off = document.createElement('canvas');
      off.width = Math.round(w * dpr); off.height = Math.round(h * dpr);
      const ctx = off.getContext('2d');
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      ctx.fillStyle = '#1b1e23'; ctx.fillRect(0, 0, w, h);
      ctx.font = '10px system-ui, sans-serif';
      // Each column's frames, first to last.
      const frames = (col) => { const out = []; for (let k = Math.floor((col * N + cols - 1) / cols); k < N && at(k) === col; k++) out.push(D.frames[k]); return out; };
      paint(ctx, { w, h, cols, x: (col) => GUTTER + col * dx, dx: Math.max(1, dx), frames });
      cached = { w, dpr, off };
      strips.set(c, cached);
    }
    if (c.width !== cached.off.width || c.height !== cached.off.height) { c.width = cached.off.width; c.height = cached.off.height; c.style.height = h + 'px'; }
    const ctx = c.getContext('2d');
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(cached.off, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = '#fff';
    ctx.fillRect(GUTTER + at(S.frame) * dx + Math.max(1, dx) / 2 - 1, 0, 2, h);
  }

  function iouColour(x) { return x === null ? '#555' : x >= D.good_iou ? '#3fa55a' : x >= D.failed_iou ? '#d08a20' : '#d64545'; }

  let fitLo = Infinity, fitHi = -Infinity;
  for (const f of D.frames) { fitLo = Math.min(fitLo, f.fitness); fitHi = Math.max(fitHi, f.fitness); }
  const ROWS = [['re-searched', (f) => f.recovered, '#b06cff'], ['carried', (f) => f.carried, '#9aa0aa'], ['cut / empty', (f) => f.cut.length > 0 || (f.empty !== null && f.empty.length > 0), '#f0a030']];

  // Fitness bars coloured by the worst camera's IoU, and a row per kind of trouble.
  function paintTimeline(ctx, g) {
    const bar = 30;
    ctx.fillStyle = '#8a8f99';
    ctx.fillText('fitness, IoU', 4, 18);
    ROWS.forEach(([name], i) => ctx.fillText(name, 4, bar + 12 + 11 * i));
    for (let col = 0; col < g.cols; col++) {
      const fs = g.frames(col);
      if (!fs.length) continue;
      let fit = Infinity, iou = null, scored = false;
      for (const f of fs) {
        fit = Math.min(fit, f.fitness);
        if (f.iou) { scored = true; for (const v of f.iou) if (v !== null) iou = iou === null ? v : Math.min(iou, v); }
      }
      ctx.fillStyle = scored ? iouColour(iou === null ? 0 : iou) : '#4a6a8a';
      const t = fitHi > fitLo ? (fit - fitLo) / (fitHi - fitLo) : 1, bh = 4 + t * (bar - 6);
      ctx.fillRect(g.x(col), bar - bh, g.dx, bh);
      ROWS.forEach(([, has, colour], i) => { if (fs.some(has)) { ctx.fillStyle = colour; ctx.fillRect(g.x(col), bar + 4 + 11 * i, g.dx, 8); } });
    }
  }

  // The error of each joint over the take (a synthetic capture's truth): green at 0, red at 10 cm.
  function paintErrors(ctx, g) {
    const rh = (g.h - 6) / D.joint_names.length, every = Math.ceil(10 / rh);
    ctx.fillStyle = '#8a8f99';
    ctx.fillText('error per joint', 4, 10);
    D.joint_names.forEach((name, j) => {
      // As many names as fit; the rows keep the joints' order.
      if (j % every === 0 && j > 0) { ctx.fillStyle = '#8a8f99'; ctx.fillText(name, 4, 3 + (j + 1) * rh); }
      for (let col = 0; col < g.cols; col++) {
        const fs = g.frames(col);
        if (!fs.length) continue;
        const t = Math.min(1, Math.max(...fs.map((f) => f.error_cm[j])) / 10);
        ctx.fillStyle = 'hsl(' + Math.round(120 * (1 - t)) + ',70%,' + (35 + 10 * t) + '%)';
        ctx.fillRect(g.x(col), 3 + j * rh, g.dx + 0.5, rh - 0.5);
      }
    });
  }

  function drawTimeline() { drawStrip($('timeline'), paintTimeline); }
  function drawErrors() {
    if (!D.has_truth) { $('errors').style.display = 'none'; return; }
    drawStrip($('errors'), paintErrors);
  }

  function seekFrom(c, e) {
    const r = c.getBoundingClientRect(), t = (e.clientX - r.left - GUTTER) / (r.width - GUTTER);
    if (t >= 0) setFrame(Math.min(N - 1, Math.floor(t * N)));
  }

  // --- Putting it together.
  function draw() {
    const t0 = performance.now();
    drawWorld(); drawCamera(); drawInfo(); drawTimeline(); drawErrors();
    $('slider').value = S.frame;
    $('frameLabel').textContent = D.frames[S.frame].name + ' · ' + (S.frame / D.fps).toFixed(2) + ' s';
    S.draws.push(performance.now() - t0);
    if (S.draws.length > 1000) S.draws.shift();
    if (S.ready === null) S.ready = performance.now();
    // The layout may change after the first draw (the window sized late): the report follows.
    if (reporting) writeReport();
  }

  function setFrame(k) { S.frame = Math.max(0, Math.min(N - 1, k)); draw(); }
  function setCamera(v) {
    S.camera = Math.max(0, Math.min(D.cameras.length - 1, v));
    document.querySelectorAll('#camtabs button').forEach((b, i) => b.classList.toggle('on', i === S.camera));
    draw();
  }
  function setPlaying(on) { S.playing = on; S.last = null; S.acc = 0; $('play').innerHTML = on ? '&#10074;&#10074;' : '&#9654;'; }

  // Playback at the take's frame rate times the speed: frames are skipped, not slowed, where a
  // draw takes longer than a frame.
  function tick(ts) {
    if (S.playing) {
      if (S.last !== null) {
        S.acc += ((ts - S.last) / 1000) * D.fps * S.speed;
        const steps = Math.floor(S.acc);
        if (steps > 0) { S.acc -= steps; S.played += steps; S.frame = (S.frame + steps) % N; draw(); }
      }
      S.last = ts;
    }
    requestAnimationFrame(tick);
  }

  function header() {
    const v = D.verdict ? ' · verdict <span class="' + esc(D.verdict) + '">' + esc(D.verdict) + '</span>' : '';
    const iou = D.model_iou === null ? '' : ' (model IoU ' + fmt(D.model_iou, 2) + ')';
    $('title').innerHTML = '<b>' + esc(D.title) + '</b> · ' + N + ' frames at ' + D.fps + ' fps · ' + esc(D.backend) + v + iou + ' · vk-posetrack ' + esc(D.commit);
    document.title = D.title + ' – vk-posetrack viewer';
  }

  function wire() {
    const tabs = $('camtabs');
    D.cameras.forEach((c, v) => {
      const b = document.createElement('button');
      b.textContent = c.name;
      b.onclick = () => setCamera(v);
      tabs.appendChild(b);
    });
    $('truthToggle').style.display = D.has_truth ? '' : 'none';
    $('showTruth').onchange = (e) => { S.truth = e.target.checked; draw(); };
    $('surfaceToggle').style.display = surf ? '' : 'none';
    $('surfaceToggle').title = D.no_surface || '';
    $('showSurface').onchange = (e) => { S.surface = e.target.checked; draw(); };
    $('slider').max = N - 1;
    $('slider').oninput = (e) => setFrame(+e.target.value);
    $('play').onclick = () => setPlaying(!S.playing);
    $('prev').onclick = () => { setPlaying(false); setFrame(S.frame - 1); };
    $('next').onclick = () => { setPlaying(false); setFrame(S.frame + 1); };
    $('speed').onchange = (e) => { S.speed = +e.target.value; };
    for (const id of ['timeline', 'errors']) {
      const c = $(id);
      c.onmousedown = (e) => { seekFrom(c, e); c.onmousemove = (m) => seekFrom(c, m); };
      window.addEventListener('mouseup', () => { c.onmousemove = null; });
    }
    window.addEventListener('keydown', (e) => {
      if (e.target.tagName === 'INPUT' && e.target.type === 'range') return;
      if (e.key === ' ') { setPlaying(!S.playing); e.preventDefault(); }
      if (e.key === 'ArrowRight') { setPlaying(false); setFrame(S.frame + 1); }
      if (e.key === 'ArrowLeft') { setPlaying(false); setFrame(S.frame - 1); }
    });
    // Orbit (drag), pan (shift- or right-drag), zoom (wheel); a click on a camera's name shows it.
    const c = world.canvas;
    let drag = null;
    c.oncontextmenu = (e) => e.preventDefault();
    c.onmousedown = (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2, moved: false }; };
    window.addEventListener('mousemove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY; drag.moved = drag.moved || Math.abs(dx) + Math.abs(dy) > 2;
      if (drag.pan) {
        const b = eyeBasis(), s = orbit.dist / world.f;
        orbit.target = add(orbit.target, add(mul(b.right, -dx * s), mul(b.up, dy * s)));
      } else {
        orbit.az -= dx * 0.008;
        orbit.el = Math.max(-0.2, Math.min(1.5, orbit.el + dy * 0.008));
      }
      drawWorld();
    });
    window.addEventListener('mouseup', (e) => {
      if (drag && !drag.moved) {
        const r = c.getBoundingClientRect(), px = e.clientX - r.left, py = e.clientY - r.top;
        const hit = report.cameras.find((k) => Math.hypot(k.at[0] - px, k.at[1] - py) < 24);
        if (hit) setCamera(hit.camera);
      }
      drag = null;
    });
    c.addEventListener('wheel', (e) => { orbit.dist = Math.max(0.5, Math.min(200, orbit.dist * Math.exp(e.deltaY * 0.001))); drawWorld(); e.preventDefault(); }, { passive: false });
    window.addEventListener('resize', draw);
    // A canvas sized by the layout after the first draw is drawn again at its size.
    if (window.ResizeObserver) new ResizeObserver(() => draw()).observe(world.canvas);
  }

  // What a test or a benchmark reads back (`#report` in the location's hash): where the page drew
  // the joints, in the page's pixels and the camera's, and anything that went wrong.
  function writeReport() {
    const r = panel.canvas.getBoundingClientRect(), wr = world.canvas.getBoundingClientRect();
    $('report').textContent = JSON.stringify({
      ready_ms: S.ready,
      frame: S.frame,
      camera: S.camera,
      picture_frame: pictureFrame(S.frame),
      picture_drawn: panel.picture,
      camera_panel: { left: r.left, top: r.top, width: r.width, height: r.height },
      camera_uv: panel.uv || null,
      camera_page: (panel.uv || []).map((q) => (q ? [r.left + q[0] * panel.scale[0], r.top + q[1] * panel.scale[1]] : null)),
      world_panel: { left: wr.left, top: wr.top, width: wr.width, height: wr.height, inner: [world.w, world.h] },
      window: [window.innerWidth, window.innerHeight],
      surface: surf && D.frames[S.frame].cage ? surfaceOf(S.frame) : null,
      surface_faces_drawn: report.faces,
      world_page: report.world.map((s) => (s ? [wr.left + s[0], wr.top + s[1]] : null)),
      draw_ms: S.draws,
      played: S.played,
      missed_pictures: S.missed,
      errors,
      violations,
      resources: performance.getEntriesByType('resource').map((e) => e.name),
    });
  }

  // A fixed size (`#size=WxH`) lays the page out alike in every window: a test reads where it
  // drew in one browser run and looks at its screenshot, of another window size, in the next.
  if (hash.has('size')) {
    const [w, h] = hash.get('size').split('x').map(Number);
    for (const el of [document.documentElement, document.body]) { el.style.width = w + 'px'; el.style.height = h + 'px'; }
  }
  header();
  wire();
  if (hash.has('camera')) {
    const want = hash.get('camera'), byName = D.cameras.findIndex((c) => c.name === want);
    S.camera = byName >= 0 ? byName : +want || 0;
  }
  if (hash.has('frame')) S.frame = Math.max(0, Math.min(N - 1, +hash.get('frame') || 0));
  setCamera(S.camera);
  // What benches/view_browser.mjs drives.
  window.vkView = { state: S, setFrame, setCamera, setPlaying };
  if (hash.has('play')) setPlaying(true);
  requestAnimationFrame(tick);
})();
