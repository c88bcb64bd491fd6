'use strict';
// The annotation page: one chosen frame at a time, the 12 joints clicked in canonical order,
// every change posted to the server (which saves it atomically before answering), and the 3D
// reconstruction drawn as a stick figure that turns by drag, where a click on a limb flips its
// depth (a sign the server keeps and the next solve holds). Joint names, segments and frame
// numbers all come from the server, so nothing here repeats the skeleton's definition.

const $ = (id) => document.getElementById(id);
const PENDING = 'pending';
const HIDDEN = 'hidden';
// A copied point is {copied: [u, v]} until it is moved or confirmed (Enter): a frame holding
// one is not complete, so that a stale copy is never taken for a click. A detector's point
// (`annotate --detect`) is one too, with its confidence: {copied: [u, v], confidence: c}.
const GRAB_PX = 10; // a press this close (screen pixels) to a placed point grabs it
const MOVE_PX = 3; // a press that moves less than this is a click, not a drag
const RECONSTRUCT_HINT = '3D: press “Reconstruct now” once a frame has all 12 joints.';
const MAX_ZOOM = 16;
const LOW_CONFIDENCE = 0.5; // a detector's point below this is drawn in orange: check it first
// The side colours are defined once, in style.css, and are the analysis report's.
const css = getComputedStyle(document.documentElement);
const COLOURS = Object.fromEntries(['left', 'right', 'centre', 'unsure'].map((k) => [k, css.getPropertyValue(`--${k}`).trim()]));

const app = {
  view: null, // the server's /api/session answer
  frames: [], // frame numbers to step through
  index: 0, // position in frames
  joints: new Map(), // frame number -> 12 states: [u, v], {copied: [u, v]}, 'hidden' or 'pending'
  undo: [], // {frame, joints} as they were before each change
  picture: null, // the shown frame: an <img> or the <video>
  size: [1, 1], // its size in image pixels
  press: null, // pointer state while pressed on the frame
  zoom: 1, // screen magnification of the frame: 1 fits it whole
  pan: [0, 0], // the image point at the view's top-left corner
  poses: null, // frame number -> {points: 12 [x, y, z], signs: 11 ±1} from the last reconstruction
  changed: new Map(), // frame number -> segments whose sign the last flip's solve changed
  figure: null, // the 3D view as drawn: {frame, lines: per segment [[x, y], [x, y]] in canvas pixels}
  hover: -1, // the segment under the pointer in the 3D view
  lastJoint: -1, // the joint last placed or moved: F flips the segment that ends there
  edits: 0, // changes made so far
  posesAt: 0, // the value of edits the last reconstruction saw
  turn: { yaw: 0.6, pitch: 0.25, drag: null }, // the report's starting view
  queue: Promise.resolve(), // saves, in order
  unsaved: 0,
  failed: new Map(), // frame number -> message of its failed save
};

// The session's secret, put in this page by the server and required on every write: pages of
// other sites cannot read it, so they cannot write.
const TOKEN = document.querySelector('meta[name="pointlight-token"]').content;

async function api(path, body) {
  const headers = { 'Content-Type': 'application/json', 'X-Pointlight-Token': TOKEN };
  const init = body === undefined ? {} : { method: 'POST', headers, body: JSON.stringify(body) };
  const response = await fetch(path, init);
  const text = await response.text();
  let data;
  try {
    data = JSON.parse(text);
  } catch {
    data = { error: text };
  }
  if (!response.ok) throw new Error(data.error || `${response.status} ${response.statusText}`);
  return data;
}

function showMessage(text) {
  const m = $('message');
  m.textContent = text;
  m.hidden = false;
}

const current = () => app.frames[app.index];
const pretty = (name) => name.replace(/_/g, ' ');
const nextJoint = (joints) => joints.indexOf(PENDING); // -1 once every joint is placed or hidden
const uvOf = (s) => (Array.isArray(s) ? s : s && s.copied) || null; // a point's place, if it has one
const isCopied = (s) => Boolean(s && s.copied);
const isUnsure = (s) => isCopied(s) && typeof s.confidence === 'number' && s.confidence < LOW_CONFIDENCE;
const isComplete = (joints) => joints.every((s) => s === HIDDEN || Array.isArray(s));
const progressOf = (joints) => (isComplete(joints) ? 'complete' : joints.some((s) => s !== PENDING) ? 'half' : 'untouched');
const side = (j) => (app.view.joints[j].startsWith('left') ? 'left' : 'right');

