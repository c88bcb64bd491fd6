// Drives the `reconstruct annotate` page in headless Chromium as a user would: clicks, keys,
// drags. Run by crates/cli/tests/annotate.rs, which starts the server, owns the image folder and
// checks the files written:
//
//   node annotate.mjs <url> first        annotate frames 0-2 fully (undo, drag, not visible,
//                                        copy previous and confirm), frame 3 partly; reconstruct
//   node annotate.mjs <url> resume       the saved points and the frame strip are shown; finish
//                                        frame 3; quit (asked first)
//   node annotate.mjs <url> reconstruct  click frame 0, reconstruct now, edit (out of date);
//                                        prints the pose3d reply
//   node annotate.mjs <url> video        fixtures/testsrc.webm: seek frames, click frame 0
//   node annotate.mjs <url> broken       a .webm the browser cannot decode: the ffmpeg hint shows
//   node annotate.mjs <url> flip         a resumed clip whose right thigh points the wrong way:
//                                        frame 3, reconstruct, click the thigh in the 3D view
//                                        once; prints what the page said and the signs before
//                                        and after (screenshot to $SHOTS/flip.png)
//   node annotate.mjs <url> detect TRUTH TOL   a session filled by `annotate --detect`: step
//                                        through every frame as a user would, dragging each
//                                        detected point more than TOL px from TRUTH's (a JSON
//                                        list of frames of 12 [u, v]) onto it, clicking any
//                                        joint not found, then Enter; prints the count of
//                                        clicks, drags and keys (screenshots to $SHOTS/detect.png,
//                                        and detect-unsure.png of the first frame with a point the
//                                        detector was unsure of)
//
// Image point j of frame f is point(f, j) below (videoPoint(j) on the 80×60 video); the Rust side
// uses the same formulas.

import { chromium } from 'playwright-core';

const [url, phase, ...rest] = process.argv.slice(2);
const point = (f, j) => [20 + 10 * j + f, 15 + 7 * j + 2 * f];
const videoPoint = (j) => [8 + 6 * j, 5 + 4 * j];
const LEFT = [0x1f, 0x77, 0xb4]; // marker colours of style.css, the analysis report's
const RIGHT = [0xd6, 0x27, 0x28];
const JOINTS = 12;

