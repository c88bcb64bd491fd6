'use strict';
// The annotation page: one chosen frame at a time, the 12 joints clicked in canonical order,
// every change posted to the server (which saves it atomically before answering), and the 3D
// reconstruction drawn as a stick figure that turns by drag. Joint names, segments and frame
// numbers all come from the server, so nothing here repeats the skeleton's definition.

const $ = (id) => document.getElementById(id);
const PENDING = 'pending';
const HIDDEN = 'hidden';
const GRAB_PX = 10; // a press this close (screen pixels) to a placed point grabs it
const MOVE_PX = 3; // a press that moves less than this is a click, not a drag
const COLOURS = { left: '#4fc3f7', right: '#ff8a65', centre: '#fff176' };

const app = {
  view: null, // the server's /api/session answer
  frames: [], // frame numbers to step through
  index: 0, // position in frames
  joints: new Map(), // frame number -> 12 states: [u, v], 'hidden' or 'pending'
  undo: [], // {frame, joints} as they were before each change
  picture: null, // the shown frame: an <img> or the <video>
  size: [1, 1], // its size in image pixels
  press: null, // pointer state while pressed on the frame
  poses: null, // frame number -> 12 [x, y, z] from the last reconstruction
  turn: { yaw: 0.5, pitch: 0.25, drag: null },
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
const nextJoint = (joints) => joints.indexOf(PENDING); // -1 once every joint is decided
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
  draw();
  draw3d();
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
  const points = list.map((j) => joints[j]);
  if (!points.every(Array.isArray)) return null;
  return [0, 1].map((k) => points.reduce((s, p) => s + p[k], 0) / points.length);
}

function segmentColour(a, b) {
  return a.length === 1 && b.length === 1 && side(a[0]) === side(b[0]) ? COLOURS[side(a[0])] : COLOURS.centre;
}

// Image pixels per screen pixel: how near a press must be to grab a point.
function imagePerScreen() {
  return app.size[0] / ($('frame').getBoundingClientRect().width || app.size[0]);
}