function statesOf(frame) {
  if (!app.joints.has(frame)) app.joints.set(frame, Array(app.view.joints.length).fill(PENDING));
  return app.joints.get(frame);
}

// ---------- loading frames ----------

function loadImage(frame) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error(`image of frame ${frame} could not be loaded`));
    img.src = `/media/${frame}`;
  });
}

function openVideo(view) {
  const video = $('video');
  const unplayable = () => new Error(`${view.source}: ${view.hint}`);
  return new Promise((resolve, reject) => {
    video.addEventListener('loadedmetadata', () => {
      if (!Number.isFinite(video.duration) || !video.videoWidth) return reject(unplayable());
      // Frames at t = k / fps for every t inside the video.
      const count = Math.max(1, Math.ceil(video.duration * view.fps - 1e-6));
      resolve({ image_size: [video.videoWidth, video.videoHeight], frame_count: count });
    }, { once: true });
    video.addEventListener('error', () => {
      reject(unplayable());
      showMessage(unplayable().message);
    });
    video.src = '/video';
  });
}

async function pictureOf(frame) {
  if (app.view.kind !== 'video') return loadImage(frame);
  const video = $('video');
  await new Promise((resolve) => {
    video.addEventListener('seeked', resolve, { once: true });
    video.currentTime = frame / app.view.fps;
  });
  return video;
}

async function go(index) {
  app.index = Math.max(0, Math.min(app.frames.length - 1, index));
  const frame = current();
  const picture = await pictureOf(frame);
  if (frame !== current()) return; // the user moved on while it loaded
  app.picture = picture;
  app.size = [picture.naturalWidth || picture.videoWidth, picture.naturalHeight || picture.videoHeight];
  clampPan();
  draw();
}

// Fits the canvas to the space left in the window (small images are enlarged), at the screen's
// own resolution so that marks stay sharp; returns canvas pixels per image pixel.
function fit() {
  const canvas = $('frame');
  const box = $('view');
  const [w, h] = app.size;
  const room = Math.max(100, window.innerHeight - box.getBoundingClientRect().top - 10);
  const css = Math.min(box.clientWidth / w, room / h);
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = `${Math.floor(w * css)}px`;
  canvas.style.height = `${Math.floor(h * css)}px`;
  canvas.width = Math.round(Math.floor(w * css) * dpr);
  canvas.height = Math.round(Math.floor(h * css) * dpr);
  return canvas.width / w;
}

// ---------- drawing the frame ----------

function endpoint(joints, list) {
  const points = list.map((j) => uvOf(joints[j]));
  if (!points.every(Boolean)) return null;
  return [0, 1].map((k) => points.reduce((s, p) => s + p[k], 0) / points.length);
}

function segmentColour(a, b) {
  return a.length === 1 && b.length === 1 && side(a[0]) === side(b[0]) ? COLOURS[side(a[0])] : COLOURS.centre;
}

// Image pixels per screen pixel: how near a press must be to grab a point.
function imagePerScreen() {
  return app.size[0] / app.zoom / ($('frame').getBoundingClientRect().width || app.size[0]);
}

// ---------- zoom and pan ----------

// Keeps the view inside the picture.
function clampPan() {
  app.pan = app.pan.map((p, k) => Math.max(0, Math.min(app.size[k] - app.size[k] / app.zoom, p)));
}

// Zooms by `factor` keeping the image point under screen point (x, y) where it is.
function zoomAt(factor, x, y) {
  const r = $('frame').getBoundingClientRect();
  const fx = (x - r.left) / r.width;
  const fy = (y - r.top) / r.height;
  const u = app.pan[0] + (fx * app.size[0]) / app.zoom;
  const v = app.pan[1] + (fy * app.size[1]) / app.zoom;
  app.zoom = Math.max(1, Math.min(MAX_ZOOM, app.zoom * factor));
  app.pan = [u - (fx * app.size[0]) / app.zoom, v - (fy * app.size[1]) / app.zoom];
  clampPan();
  draw();
}

function zoomKey(factor) {
  const r = $('frame').getBoundingClientRect();
  zoomAt(factor, r.left + r.width / 2, r.top + r.height / 2);
}

