// Drives the `reconstruct annotate` page in headless Chromium as a user would: clicks, keys,
// drags. Run by crates/cli/tests/annotate.rs, which starts the server, owns the image folder and
// checks the files written:
//
//   node annotate.mjs <url> first        annotate frames 0-2 fully (undo, drag, not visible,
//                                        copy previous), frame 3 partly; reconstruct
//   node annotate.mjs <url> resume       the saved points are shown; finish frame 3; quit
//   node annotate.mjs <url> reconstruct  click frame 0, reconstruct now; prints the pose3d reply
//   node annotate.mjs <url> video        fixtures/testsrc.webm: seek frames, click frame 0
//   node annotate.mjs <url> broken       a .webm the browser cannot decode: the ffmpeg hint shows
//
// Image point j of frame f is point(f, j) below (videoPoint(j) on the 80×60 video); the Rust side
// uses the same formulas.

import { chromium } from 'playwright-core';

const [url, phase] = process.argv.slice(2);
const point = (f, j) => [20 + 10 * j + f, 15 + 7 * j + 2 * f];
const videoPoint = (j) => [8 + 6 * j, 5 + 4 * j];
const LEFT = [0x4f, 0xc3, 0xf7]; // marker colours of app.js
const RIGHT = [0xff, 0x8a, 0x65];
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

// Screen position of image point [u, v] on the frame canvas.
async function screen([u, v]) {
  const box = await page.locator('#frame').boundingBox();
  const size = await page.evaluate(() => app.size);
  return [box.x + (u * box.width) / size[0], box.y + (v * box.height) / size[1]];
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

async function markerAt(p, colour, what) {
  const c = await colourAt(p);
  check(c.every((v, i) => Math.abs(v - colour[i]) <= 12), `${what}: a marker at ${p}, found rgb ${c}`);
}

// A digest of the frame canvas, to tell pictures apart.
async function pictureDigest() {
  return page.evaluate(() => {
    const canvas = document.getElementById('frame');
    const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    let h = 0;
    for (let i = 0; i < data.length; i += 1) h = (h * 31 + data[i]) >>> 0;
    return h;
  });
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

const PHASES = {
  async first() {
    await onFrame(0);
    check((await jointLabel()).includes('left shoulder'), 'frame 0 starts at the left shoulder');
    for (let j = 0; j < JOINTS; j += 1) await click(point(0, j));
    check((await jointLabel()).includes('frame complete'), 'frame 0 complete');
    // Drag the left shoulder 6 px right and 4 px down.
    const [u, v] = point(0, 0);
    await drag([u, v], [u + 6, v + 4]);
    await markerAt([u + 6, v + 4], LEFT, 'dragged left shoulder');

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
    await key('c'); // frame 1's points, right wrist not visible
    check((await jointLabel()).includes('frame complete'), 'copied frame is complete');
    const [hu, hv] = point(1, 6);
    await drag([hu, hv], [hu + 5, hv + 5]);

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
    check((await jointLabel()).includes('right elbow'), 'frame 3 resumes at its 4th joint');
    await markerAt(point(3, 0), LEFT, 'saved left shoulder of frame 3');
    await markerAt(point(3, 1), RIGHT, 'saved right shoulder of frame 3');
    for (let j = 3; j < JOINTS; j += 1) await click(point(3, j));
    await key('ArrowLeft');
    await onFrame(2);
    const [hu, hv] = point(1, 6);
    await markerAt([hu + 5, hv + 5], LEFT, 'dragged left hip of frame 2');
    await saved();
    await page.click('#quit');
    await page.waitForFunction(() => document.body.textContent.includes('has stopped'));
  },
  async reconstruct() {
    await onFrame(0);
    check((await page.locator('#frame-label').textContent()).includes('1 of 2'), 'every 2nd of 4 images');
    for (let j = 0; j < JOINTS; j += 1) await click(point(0, j));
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
    console.log(await response.text());
  },
  async video() {
    await onFrame(0);
    check((await page.locator('#frame-label').textContent()).includes('1 of 20'), '2 s at 10 fps is 20 frames');
    const first = await pictureDigest();
    for (let j = 0; j < JOINTS; j += 1) await click(videoPoint(j));
    await key('ArrowRight');
    await onFrame(1);
    await page.waitForFunction(() => !document.getElementById('video').seeking);
    check((await pictureDigest()) !== first, 'frame 1 shows another picture');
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
    check(help.includes('Backspace') && help.includes('not visible'), 'keys documented');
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