function check(condition, message) {
  if (!condition) throw new Error(`check failed: ${message}`);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
const problems = [];
page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
page.on('console', (m) => m.type() === 'error' && problems.push(`console: ${m.text()}`));

// Screen position of image point [u, v] on the frame canvas, zoomed and panned as shown.
async function screen([u, v]) {
  const box = await page.locator('#frame').boundingBox();
  const { size, zoom, pan } = await page.evaluate(() => ({ size: app.size, zoom: app.zoom, pan: app.pan }));
  return [box.x + ((u - pan[0]) * zoom * box.width) / size[0], box.y + ((v - pan[1]) * zoom * box.height) / size[1]];
}

async function click(p) {
  const [x, y] = await screen(p);
  await page.mouse.click(x, y);
}

async function drag(from, to) {
  const [x0, y0] = await screen(from);
  const [x1, y1] = await screen(to);
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  await page.mouse.move(x1, y1, { steps: 6 });
  await page.mouse.up();
}

async function key(k) {
  await page.keyboard.press(k);
}

async function onFrame(n) {
  await page.waitForFunction((n) => document.getElementById('frame-label').textContent.startsWith(`frame ${n} `), n);
}

async function saved() {
  await page.waitForSelector('#status[data-saved="true"]');
}

// The colour drawn at image point p, read back from the canvas.
async function colourAt(p) {
  return page.evaluate(([u, v]) => {
    const canvas = document.getElementById('frame');
    const k = canvas.width / app.size[0];
    return Array.from(canvas.getContext('2d').getImageData(Math.round(u * k), Math.round(v * k), 1, 1).data.slice(0, 3));
  }, p);
}

const near = (c, colour) => c.every((v, i) => Math.abs(v - colour[i]) <= 12);

async function markerAt(p, colour, what) {
  const c = await colourAt(p);
  check(near(c, colour), `${what}: a marker at ${p}, found rgb ${c}`);
}

// The colour `r` screen pixels from image point p in direction `angle` (radians, 0 = right,
// negative = up): inside a filled marker at r = 2, on a to-confirm ring at r = 6 (the picture
// shows inside it).
async function colourNear(p, r, angle) {
  const k = await page.evaluate(() => document.getElementById('frame').width / app.size[0]);
  const dpr = await page.evaluate(() => window.devicePixelRatio || 1);
  return colourAt([p[0] + (r * dpr * Math.cos(angle)) / k, p[1] + (r * dpr * Math.sin(angle)) / k]);
}

// Above p, where no segment of the test's figure passes: some dash of the ring has the side's
// colour, the centre does not.
async function toConfirmAt(p, colour, what) {
  const ring = [];
  for (let a = -2.8; a <= -0.3; a += 0.1) ring.push(await colourNear(p, 6, a));
  const inside = await colourNear(p, 2, -Math.PI / 2);
  check(ring.some((c) => near(c, colour)) && !near(inside, colour), `${what}: a to-confirm ring at ${p}, found ${ring} / ${inside}`);
}

async function stripClasses() {
  return page.$$eval('#strip .cell', (cells) => cells.map((c) => c.className));
}

// A digest of the frame canvas's pixels, to tell pictures apart (runs in the page).
function canvasDigest() {
  const canvas = document.getElementById('frame');
  const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  let h = 0;
  for (let i = 0; i < data.length; i += 1) h = (h * 31 + data[i]) >>> 0;
  return h;
}

async function pictureDigest() {
  return page.evaluate(canvasDigest);
}

// Whether the frame canvas comes to differ from `digest` within 5 s: the page redraws after the
// video's `seeked` event, so one sample at that moment can still see the previous picture.
async function pictureChangesFrom(digest) {
  return page
    .waitForFunction(`(${canvasDigest})() !== ${digest}`, null, { timeout: 5000 })
    .then(() => true, () => false);
}

async function jointLabel() {
  return page.locator('#joint-label').textContent();
}

async function reconstructNow() {
  const reply = page.waitForResponse((r) => r.url().endsWith('/api/reconstruct'));
  await key('r');
  const response = await reply;
  await page.waitForFunction(() => !document.getElementById('recon-status').textContent.startsWith('reconstructing'));
  return response;
}

// The two small screens of the issue: the header path is whole at 1024 × 768, and the key help
// is in view at 1280 × 720; and on a 1920 × 1080 screen the 3D panel is larger than the old
// 320 px. Screenshots go to $SHOTS, if set, to be looked at.
async function layout() {
  for (const [width, height] of [[1024, 768], [1280, 720], [1920, 1080]]) {
    await page.setViewportSize({ width, height });
    await page.waitForTimeout(200);
    const source = await page.$eval('#source', (e) => [e.scrollWidth, e.clientWidth, e.textContent]);
    check(source[0] <= source[1] && source[2].includes('every2.pose2d.json'), `${width}: path not cut: ${source}`);
    const help = await page.locator('#help').boundingBox();
    check(help.y + help.height <= height && help.x + help.width <= width, `${width}x${height}: key help in view: ${JSON.stringify(help)}`);
    const strip = await page.locator('#strip').boundingBox();
    check(strip.width > width / 2, `${width}: the strip spans the page`);
    const scroll = await page.evaluate(() => [document.documentElement.scrollWidth, window.innerWidth]);
    check(scroll[0] <= scroll[1], `${width}: no sideways scrolling: ${scroll}`);
    const tall = await page.evaluate(() => [document.documentElement.scrollHeight, window.innerHeight]);
    check(tall[0] <= tall[1], `${width}x${height}: no vertical scrolling: ${tall}`);
    const [picture, aside] = [await page.locator('#frame').boundingBox(), await page.locator('aside').boundingBox()];
    check(picture.x + picture.width <= aside.x, `${width}: the picture clears the side panel: ${picture.x + picture.width} > ${aside.x}`);
    const figure = await page.locator('#figure').boundingBox();
    check(figure.y + figure.height <= height && (width < 1920 || figure.width > 400), `${width}: 3D panel ${JSON.stringify(figure)}`);
    if (process.env.SHOTS) await page.screenshot({ path: `${process.env.SHOTS}/annotate-${width}x${height}.png` });
  }
}

const PHASES = {
  detect: async () => {
    const truth = JSON.parse(await import('node:fs').then((fs) => fs.readFileSync(rest[0], 'utf8')));
    const tolerance = Number(rest[1]);
    const count = { drags: 0, clicks: 0, enters: 0, steps: 0, unsure: 0 };
    const frames = await page.evaluate(() => app.frames);
    check(frames.length === truth.length, `${frames.length} frames to annotate, ${truth.length} in the truth`);
    // A filled session opens on its first frame: none is complete.
    await onFrame(frames[0]);
    if (process.env.SHOTS) await page.screenshot({ path: `${process.env.SHOTS}/detect.png` });
    for (const [i, frame] of frames.entries()) {
      if (i > 0) {
        await key('ArrowRight');
        count.steps += 1;
        await onFrame(frame);
      }
      const states = await page.evaluate((f) => app.joints.get(f), frame);
      check(states && states.length === JOINTS, `frame ${frame} is filled`);
      const unsure = states.filter((s) => s.copied && s.confidence < 0.5).length;
      if (unsure && !count.unsure && process.env.SHOTS) await page.screenshot({ path: `${process.env.SHOTS}/detect-unsure.png` });
      count.unsure += unsure;
      for (const [j, s] of states.entries()) {
        if (!s.copied) continue;
        const [du, dv] = [s.copied[0] - truth[i][j][0], s.copied[1] - truth[i][j][1]];
        if (Math.hypot(du, dv) > tolerance) {
          await drag(s.copied, truth[i][j]);
          count.drags += 1;
          await saved();
        }
      }
      // Joints the detector did not find are asked for in order, as when clicking from scratch.
      for (;;) {
        const next = await page.evaluate((f) => app.joints.get(f).indexOf('pending'), frame);
        if (next < 0) break;
        await click(truth[i][next]);
        count.clicks += 1;
        await saved();
      }
      if ((await page.evaluate((f) => app.joints.get(f).some((s) => s.copied), frame))) {
        await key('Enter');
        count.enters += 1;
        await saved();
      }
      check(await page.evaluate((f) => progressOf(app.joints.get(f)) === 'complete', frame), `frame ${frame} complete`);
    }
    console.log(JSON.stringify(count));
  },
  flip: async () => {
    // Every frame is complete, so the page opens on the last: go to frame 3 by the strip.
    await page.locator('#strip .cell').nth(3).click();
    await onFrame(3);
    check((await page.locator('#help').textContent()).includes('flip a limb (Shift: release)'), 'flipping is documented');
    await reconstructNow();
    const signs = () => page.evaluate(() => Object.fromEntries([...app.poses].map(([f, p]) => [f, p.signs])));
    const before = await signs();
    // A point 40 % along the right thigh as the 3D view draws it, in screen pixels.
    const [x, y] = await page.evaluate(() => {
      const [p, q] = app.figure.lines[app.view.segment_names.indexOf('right_thigh')];
      const canvas = document.getElementById('figure');
      const r = canvas.getBoundingClientRect();
      const k = r.width / canvas.width;
      return [r.left + k * (0.6 * p[0] + 0.4 * q[0]), r.top + k * (0.6 * p[1] + 0.4 * q[1])];
    });
    await page.mouse.move(x, y);
    check(await page.evaluate(() => app.view.segment_names[app.hover]) === 'right_thigh', 'the thigh is under the pointer');
    const flipped = page.waitForResponse((r) => r.url().endsWith('/api/depth-sign'));
    const solved = page.waitForResponse((r) => r.url().endsWith('/api/reconstruct'));
    await page.mouse.down();
    await page.mouse.up();
    check((await flipped).status() === 200, 'the flip is saved');
    check((await solved).status() === 200, 'the clip is solved again');
    await page.waitForFunction(() => document.getElementById('recon-status').textContent.includes('Solved again'));
    const message = await page.locator('#recon-status').textContent();
    const fixed = await page.evaluate(() => fixedSigns(3)[app.view.segment_names.indexOf('right_thigh')]);
    await page.mouse.move(5, 5); // off the figure: no hover mark in the picture
    if (process.env.SHOTS) await page.screenshot({ path: `${process.env.SHOTS}/flip.png` });
    console.log(JSON.stringify({ message, fixed, before, after: await signs() }));
  },
  async first() {
    await onFrame(0);
    check((await jointLabel()).includes('left shoulder'), 'frame 0 starts at the left shoulder');
    for (let j = 0; j < JOINTS; j += 1) await click(point(0, j));
    check((await jointLabel()).includes('frame complete'), 'frame 0 complete');
    // Drag the left shoulder 6 px right and 4 px down.
    const [u, v] = point(0, 0);
    await drag([u, v], [u + 6, v + 4]);
    await markerAt([u + 6, v + 4], LEFT, 'dragged left shoulder');
    // A nudge shorter than a drag (2 screen px) moves the point by as much, not the next joint.
    const [nx, ny] = await screen([u + 6, v + 4]);
    await page.mouse.move(nx, ny);
    await page.mouse.down();
    await page.mouse.move(nx + 2, ny, { steps: 2 });
    await page.mouse.up();
    const nudged = await page.evaluate(() => app.joints.get(app.frames[0])[0]);
    const [ex] = await screen([u + 6, v + 4]);
    const moved = (await screen(nudged))[0] - ex;
    check(Math.abs(moved - 2) < 0.5, `a 2 px nudge moves the point 2 px: ${moved}`);
    check((await jointLabel()).includes('frame complete'), 'a nudge places no joint');

    await key('ArrowRight');
    await onFrame(1);
    await click([150, 110]); // a wrong click, undone
    await key('z');
    check((await jointLabel()).includes('left shoulder'), 'undo took the click back');
    for (let j = 0; j < 5; j += 1) await click(point(1, j));
    check((await jointLabel()).includes('right wrist'), 'frame 1 asks for the right wrist');
    await key('h');
    for (let j = 6; j < JOINTS; j += 1) await click(point(1, j));

    await key('ArrowRight');
    await onFrame(2);
    await key('c'); // frame 1's points to confirm; its right wrist, not visible there, asked again
    check((await jointLabel()).includes('right wrist'), `the hidden joint is not copied: ${await jointLabel()}`);
    check((await page.locator('#joints li.to-confirm').count()) === 11, '11 points to confirm');
    await toConfirmAt(point(1, 0), LEFT, 'copied left shoulder');
    if (process.env.SHOTS) await page.screenshot({ path: `${process.env.SHOTS}/annotate-copied.png` });
    await key('h');
    check((await jointLabel()).includes('11 copied point(s) to confirm'), `asks to confirm: ${await jointLabel()}`);
    const [hu, hv] = point(1, 6);
    await drag([hu, hv], [hu + 5, hv + 5]); // moving a copied point confirms it
    await markerAt([hu + 5, hv + 5], LEFT, 'dragged copied left hip');
    check((await jointLabel()).includes('10 copied point(s)'), `a moved point is confirmed: ${await jointLabel()}`);
    await click(point(1, 1)); // a click on a dashed ring confirms it where it is
    check((await jointLabel()).includes('9 copied point(s)'), `a clicked ring is confirmed: ${await jointLabel()}`);
    await markerAt(point(1, 1), RIGHT, 'clicked copied right shoulder');
    check((await stripClasses())[2].includes('half'), 'not complete before Enter');
    await key('Enter');
    check((await jointLabel()).includes('frame complete'), 'complete after Enter');
    await markerAt(point(1, 0), LEFT, 'confirmed left shoulder');
    check((await stripClasses())[2].includes('complete'), 'the strip shows frame 2 complete');

    await key('ArrowRight');
    await onFrame(3);
    for (let j = 0; j < 3; j += 1) await click(point(3, j));
    await saved();
    const response = await reconstructNow();
    const text = await page.locator('#recon-status').textContent();
    console.log(JSON.stringify({ reconstruct_status: response.status(), message: text }));
  },
  async resume() {
    await onFrame(3); // the first frame not complete
    const cells = await stripClasses();
    check(cells.length === 4 && cells.slice(0, 3).every((c) => c === 'cell complete'), `strip: ${cells}`);
    check(cells[3] === 'cell half current', `strip: frame 3 half done and shown: ${cells}`);
    check((await jointLabel()).includes('right elbow'), 'frame 3 resumes at its 4th joint');
    await markerAt(point(3, 0), LEFT, 'saved left shoulder of frame 3');
    await markerAt(point(3, 1), RIGHT, 'saved right shoulder of frame 3');
    for (let j = 3; j < JOINTS; j += 1) await click(point(3, j));
    await key('ArrowLeft');
    await onFrame(2);
    const [hu, hv] = point(1, 6);
    await markerAt([hu + 5, hv + 5], LEFT, 'dragged left hip of frame 2');
    await saved();
    // Quit asks first: refused, the page goes on; accepted, the server stops.
    let asked = '';
    page.once('dialog', (d) => { asked = d.message(); d.dismiss(); });
    await page.click('#quit');
    await page.waitForTimeout(300);
    check(asked.includes('Stop the annotation server'), `Quit asks: ${asked}`);
    check(await page.locator('#strip').isVisible(), 'a refused Quit keeps the page');
    page.once('dialog', (d) => d.accept());
    await page.click('#quit');
    await page.waitForFunction(() => document.body.textContent.includes('has stopped'));
    check((await page.textContent('body')).includes('the command to run next'), 'the page points to the terminal');
    await page.setViewportSize({ width: 1000, height: 700 }); // nothing left to redraw: no error
    await page.keyboard.press('ArrowRight');
    await page.waitForTimeout(300);
  },
  async reconstruct() {
    await onFrame(0);
    check((await page.locator('#frame-label').textContent()).includes('1 of 2'), 'every 2nd of 4 images');
    check((await stripClasses()).join() === 'cell untouched current,cell untouched', 'strip: nothing done yet');
    // Zoom by the wheel about the pointer: the image point under it stays there.
    const [wx, wy] = await screen(point(0, 1));
    await page.mouse.move(wx, wy);
    await page.mouse.wheel(0, -300);
    await page.waitForFunction(() => app.zoom > 1.5);
    const [zx, zy] = await screen(point(0, 1));
    check(Math.hypot(zx - wx, zy - wy) < 1, `the wheel zooms about the pointer: ${[wx, wy]} -> ${[zx, zy]}`);
    for (let j = 0; j < 3; j += 1) await click(point(0, j)); // precise clicks while zoomed
    // Dragging where no point is pans, and places nothing.
    const pan = await page.evaluate(() => app.pan.slice());
    await drag([60, 70], [50, 62]);
    const panned = await page.evaluate(() => app.pan.slice());
    check(Math.abs(panned[0] - pan[0] - 10) < 0.5 && Math.abs(panned[1] - pan[1] - 8) < 0.5, `pan ${pan} -> ${panned}`);
    check((await jointLabel()).includes('right elbow'), `a pan places no point: ${await jointLabel()}`);
    await key('+');
    check((await page.evaluate(() => app.zoom)) > 2.5, '+ zooms in');
    await key('-');
    await key('0');
    check((await page.evaluate(() => app.zoom)) === 1, '0 shows the whole frame');
    for (let j = 3; j < JOINTS; j += 1) await click(point(0, j));
    await saved();
    const response = await reconstructNow();
    check(response.ok(), `reconstruct now answered ${response.status()}: ${await response.text()}`);
    check(!(await page.locator('#recon-status').getAttribute('class')), 'no error shown');
    const lit = await page.evaluate(() => {
      const c = document.getElementById('figure');
      const data = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < data.length; i += 4) n += data[i] > 0;
      return n;
    });
    check(lit > 200, `the 3D figure is drawn (${lit} pixels)`);
    // Turning the figure by drag redraws it differently.
    const before = await page.locator('#figure').screenshot();
    const box = await page.locator('#figure').boundingBox();
    await page.mouse.move(box.x + 100, box.y + 100);
    await page.mouse.down();
    await page.mouse.move(box.x + 180, box.y + 120, { steps: 4 });
    await page.mouse.up();
    check(!before.equals(await page.locator('#figure').screenshot()), 'dragging turns the figure');
    // An edit after the reconstruction marks the 3D view out of date, until R again.
    check(!(await page.locator('#figure-box.stale').count()), 'fresh after reconstruct');
    const [u, v] = point(0, 11);
    await drag([u, v], [u + 3, v]);
    await drag([u + 3, v], [u, v]);
    await saved();
    check(await page.locator('#figure-box.stale').isVisible(), 'out of date after an edit');
    check((await page.locator('#recon-status').textContent()).includes('Out of date'), 'said in words');
    const again = await reconstructNow();
    check(!(await page.locator('#figure-box.stale').count()), 'fresh again after R');
    await layout();
    console.log(await again.text()); // of the clicks as saved last
  },
  async video() {
    await onFrame(0);
    check((await page.locator('#frame-label').textContent()).includes('1 of 20'), '2 s at 10 fps is 20 frames');
    const first = await pictureDigest();
    const placeholder = await page.evaluate(() => {
      const c = document.getElementById('figure');
      const data = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < data.length; i += 4) n += data[i] > 0;
      return n;
    });
    check(placeholder > 50, `before any reconstruction the 3D panel says what will appear (${placeholder} pixels)`);
    const failed = await reconstructNow(); // no complete frame yet
    check(!failed.ok() && (await page.locator('#recon-status').getAttribute('class')) === 'error', 'the failure is shown');
    await page.waitForTimeout(100);
    const expected = problems.findIndex((p) => p.includes('status of 400'));
    if (expected >= 0) problems.splice(expected, 1); // the refused request, as the console reports it
    for (let j = 0; j < JOINTS; j += 1) await click(videoPoint(j));
    check((await page.locator('#recon-status').getAttribute('class')) !== 'error', 'the failure goes once the frame changes');
    check((await page.locator('#recon-status').textContent()).includes('once a frame has all 12 joints'), 'the hint is back');
    await key('ArrowRight');
    await onFrame(1);
    await page.waitForFunction(() => !document.getElementById('video').seeking);
    check(await pictureChangesFrom(first), 'frame 1 shows another picture');
    await key('ArrowLeft');
    await onFrame(0);
    await markerAt(videoPoint(0), LEFT, 'frame 0 left shoulder');
    await saved();
  },
};

try {
  await page.goto(url);
  if (phase === 'broken') {
    await page.waitForSelector('#message:not([hidden])', { timeout: 15000 });
    const text = await page.locator('#message').textContent();
    check(text.includes('ffmpeg -i') && text.includes('reconstruct annotate frames/'), `the hint is shown: ${text}`);
    problems.length = 0; // the failed decode is reported on the console too
  } else if (PHASES[phase]) {
    await page.waitForSelector('body[data-ready="true"]', { timeout: 15000 });
    const help = await page.locator('#help').textContent();
    check(help.includes('Backspace') && help.includes('not visible') && help.includes('Enter'), 'keys documented');
    const legend = page.locator('#legend');
    check(await legend.isVisible(), 'the legend is shown');
    check((await legend.textContent()).includes("left = the person's own left"), 'left is the person\'s left');
    await PHASES[phase]();
  } else {
    throw new Error(`unknown phase ${phase}`);
  }
  check(problems.length === 0, problems.join('\n'));
} catch (e) {
  await page.screenshot({ path: process.env.SCREENSHOT || '/tmp/annotate-failure.png' }).catch(() => {});
  console.error(e.stack || String(e));
  console.error(problems.join('\n'));
  process.exitCode = 1;
} finally {
  await browser.close();
}