function draw() {
  const canvas = $('frame');
  const ctx = canvas.getContext('2d');
  const frame = current();
  const joints = statesOf(frame);
  const k = fit() * app.zoom;
  const dpr = window.devicePixelRatio || 1;
  const [u0, v0] = app.pan;
  const [w, h] = app.size;
  if (app.picture) ctx.drawImage(app.picture, u0, v0, w / app.zoom, h / app.zoom, 0, 0, canvas.width, canvas.height);
  const at = (p) => [k * (p[0] - u0), k * (p[1] - v0)]; // canvas position of an image point
  for (const [a, b] of app.view.segments) {
    const p = endpoint(joints, a);
    const q = endpoint(joints, b);
    if (!p || !q) continue;
    // A light halo under each line keeps the report's colours readable on any picture.
    for (const [colour, width] of [['rgba(255, 255, 255, 0.8)', 4], [segmentColour(a, b), 2]]) {
      ctx.strokeStyle = colour;
      ctx.lineWidth = width * dpr;
      ctx.beginPath();
      ctx.moveTo(...at(p));
      ctx.lineTo(...at(q));
      ctx.stroke();
    }
  }
  joints.forEach((s, j) => {
    const p = uvOf(s);
    if (!p) return;
    ctx.beginPath();
    if (isCopied(s)) {
      // To confirm: a dashed ring with the picture showing through.
      ctx.arc(...at(p), 6 * dpr, 0, 2 * Math.PI);
      ctx.setLineDash([3 * dpr, 2 * dpr]);
      ctx.lineWidth = 2.5 * dpr;
      ctx.strokeStyle = COLOURS[side(j)];
      ctx.stroke();
      ctx.setLineDash([]);
      if (isUnsure(s)) {
        // A detector's point it was unsure of: a solid orange ring around the dashed one.
        ctx.beginPath();
        ctx.arc(...at(p), 10 * dpr, 0, 2 * Math.PI);
        ctx.lineWidth = 2.5 * dpr;
        ctx.strokeStyle = COLOURS.unsure;
        ctx.stroke();
      }
      return;
    }
    ctx.arc(...at(p), 4 * dpr, 0, 2 * Math.PI);
    ctx.fillStyle = COLOURS[side(j)];
    ctx.fill();
    ctx.lineWidth = dpr;
    ctx.strokeStyle = '#fff';
    ctx.stroke();
  });
  const next = nextJoint(joints);
  const toConfirm = joints.filter(isCopied).length;
  const unsure = joints.filter(isUnsure).length;
  const zoomed = app.zoom > 1 ? `, zoom ${app.zoom.toFixed(1)}×` : '';
  $('frame-label').textContent = `frame ${frame} (${app.index + 1} of ${app.frames.length})${zoomed}`;
  $('joint-label').textContent = next >= 0
    ? `click: ${pretty(app.view.joints[next])} (${next + 1} of ${joints.length})`
    : toConfirm
      ? `${toConfirm} ${joints.some((s) => isCopied(s) && typeof s.confidence === 'number') ? 'detected' : 'copied'} point(s) to confirm${unsure ? ` (${unsure} the detector was unsure of, in orange)` : ''}: drag them into place, Enter when all are right`
      : 'frame complete: drag a point to correct it, → for the next frame';
  const list = $('joints');
  list.replaceChildren(...joints.map((s, j) => {
    const li = document.createElement('li');
    li.textContent = pretty(app.view.joints[j]);
    li.className = j === next ? 'current' : isUnsure(s) ? 'to-confirm unsure' : isCopied(s) ? 'to-confirm' : Array.isArray(s) ? 'clicked' : s === HIDDEN ? 'hidden' : '';
    li.title = isUnsure(s)
      ? `Detected with confidence ${s.confidence.toFixed(2)}: check it (Enter, or drag it)`
      : isCopied(s) ? 'To confirm (Enter, or drag it)' : 'Click to place this joint again';
    li.addEventListener('click', () => change((js) => { js[j] = PENDING; }));
    return li;
  }));
  showStrip();
  draw3d();
}

// ---------- the strip of frames ----------

// One cell a frame, coloured by how far it is; built once, then only its classes change.
function buildStrip() {
  $('strip').replaceChildren(...app.frames.map((f, i) => {
    const cell = document.createElement('span');
    cell.dataset.frame = String(f);
    cell.addEventListener('click', () => go(i));
    return cell;
  }));
}