function draw() {
  const canvas = $('frame');
  const ctx = canvas.getContext('2d');
  const frame = current();
  const joints = statesOf(frame);
  const k = fit();
  const dpr = window.devicePixelRatio || 1;
  if (app.picture) ctx.drawImage(app.picture, 0, 0, canvas.width, canvas.height);
  ctx.lineWidth = 2 * dpr;
  for (const [a, b] of app.view.segments) {
    const p = endpoint(joints, a);
    const q = endpoint(joints, b);
    if (!p || !q) continue;
    ctx.strokeStyle = segmentColour(a, b);
    ctx.beginPath();
    ctx.moveTo(k * p[0], k * p[1]);
    ctx.lineTo(k * q[0], k * q[1]);
    ctx.stroke();
  }
  joints.forEach((s, j) => {
    if (!Array.isArray(s)) return;
    ctx.beginPath();
    ctx.arc(k * s[0], k * s[1], 4 * dpr, 0, 2 * Math.PI);
    ctx.fillStyle = COLOURS[side(j)];
    ctx.fill();
    ctx.lineWidth = dpr;
    ctx.strokeStyle = '#000';
    ctx.stroke();
  });
  const next = nextJoint(joints);
  $('frame-label').textContent = `frame ${frame} (${app.index + 1} of ${app.frames.length})`;
  $('joint-label').textContent = next >= 0
    ? `click: ${pretty(app.view.joints[next])} (${next + 1} of ${joints.length})`
    : 'frame complete: drag a point to correct it, → for the next frame';
  const list = $('joints');
  list.replaceChildren(...joints.map((s, j) => {
    const li = document.createElement('li');
    li.textContent = pretty(app.view.joints[j]);
    li.className = j === next ? 'current' : Array.isArray(s) ? 'clicked' : s === HIDDEN ? 'hidden' : '';
    li.title = 'Click to place this joint again';
    li.addEventListener('click', () => change((js) => { js[j] = PENDING; }));
    return li;
  }));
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

function toImage(e) {
  const r = $('frame').getBoundingClientRect();
  const [w, h] = app.size;
  const u = Math.min(w, Math.max(0, ((e.clientX - r.left) * w) / r.width));
  const v = Math.min(h, Math.max(0, ((e.clientY - r.top) * h) / r.height));
  return [Math.round(u * 100) / 100, Math.round(v * 100) / 100];
}

function onPress(e) {
  if (!app.view) return;
  const p = toImage(e);
  const px = imagePerScreen();
  const joints = statesOf(current());
  let grab = -1;
  let best = GRAB_PX;
  joints.forEach((s, j) => {
    const d = Array.isArray(s) ? Math.hypot(s[0] - p[0], s[1] - p[1]) / px : Infinity;
    if (d < best) [grab, best] = [j, d];
  });
  app.press = { joint: grab, x: e.clientX, y: e.clientY, before: joints.slice(), moved: false };
  $('frame').setPointerCapture(e.pointerId);
}

function onMove(e) {
  const press = app.press;
  if (!press || press.joint < 0) return;
  if (!press.moved && Math.hypot(e.clientX - press.x, e.clientY - press.y) < MOVE_PX) return;
  press.moved = true;
  statesOf(current())[press.joint] = toImage(e);
  draw();
}

function onRelease(e) {
  const press = app.press;
  app.press = null;
  if (!press) return;
  if (press.moved) {
    app.undo.push({ frame: current(), joints: press.before });
    save(current());
    draw();
    return;
  }
  const p = toImage(e);
  change((joints) => {
    const next = nextJoint(joints);
    if (next >= 0) joints[next] = p;
  });
}

function hide() {
  change((joints) => {
    const next = nextJoint(joints);
    if (next >= 0) joints[next] = HIDDEN;
  });
}

function copyPrevious() {
  for (let i = app.index - 1; i >= 0; i -= 1) {
    const source = app.joints.get(app.frames[i]);
    if (source && source.some((s) => s !== PENDING)) {
      change((joints) => source.forEach((s, j) => { joints[j] = Array.isArray(s) ? s.slice() : s; }));
      return;
    }
  }
  $('joint-label').textContent = 'no earlier frame has points to copy';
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

async function reconstruct() {
  const out = $('recon-status');
  out.className = '';
  out.textContent = 'reconstructing…';
  try {
    await app.queue; // the server reconstructs what it has saved
    const doc = await api('/api/reconstruct', {});
    app.poses = new Map(doc.frames.map((f) => [f.frame, f.points]));
    out.textContent = `3D of ${doc.frames.length} complete frame(s): drag the figure to turn it.`;
  } catch (e) {
    app.poses = null;
    out.className = 'error';
    out.textContent = `Reconstruction failed: ${e.message}`;
  }
  draw3d();
}

// Orthographic view of the current frame's 3D pose, turned by yaw (about y) and pitch (about x).
function draw3d() {
  const canvas = $('figure');
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const points = app.poses && app.poses.get(current());
  if (!points) {
    if (app.poses) {
      ctx.fillStyle = '#9aa0a6';
      ctx.fillText(`frame ${current()} is not in the reconstruction`, 10, 20);
    }
    return;
  }
  const centre = [0, 1, 2].map((k) => points.reduce((s, p) => s + p[k], 0) / points.length);
  const { yaw, pitch } = app.turn;
  const scale = canvas.height / 2.2; // about 2.2 m from top to bottom
  const screen = points.map((p) => {
    const [x, y, z] = p.map((v, k) => v - centre[k]);
    const x1 = Math.cos(yaw) * x + Math.sin(yaw) * z;
    const z1 = -Math.sin(yaw) * x + Math.cos(yaw) * z;
    const y1 = Math.cos(pitch) * y - Math.sin(pitch) * z1;
    return [canvas.width / 2 + scale * x1, canvas.height / 2 - scale * y1];
  });
  ctx.lineWidth = 3;
  for (const [a, b] of app.view.segments) {
    const p = endpoint(screen, a);
    const q = endpoint(screen, b);
    ctx.strokeStyle = segmentColour(a, b);
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
  }
  screen.forEach((p, j) => {
    ctx.beginPath();
    ctx.arc(p[0], p[1], 4, 0, 2 * Math.PI);
    ctx.fillStyle = COLOURS[side(j)];
    ctx.fill();
  });
}

function turnFigure() {
  const figure = $('figure');
  figure.addEventListener('pointerdown', (e) => {
    app.turn.drag = [e.clientX, e.clientY];
    figure.setPointerCapture(e.pointerId);
  });
  figure.addEventListener('pointermove', (e) => {
    if (!app.turn.drag) return;
    app.turn.yaw += (e.clientX - app.turn.drag[0]) * 0.01;
    app.turn.pitch = Math.max(-1.5, Math.min(1.5, app.turn.pitch + (e.clientY - app.turn.drag[1]) * 0.01));
    app.turn.drag = [e.clientX, e.clientY];
    draw3d();
  });
  figure.addEventListener('pointerup', () => { app.turn.drag = null; });
}

// ---------- wiring ----------

async function quit() {
  await app.queue;
  await api('/api/quit', {});
  document.body.textContent = `The annotation server has stopped; the annotations are in ${app.view.output}.`;
}

function wire() {
  const canvas = $('frame');
  canvas.addEventListener('pointerdown', onPress);
  canvas.addEventListener('pointermove', onMove);
  canvas.addEventListener('pointerup', onRelease);
  turnFigure();
  const actions = {
    prev: () => go(app.index - 1),
    next: () => go(app.index + 1),
    undo,
    hide,
    copy: copyPrevious,
    reconstruct,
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
    z: undo, Backspace: undo, h: hide, c: copyPrevious, r: reconstruct,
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
    const open = app.frames.findIndex((f) => nextJoint(statesOf(f)) >= 0);
    await go(open >= 0 ? open : app.frames.length - 1);
    document.body.dataset.ready = 'true';
  } catch (e) {
    showMessage(e.message || String(e));
  }
}

start();
