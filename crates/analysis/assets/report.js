// The report's stick figure, and the charts' time cursor and values under the pointer.
// D (the JSON in #figure-data): fps, n frames shown, one in `step` of `frames`, their pose3d
// `numbers`, `positions` (n × 12 × 3, smoothed), the extremities' `velocities`, the `bones`, which
// joints are `left`, and for each chart its curves' values at the same frames. `window.figure`
// tells what is drawn (the frame, the zoom, the head's centre and radius in canvas pixels).
(function () {
  const D = JSON.parse(document.getElementById('figure-data').textContent);
  const canvas = document.getElementById('figure');
  const ctx = canvas.getContext('2d');
  const slider = document.getElementById('frame');
  const play = document.getElementById('play');
  const label = document.getElementById('frame-label');
  const tooltip = document.getElementById('tooltip');
  const css = getComputedStyle(document.documentElement);
  // The side colours are defined once, in the style sheet, and are the annotate page's.
  const COLOURS = Object.fromEntries(['left', 'right', 'centre', 'velocity'].map((k) => [k, css.getPropertyValue(`--${k}`).trim()]));
  slider.max = String(D.n - 1);
  let yaw = 0.6, pitch = 0.25, zoom = 1, frame = 0, playing = true, last = null, dragging = null;
  const P = D.positions;
  const time = (f) => (f * D.step) / D.fps;
  // The view follows the mid-hip; the scale fits the body's largest reach from it.
  function midHip(f) { const i = f * 36; return [(P[i + 18] + P[i + 21]) / 2, (P[i + 19] + P[i + 22]) / 2, (P[i + 20] + P[i + 23]) / 2]; }
  let radius = 0;
  for (let f = 0; f < D.n; f++) {
    const m = midHip(f);
    for (let j = 0; j < 12; j++) {
      const i = (f * 12 + j) * 3;
      radius = Math.max(radius, Math.hypot(P[i] - m[0], P[i + 1] - m[1], P[i + 2] - m[2]));
    }
  }
  let c = [0, 0, 0];
  const fit = (0.42 * Math.min(canvas.width, canvas.height)) / Math.max(radius, 0.1);
  function project(x, y, z) {
    x -= c[0]; y -= c[1]; z -= c[2];
    const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    const x1 = cy * x + sy * z, z1 = -sy * x + cy * z;
    const y1 = cp * y - sp * z1;
    return [canvas.width / 2 + fit * zoom * x1, canvas.height / 2 - fit * zoom * y1];
  }
  function joint(f, j) { const i = (f * 12 + j) * 3; return [P[i], P[i + 1], P[i + 2]]; }
  const mid = (a, b) => [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2];
  function arrow(a, b, colour) {
    ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    const angle = Math.atan2(b[1] - a[1], b[0] - a[0]), h = 8;
    if (Math.hypot(b[0] - a[0], b[1] - a[1]) < 2) return;
    ctx.beginPath(); ctx.moveTo(b[0], b[1]);
    ctx.lineTo(b[0] - h * Math.cos(angle - 0.4), b[1] - h * Math.sin(angle - 0.4));
    ctx.lineTo(b[0] - h * Math.cos(angle + 0.4), b[1] - h * Math.sin(angle + 0.4));
    ctx.closePath(); ctx.fill();
  }
  function line(a, b) { ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke(); }
  // The time cursor of every chart, at the figure's frame.
  const svgs = Array.from(document.querySelectorAll('svg[data-chart]'));
  const xOf = (svg, t) => {
    const [x0, x1, left, right] = ['x0', 'x1', 'left', 'right'].map((k) => Number(svg.dataset[k]));
    return left + ((t - x0) / (x1 - x0)) * (right - left);
  };
  function moveCursors() {
    for (const svg of svgs) {
      const cursor = svg.querySelector('.cursor'), x = xOf(svg, time(frame)).toFixed(1);
      cursor.setAttribute('x1', x); cursor.setAttribute('x2', x); cursor.setAttribute('visibility', 'visible');
    }
  }
  function draw() {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    c = midHip(frame);
    ctx.strokeStyle = '#ddd'; ctx.lineWidth = 1;
    const floor = Math.min(...Array.from({ length: 12 }, (_, j) => joint(frame, j)[1]));
    for (let g = -4; g <= 4; g++) {
      const s = radius / 4, gx = Math.round(c[0] / s) * s, gz = Math.round(c[2] / s) * s;
      line(project(gx + g * s, floor, gz - radius), project(gx + g * s, floor, gz + radius));
      line(project(gx - radius, floor, gz + g * s), project(gx + radius, floor, gz + g * s));
    }
    const pts = Array.from({ length: 12 }, (_, j) => project(...joint(frame, j)));
    const hip3 = mid(joint(frame, 6), joint(frame, 7)), shoulder3 = mid(joint(frame, 0), joint(frame, 1));
    const hip = project(...hip3), shoulder = project(...shoulder3);
    ctx.lineWidth = 4; ctx.strokeStyle = COLOURS.centre;
    line(hip, shoulder);
    // The head is not tracked: a circle of 0.1 m on the trunk's line, 0.25 m above the shoulders.
    const trunk = [0, 1, 2].map((k) => shoulder3[k] - hip3[k]), length = Math.hypot(...trunk) || 1;
    const head3 = [0, 1, 2].map((k) => shoulder3[k] + (0.25 * trunk[k]) / length);
    const head = project(...head3), neck = project(...[0, 1, 2].map((k) => shoulder3[k] + (0.15 * trunk[k]) / length));
    line(shoulder, neck);
    ctx.lineWidth = 3;
    ctx.beginPath(); ctx.arc(head[0], head[1], fit * zoom * 0.1, 0, 2 * Math.PI); ctx.stroke();
    ctx.lineWidth = 4;
    for (const [a, b] of D.bones) {
      ctx.strokeStyle = D.left[a] && D.left[b] ? COLOURS.left : (!D.left[a] && !D.left[b] ? COLOURS.right : COLOURS.centre);
      line(pts[a], pts[b]);
    }
    pts.forEach((p, j) => {
      ctx.fillStyle = D.left[j] ? COLOURS.left : COLOURS.right;
      ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 2 * Math.PI); ctx.fill();
    });
    D.extremities.forEach((j, e) => {
      const p = joint(frame, j), i = (frame * D.extremities.length + e) * 3, V = D.velocities;
      const tip = [p[0] + 0.2 * V[i], p[1] + 0.2 * V[i + 1], p[2] + 0.2 * V[i + 2]];
      arrow(project(...p), project(...tip), COLOURS.velocity);
    });
    slider.value = String(frame);
    label.textContent = `frame ${D.numbers[frame]} (${D.numbers[0]}–${D.numbers[D.n - 1]}), t = ${time(frame).toFixed(2)} s`;
    moveCursors();
    window.figure = { frame, zoom, head: [head[0], head[1], fit * zoom * 0.1] };
    document.body.dataset.figure = 'drawn';
  }
  function tick(now) {
    if (playing && last !== null) {
      const steps = Math.floor(((now - last) * D.fps) / D.step / 1000);
      if (steps > 0) { frame = (frame + steps) % D.n; last += (steps * D.step * 1000) / D.fps; draw(); }
    } else { last = now; }
    requestAnimationFrame(tick);
  }
  function setPlaying(on) { playing = on; play.textContent = playing ? 'Pause' : 'Play'; last = null; }
  canvas.addEventListener('mousedown', (e) => { dragging = [e.clientX, e.clientY]; canvas.style.cursor = 'grabbing'; });
  window.addEventListener('mouseup', () => { dragging = null; canvas.style.cursor = 'grab'; });
  window.addEventListener('mousemove', (e) => {
    if (!dragging) return;
    yaw += (e.clientX - dragging[0]) * 0.01;
    pitch = Math.max(-1.5, Math.min(1.5, pitch + (e.clientY - dragging[1]) * 0.01));
    dragging = [e.clientX, e.clientY];
    draw();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    zoom = Math.max(0.3, Math.min(8, zoom * Math.exp(-e.deltaY * 0.002)));
    draw();
  }, { passive: false });
  slider.addEventListener('input', () => { setPlaying(false); frame = Number(slider.value); draw(); });
  play.addEventListener('click', () => setPlaying(!playing));
  // Values under the pointer: the figure's frame nearest the pointer's time.
  function frameAt(svg, e) {
    const p = new DOMPoint(e.clientX, e.clientY).matrixTransform(svg.getScreenCTM().inverse());
    const [x0, x1, left, right] = ['x0', 'x1', 'left', 'right'].map((k) => Number(svg.dataset[k]));
    const t = x0 + ((p.x - left) / (right - left)) * (x1 - x0);
    return Math.max(0, Math.min(D.n - 1, Math.round((t * D.fps) / D.step)));
  }
  const escape = (s) => s.replace(/[&<>"]/g, (ch) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[ch]);
  for (const svg of svgs) {
    const chart = D.charts[Number(svg.dataset.chart)];
    svg.addEventListener('mousemove', (e) => {
      const f = frameAt(svg, e);
      const rows = chart.curves.map((curve) => {
        const style = curve.dashed ? `background:repeating-linear-gradient(90deg,${curve.colour} 0 4px,transparent 4px 6px)` : `background:${curve.colour}`;
        return `<div><i style="${style}"></i>${escape(curve.name)}: ${curve.ys[f].toFixed(2)} ${chart.unit}</div>`;
      });
      tooltip.innerHTML = `<b>frame ${D.numbers[f]}, t = ${time(f).toFixed(2)} s</b>` + rows.join('');
      tooltip.dataset.frame = String(D.numbers[f]);
      tooltip.style.display = 'block';
      const box = tooltip.getBoundingClientRect();
      const x = e.clientX + 14 + box.width > window.innerWidth ? e.clientX - 14 - box.width : e.clientX + 14;
      tooltip.style.left = `${Math.max(0, x)}px`;
      tooltip.style.top = `${Math.max(0, Math.min(window.innerHeight - box.height, e.clientY + 14))}px`;
    });
    svg.addEventListener('mouseleave', () => { tooltip.style.display = 'none'; });
    svg.addEventListener('click', (e) => { setPlaying(false); frame = frameAt(svg, e); draw(); });
  }
  draw();
  requestAnimationFrame(tick);
})();