function showStrip() {
  const strip = $('strip');
  // Cells under 4 px wide go without separators, which would cover them.
  strip.classList.toggle('dense', app.frames.length * 4 > strip.clientWidth);
  [...strip.children].forEach((cell, i) => {
    const f = app.frames[i];
    const state = app.joints.has(f) ? progressOf(app.joints.get(f)) : 'untouched';
    cell.className = `cell ${state}${i === app.index ? ' current' : ''}`;
    cell.title = `frame ${f}: ${state === 'half' ? 'half done' : state}`;
  });
}

// ---------- changes and saving ----------

function status() {
  const s = $('status');
  const failed = [...app.failed.entries()];
  s.dataset.saved = String(app.unsaved === 0 && failed.length === 0);
  s.className = failed.length ? 'error' : '';
  s.textContent = failed.length
    ? `NOT SAVED (frame ${failed[0][0]}): ${failed[0][1]}`
    : app.unsaved ? 'saving…' : 'All changes saved';
}

function save(frame) {
  const joints = statesOf(frame).slice();
  app.edits += 1;
  app.unsaved += 1;
  status();
  app.queue = app.queue
    .then(() => api('/api/frame', { frame, joints }))
    .then(() => app.failed.delete(frame), (e) => app.failed.set(frame, e.message))
    .finally(() => {
      app.unsaved -= 1;
      status();
    });
}

// Applies `edit` to the current frame's joints, remembering them for undo, then saves.
function change(edit) {
  const frame = current();
  const joints = statesOf(frame);
  const before = joints.slice();
  edit(joints);
  if (joints.every((s, j) => s === before[j])) return;
  app.undo.push({ frame, joints: before });
  save(frame);
  draw();
}

// An image point kept inside the image, to a hundredth of a pixel.
function inImage([u, v]) {
  const [w, h] = app.size;
  return [Math.min(w, Math.max(0, u)), Math.min(h, Math.max(0, v))].map((x) => Math.round(x * 100) / 100);
}

function toImage(e) {
  const r = $('frame').getBoundingClientRect();
  const [w, h] = app.size;
  return inImage([
    app.pan[0] + ((e.clientX - r.left) * w) / app.zoom / r.width,
    app.pan[1] + ((e.clientY - r.top) * h) / app.zoom / r.height,
  ]);
}

function onPress(e) {
  if (!app.view) return;
  const p = toImage(e);
  const px = imagePerScreen();
  const joints = statesOf(current());
  let grab = -1;
  let best = GRAB_PX;
  joints.forEach((s, j) => {
    const q = uvOf(s);
    const d = q ? Math.hypot(q[0] - p[0], q[1] - p[1]) / px : Infinity;
    if (d < best) [grab, best] = [j, d];
  });
  const pan = app.pan.slice();
  app.press = { joint: grab, at: p, x: e.clientX, y: e.clientY, pan, before: joints.slice(), moved: false };
  $('frame').setPointerCapture(e.pointerId);
}

// Dragging a point moves it; dragging anywhere else pans the zoomed view.
function onMove(e) {
  const press = app.press;
  if (!press || (press.joint < 0 && app.zoom === 1)) return; // unzoomed, a sloppy click is a click
  if (!press.moved && Math.hypot(e.clientX - press.x, e.clientY - press.y) < MOVE_PX) return;
  press.moved = true;
  if (press.joint >= 0) {
    statesOf(current())[press.joint] = toImage(e);
  } else {
    const px = imagePerScreen();
    app.pan = [press.pan[0] - (e.clientX - press.x) * px, press.pan[1] - (e.clientY - press.y) * px];
    clampPan();
  }
  draw();
}

function onRelease(e) {
  const press = app.press;
  app.press = null;
  if (!press) return;
  if (press.moved && press.joint < 0) return; // a pan
  if (press.joint >= 0) app.lastJoint = press.joint;
  if (press.moved) {
    app.undo.push({ frame: current(), joints: press.before });
    save(current());
    draw();
    return;
  }
  const p = toImage(e);
  // On a point, a press that moved less than a drag nudges it by as much, and a click on a copied
  // point (a dashed ring) confirms it where it is; a click elsewhere places the next joint.
  const grabbed = press.joint >= 0 ? press.before[press.joint] : null;
  const [du, dv] = [p[0] - press.at[0], p[1] - press.at[1]];
  if (grabbed && (isCopied(grabbed) || du || dv)) {
    const q = uvOf(grabbed);
    const nudged = inImage([q[0] + du, q[1] + dv]);
    change((joints) => { joints[press.joint] = nudged; });
    return;
  }
  change((joints) => {
    const next = nextJoint(joints);
    if (next >= 0) {
      joints[next] = p;
      app.lastJoint = next;
    }
  });
}

function hide() {
  change((joints) => {
    const next = nextJoint(joints);
    if (next >= 0) joints[next] = HIDDEN;
  });
}

// Copies the placed points of the nearest earlier frame that has any, as points to confirm;
// joints not visible there are left to decide again here.
function copyPrevious() {
  for (let i = app.index - 1; i >= 0; i -= 1) {
    const source = app.joints.get(app.frames[i]);
    if (source && source.some(uvOf)) {
      change((joints) => source.forEach((s, j) => {
        const p = uvOf(s);
        joints[j] = p ? { copied: p.slice() } : PENDING;
      }));
      return;
    }
  }
  $('joint-label').textContent = 'no earlier frame has points to copy';
}

// Enter: the copied points are right where they are.
function confirmCopied() {
  change((joints) => joints.forEach((s, j) => { if (isCopied(s)) joints[j] = s.copied.slice(); }));
}

function undo() {
  const last = app.undo.pop();
  if (!last) return;
  app.joints.set(last.frame, last.joints);
  save(last.frame);
  const index = app.frames.indexOf(last.frame);
  if (index !== app.index) go(index);
  else draw();
}

// ---------- 3D ----------


// "2, 4–8": frame numbers as runs, each run of consecutive selected frames joined.
function runsOf(frames) {
  const runs = [];
  for (const f of frames) {
    const last = runs[runs.length - 1];
    if (last && app.frames.indexOf(f) === app.frames.indexOf(last[1]) + 1) last[1] = f;
    else runs.push([f, f]);
  }
  return runs.map(([a, b]) => (a === b ? `${a}` : `${a}–${b}`)).join(', ');
}

// A segment's depth extent (its end's z less its start's) in one pose's 3D points.
function depthOf(points, s) {
  const z = (list) => list.reduce((sum, j) => sum + points[j][2], 0) / list.length;
  const [a, b] = app.view.segments[s];
  return z(b) - z(a);
}

// The segments whose sign differs between two reconstructions so that their end moves more than
// SIGN_SEEN_M along the camera's axis (a segment lying in the image plane can take either sign
// unseen), by frame; and the same said by segment.
const SIGN_SEEN_M = 0.03;
function changesBetween(before, after) {
  const changed = new Map();
  for (const [frame, pose] of after) {
    const old = before.get(frame);
    if (!old) continue;
    const segments = pose.signs
      .map((sign, i) => (sign !== old.signs[i] && Math.abs(depthOf(pose.points, i) - depthOf(old.points, i)) > SIGN_SEEN_M ? i : -1))
      .filter((i) => i >= 0);
    if (segments.length) changed.set(frame, new Set(segments));
  }
  const bySegment = app.view.segment_names.map((name, i) => [name, [...changed].filter(([, s]) => s.has(i)).map(([f]) => f)]);
  const said = bySegment.filter(([, frames]) => frames.length).map(([name, frames]) => `${pretty(name)} in frame(s) ${runsOf(frames)}`);
  return { changed, said };
}

// Reconstructs the saved frames; after a flip (`flip`: what was fixed, to say), says what the new
// solve changed and marks it in the 3D view.
async function reconstruct(flip) {
  const out = $('recon-status');
  out.className = '';
  out.textContent = 'reconstructing…';
  try {
    await app.queue; // the server reconstructs what it has saved
    const edits = app.edits;
    const doc = await api('/api/reconstruct', {});
    const before = app.poses;
    app.poses = new Map(doc.frames.map((f) => [f.frame, { points: f.points, signs: f.signs }]));
    app.posesAt = edits;
    app.changed = new Map();
    let text = `3D of ${doc.frames.length} complete frame(s): drag to turn, click a limb to flip its depth.`;
    if (typeof flip === 'string') {
      const { changed, said } = before ? changesBetween(before, app.poses) : { changed: new Map(), said: [] };
      app.changed = changed;
      text = `${flip} Solved again: ${said.length ? `it changed the ${said.join('; the ')}` : 'nothing else changed'} (yellow; fixed: black).`;
    }
    out.textContent = text;
  } catch (e) {
    app.poses = null;
    app.failedAt = app.edits;
    out.className = 'error';
    out.textContent = `Reconstruction failed: ${e.message}`;
  }
  draw3d();
}

// Sizes the 3D canvas to its box: square, and smaller when the window is low, so that the rest
// of the side panel (the joints and the key help) stays in view; at the screen's resolution.
// Returns canvas pixels per CSS pixel.
function fit3d() {
  const canvas = $('figure');
  const aside = $('figure-box').parentElement.getBoundingClientRect();
  const rest = aside.height - canvas.getBoundingClientRect().height;
  const border = canvas.offsetHeight - canvas.clientHeight; // the box is the size plus its border
  const room = window.innerHeight - aside.top - rest - border - 10;
  const px = Math.floor(Math.max(160, Math.min($('figure-box').clientWidth, room)));
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = canvas.style.height = `${px}px`;
  canvas.width = canvas.height = Math.round(px * dpr);
  return dpr;
}

// Orthographic view of the current frame's 3D pose as the analysis report draws it: turned by
// yaw (about y) and pitch (about x) around the mid-hip, over a ground grid, plus a head marker.
function draw3d() {
  const canvas = $('figure');
  const dpr = fit3d();
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  // Out of date once a point changed after the reconstruction: said in the panel, not hidden.
  const stale = Boolean(app.poses) && app.edits !== app.posesAt;
  $('figure-box').classList.toggle('stale', stale);
  if (stale) {
    $('recon-status').className = 'stale';
    $('recon-status').textContent = 'Out of date: points changed since this 3D view; press R to reconstruct again.';
  }
  // A failure is old news once the points change: the hint comes back.
  const status = $('recon-status');
  if (status.className === 'error' && app.edits !== app.failedAt) {
    status.className = '';
    status.textContent = RECONSTRUCT_HINT;
  }
  const pose = app.poses && app.poses.get(current());
  app.figure = null;
  if (!pose) {
    ctx.fillStyle = '#555';
    ctx.font = `${12 * dpr}px system-ui, sans-serif`;
    const lines = app.poses
      ? [`frame ${current()} is not in the reconstruction`]
      : ['The 3D figure of this frame appears here', 'after “Reconstruct now” (R).'];
    lines.forEach((text, i) => ctx.fillText(text, 10 * dpr, (20 + 16 * i) * dpr));
    return;
  }
  const { points } = pose;
  const at = (name) => points[app.view.joints.indexOf(name)];
  const mid = (a, b) => a.map((v, k) => (v + b[k]) / 2);
  const hip = mid(at('left_hip'), at('right_hip'));
  const neck = mid(at('left_shoulder'), at('right_shoulder'));
  const { yaw, pitch } = app.turn;
  const scale = canvas.height / 2.4; // about 2.4 m from top to bottom
  const project = (p) => {
    const [x, y, z] = p.map((v, k) => v - hip[k]);
    const x1 = Math.cos(yaw) * x + Math.sin(yaw) * z;
    const z1 = -Math.sin(yaw) * x + Math.cos(yaw) * z;
    const y1 = Math.cos(pitch) * y - Math.sin(pitch) * z1;
    return [canvas.width / 2 + scale * x1, canvas.height / 2 - scale * y1];
  };
  const line = (p, q) => {
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
  };
  // Ground: under the lowest joint, 0.25 m squares, 2 m across.
  const floor = Math.min(...points.map((p) => p[1]));
  ctx.strokeStyle = '#ddd';
  ctx.lineWidth = dpr;
  for (let g = -4; g <= 4; g += 1) {
    const d = g * 0.25;
    line(project([hip[0] + d, floor, hip[2] - 1]), project([hip[0] + d, floor, hip[2] + 1]));
    line(project([hip[0] - 1, floor, hip[2] + d]), project([hip[0] + 1, floor, hip[2] + d]));
  }
  const screen = points.map(project);
  const lines = app.view.segments.map(([a, b]) => [endpoint(screen, a), endpoint(screen, b)]);
  app.figure = { frame: current(), lines };
  // Under each limb: yellow where the last flip's solve changed it, black where a sign is fixed,
  // grey under the pointer.
  const fixed = fixedSigns(current());
  const changed = app.changed.get(current()) || new Set();
  lines.forEach(([p, q], i) => {
    const marks = [[changed.has(i), '#f9ab00', 12], [fixed[i] !== null, '#000', 8], [i === app.hover, '#9aa0a6', 10]];
    for (const [on, colour, width] of marks) {
      if (!on) continue;
      ctx.strokeStyle = colour;
      ctx.lineWidth = width * dpr;
      line(p, q);
    }
  });
  ctx.lineWidth = 4 * dpr;
  lines.forEach(([p, q], i) => {
    const [a, b] = app.view.segments[i];
    ctx.strokeStyle = segmentColour(a, b);
    line(p, q);
  });
  // Head: a ring 0.2 m across, centred 0.2 m beyond the mid-shoulder along the torso.
  const torso = neck.map((v, k) => v - hip[k]);
  const length = Math.hypot(...torso) || 1;
  const head = project(neck.map((v, k) => v + (0.2 * torso[k]) / length));
  ctx.strokeStyle = COLOURS.centre;
  ctx.lineWidth = 3 * dpr;
  ctx.beginPath();
  ctx.arc(head[0], head[1], 0.1 * scale, 0, 2 * Math.PI);
  ctx.stroke();
  screen.forEach((p, j) => {
    ctx.beginPath();
    ctx.arc(p[0], p[1], 4 * dpr, 0, 2 * Math.PI);
    ctx.fillStyle = COLOURS[side(j)];
    ctx.fill();
  });
}

// The segments' fixed signs in `frame`, 'towards', 'away' or null each, as the server keeps them.
function fixedSigns(frame) {
  const saved = app.view.depth_signs.find((d) => d.frame === frame);
  return app.view.segment_names.map((name) => (saved && saved.signs[name]) || null);
}

// The segment drawn within 8 screen pixels of the pointer event `e` in the 3D view, or -1.
function segmentAt(e) {
  if (!app.figure || app.figure.frame !== current()) return -1;
  const canvas = $('figure');
  const r = canvas.getBoundingClientRect();
  const k = canvas.width / r.width;
  const x = (e.clientX - r.left) * k;
  const y = (e.clientY - r.top) * k;
  let best = -1;
  let nearest = 8 * k;
  app.figure.lines.forEach(([p, q], i) => {
    const [dx, dy] = [q[0] - p[0], q[1] - p[1]];
    const t = Math.max(0, Math.min(1, ((x - p[0]) * dx + (y - p[1]) * dy) / (dx * dx + dy * dy || 1)));
    const d = Math.hypot(x - p[0] - t * dx, y - p[1] - t * dy);
    if (d < nearest) [best, nearest] = [i, d];
  });
  return best;
}

// Flips segment `s` in the current frame (or with `release` lets the solve choose it again),
// then solves again so that the flip carries to the frames around it.
async function flipSegment(s, release) {
  const frame = current();
  const pose = app.poses && app.poses.get(frame);
  const out = $('recon-status');
  if (!pose || app.edits !== app.posesAt) {
    out.className = 'stale';
    out.textContent = 'Reconstruct first (R): a limb is flipped from the 3D pose of this frame as it is now.';
    return;
  }
  const name = app.view.segment_names[s];
  if (release && fixedSigns(frame)[s] === null) return;
  const sign = release ? null : pose.signs[s] > 0 ? 'away' : 'towards';
  try {
    app.view = await api('/api/depth-sign', { frame, segment: name, sign });
  } catch (e) {
    out.className = 'error';
    out.textContent = `Not flipped: ${e.message}`;
    return;
  }
  const toward = sign === 'towards' ? 'towards' : 'away from';
  await reconstruct(release
    ? `Released the ${pretty(name)} in frame ${frame}: the solve chooses its depth again.`
    : `Fixed: the ${pretty(name)} points ${toward} the camera in frame ${frame}.`);
}

// F: the segment under the pointer, else the one ending at the joint last placed or moved.
function flipKey() {
  let s = app.hover;
  if (s < 0 && app.lastJoint >= 0) s = app.view.segments.findIndex(([, b]) => b.length === 1 && b[0] === app.lastJoint);
  if (s < 0) {
    $('recon-status').textContent = 'F flips the limb under the pointer in the 3D view, or the one ending at the '
      + 'joint you last placed (no limb ends at that one: point at it in the 3D view).';
    return;
  }
  flipSegment(s, false);
}

function turnFigure() {
  const figure = $('figure');
  figure.addEventListener('pointerdown', (e) => {
    app.turn.drag = { x: e.clientX, y: e.clientY, at: [e.clientX, e.clientY], moved: false };
    figure.setPointerCapture(e.pointerId);
  });
  figure.addEventListener('pointermove', (e) => {
    const drag = app.turn.drag;
    if (!drag) {
      const hover = segmentAt(e);
      if (hover !== app.hover) {
        app.hover = hover;
        figure.style.cursor = hover >= 0 ? 'pointer' : 'grab';
        draw3d();
      }
      return;
    }
    if (!drag.moved && Math.hypot(e.clientX - drag.x, e.clientY - drag.y) < MOVE_PX) return;
    drag.moved = true;
    app.turn.yaw += (e.clientX - drag.at[0]) * 0.01;
    app.turn.pitch = Math.max(-1.5, Math.min(1.5, app.turn.pitch + (e.clientY - drag.at[1]) * 0.01));
    drag.at = [e.clientX, e.clientY];
    draw3d();
  });
  figure.addEventListener('pointerup', (e) => {
    const drag = app.turn.drag;
    app.turn.drag = null;
    if (!drag || drag.moved || !app.view) return;
    const s = segmentAt(e);
    if (s >= 0) flipSegment(s, e.shiftKey);
  });
  figure.addEventListener('pointerleave', () => {
    if (app.hover >= 0) {
      app.hover = -1;
      draw3d();
    }
  });
}

// ---------- wiring ----------

async function quit() {
  // "Quit" sits beside "Reconstruct now": a slip must not stop the server.
  if (!window.confirm('Stop the annotation server? Everything is saved; the terminal prints the next command.')) return;
  await app.queue;
  await api('/api/quit', {});
  const { output } = app.view;
  app.view = null; // the page is gone: keys and resizing have nothing left to draw
  document.body.textContent = `The annotation server has stopped; the annotations are in ${output}. `
    + 'The terminal shows what was saved and the command to run next.';
}

function wire() {
  const canvas = $('frame');
  canvas.addEventListener('pointerdown', onPress);
  canvas.addEventListener('pointermove', onMove);
  canvas.addEventListener('pointerup', onRelease);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    if (app.view) zoomAt(Math.exp(-e.deltaY * 0.002), e.clientX, e.clientY);
  }, { passive: false });
  turnFigure();
  const actions = {
    prev: () => go(app.index - 1),
    next: () => go(app.index + 1),
    undo,
    hide,
    copy: copyPrevious,
    reconstruct: () => reconstruct(),
    quit,
  };
  for (const [id, action] of Object.entries(actions)) {
    $(id).addEventListener('click', (e) => {
      e.currentTarget.blur(); // else Space would press the button again besides stepping a frame
      if (app.view) action();
    });
  }
  const keys = {
    ArrowRight: actions.next, ' ': actions.next, ArrowLeft: actions.prev,
    z: undo, Backspace: undo, h: hide, c: copyPrevious, r: () => reconstruct(), Enter: confirmCopied, f: flipKey,
    '+': () => zoomKey(1.5), '=': () => zoomKey(1.5), '-': () => zoomKey(1 / 1.5),
    0: () => zoomKey(0), // the whole frame again: the zoom stops at 1
  };
  document.addEventListener('keydown', (e) => {
    const action = keys[e.key.length === 1 ? e.key.toLowerCase() : e.key];
    if (!action || !app.view || e.altKey || e.metaKey || (e.ctrlKey && e.key.toLowerCase() !== 'z')) return;
    e.preventDefault();
    action();
  });
  window.addEventListener('resize', () => app.view && draw());
}

async function start() {
  wire();
  try {
    const view = await api('/api/session');
    app.view = view;
    $('source').textContent = `${view.source} → ${view.output}`;
    let media;
    if (view.kind === 'video') {
      media = await openVideo(view);
    } else {
      const first = await loadImage(0);
      media = { image_size: [first.naturalWidth, first.naturalHeight], frame_count: null };
    }
    app.view = await api('/api/media', media);
    app.frames = app.view.frames;
    for (const saved of app.view.saved) app.joints.set(saved.frame, saved.joints.slice());
    if (!app.frames.length) throw new Error('there is no frame to annotate');
    // Resume where the user stopped: the first frame that is not complete.
    buildStrip();
    const open = app.frames.findIndex((f) => !isComplete(statesOf(f)));
    await go(open >= 0 ? open : app.frames.length - 1);
    document.body.dataset.ready = 'true';
  } catch (e) {
    showMessage(e.message || String(e));
  }
}

start();
