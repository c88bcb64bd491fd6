// Checks the `reconstruct analyze` page (report.html) in headless Chromium, offline. Run by
// crates/cli/tests/analyze.rs:
//
//   node report.mjs <report.html> <screenshot folder>
//
// The time cursor of every chart follows the figure's slider; pointing at a chart shows the
// values of that frame (the page's own data); no text of a chart overlaps another; the page does
// not overflow at 480 px; the figure has a legend and a head, and the wheel zooms it. Writes
// report-1280.png and report-480.png (full pages) into the folder. Prints "ok" and a JSON line.

import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';

const [file, shots] = process.argv.slice(2);
const url = pathToFileURL(file).href;

function check(condition, message) {
  if (!condition) throw new Error(`check failed: ${message}`);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const problems = [];
const requests = [];
async function open(width) {
  const page = await browser.newPage({ viewport: { width, height: 800 } });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => m.type() === 'error' && problems.push(`console: ${m.text()}`));
  page.on('request', (r) => r.url() !== url && !r.url().startsWith('data:') && requests.push(r.url()));
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.figure === 'drawn');
  return page;
}

const result = {};
try {
  const page = await open(1280);
  const charts = await page.locator('svg[data-chart]').count();
  check(charts >= 5, `${charts} linked charts`);
  result.charts = charts;

  // The slider stops the playback and moves every chart's cursor to its frame's time.
  const frames = await page.evaluate(() => Number(document.getElementById('frame').max) + 1);
  const target = Math.floor(frames * 0.6);
  await page.locator('#frame').fill(String(target));
  const cursors = await page.evaluate((f) => {
    const D = JSON.parse(document.getElementById('figure-data').textContent);
    const t = (f * D.step) / D.fps;
    return Array.from(document.querySelectorAll('svg[data-chart]')).map((svg) => {
      const [x0, x1, left, right] = ['x0', 'x1', 'left', 'right'].map((k) => Number(svg.dataset[k]));
      const cursor = svg.querySelector('.cursor');
      return { want: left + ((t - x0) / (x1 - x0)) * (right - left), got: Number(cursor.getAttribute('x1')), shown: cursor.getAttribute('visibility') };
    });
  }, target);
  for (const c of cursors) check(c.shown === 'visible' && Math.abs(c.got - c.want) < 0.2, `cursor at ${c.got}, want ${c.want}`);
  const label = await page.locator('#frame-label').textContent();
  const number = await page.evaluate((f) => JSON.parse(document.getElementById('figure-data').textContent).numbers[f], target);
  check(label.startsWith(`frame ${number} `), `label "${label}" for frame ${number}`);
  result.label = label;

  // Pointing at the first chart shows the values of the frame under the pointer.
  const svg = page.locator('svg[data-chart="1"]');
  await svg.scrollIntoViewIfNeeded();
  const box = await svg.boundingBox();
  const geometry = await svg.evaluate((s) => ({ left: Number(s.dataset.left), right: Number(s.dataset.right), width: s.viewBox.baseVal.width }));
  const px = box.x + ((geometry.left + 0.3 * (geometry.right - geometry.left)) * box.width) / geometry.width;
  await page.mouse.move(px, box.y + box.height / 2);
  const tip = page.locator('#tooltip');
  check(await tip.isVisible(), 'the tooltip shows');
  const shown = await tip.evaluate((t) => ({ text: t.innerText, frame: Number(t.dataset.frame) }));
  const want = await page.evaluate((frame) => {
    const D = JSON.parse(document.getElementById('figure-data').textContent);
    const f = D.numbers.indexOf(frame);
    return D.charts[1].curves.map((c) => `${c.name}: ${c.ys[f].toFixed(2)} ${D.charts[1].unit}`);
  }, shown.frame);
  for (const line of want) check(shown.text.includes(line), `tooltip "${shown.text}" lacks "${line}"`);
  check(shown.text.includes(`frame ${shown.frame}, t = `), `tooltip head: ${shown.text}`);
  result.tooltip = shown.text.split('\n');
  // Clicking there shows that frame in the figure.
  await page.mouse.click(px, box.y + box.height / 2);
  check((await page.locator('#frame-label').textContent()).startsWith(`frame ${shown.frame} `), 'a click shows its frame');
  await page.mouse.move(0, 0);

  // No two texts of a chart overlap (legend entries, ticks, lane names, titles).
  const overlaps = await page.evaluate(() => {
    const found = [];
    document.querySelectorAll('.charts svg').forEach((svg, s) => {
      const boxes = Array.from(svg.querySelectorAll('text')).map((t) => [t.textContent, t.getBoundingClientRect()]);
      for (let i = 0; i < boxes.length; i++) {
        for (let j = i + 1; j < boxes.length; j++) {
          const [a, b] = [boxes[i][1], boxes[j][1]];
          if (a.left < b.right - 0.5 && b.left < a.right - 0.5 && a.top < b.bottom - 0.5 && b.top < a.bottom - 0.5) {
            found.push(`chart ${s}: "${boxes[i][0]}" and "${boxes[j][0]}"`);
          }
        }
      }
    });
    return found;
  });
  check(overlaps.length === 0, `overlapping labels: ${overlaps.join('; ')}`);

  // Each mark of the peak-speed chart tells its joint, frame and speed under the pointer.
  const tips = await page.evaluate(() => [...document.querySelectorAll('svg g.mark title')].map((t) => t.textContent));
  check(tips.length === 12 && tips.every((t) => /at frame \d+ .* m\/s$/.test(t)), `peak marks' tips: ${tips.slice(0, 3)}`);

  // The figure: a legend naming the sides and the head, a head drawn, and the wheel zooms.
  const legend = await page.locator('#figure-legend').innerText();
  for (const word of ['left', 'right', 'head', 'velocity']) check(legend.includes(word), `legend "${legend}" lacks ${word}`);
  const before = await page.evaluate(() => window.figure.zoom);
  const head = await page.evaluate(() => window.figure.head);
  const ring = await page.evaluate(([x, y, r]) => {
    const d = document.getElementById('figure').getContext('2d').getImageData(Math.round(x + r), Math.round(y), 1, 1).data;
    return Array.from(d);
  }, head);
  check(ring[3] > 0 && ring[0] < 160, `the head's ring is drawn: ${ring}`);
  await page.locator('#figure').scrollIntoViewIfNeeded();
  const canvas = await page.locator('#figure').boundingBox();
  await page.mouse.move(canvas.x + canvas.width / 2, canvas.y + canvas.height / 2);
  await page.mouse.wheel(0, -300);
  await page.waitForFunction((z) => window.figure.zoom > z * 1.3, before);
  result.zoom = [before, await page.evaluate(() => window.figure.zoom)];
  await page.mouse.move(0, 0);
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: `${shots}/report-1280.png`, fullPage: true });

  // At 480 px nothing is wider than the window.
  const narrow = await open(480);
  const widths = await narrow.evaluate(() => ({ page: document.documentElement.scrollWidth, window: window.innerWidth }));
  check(widths.page <= widths.window, `the page is ${widths.page} px wide in a ${widths.window} px window`);
  // The charts keep readable text (they scroll sideways in their box instead of shrinking).
  const tick = await narrow.evaluate(() => {
    const text = [...document.querySelectorAll('.charts svg text')].find((t) => t.getAttribute('font-size') === '11');
    return text.getBoundingClientRect().height;
  });
  check(tick >= 9, `at 480 px a chart's 11-unit text is ${tick} px tall`);
  result.narrow_tick_px = tick;
  await narrow.screenshot({ path: `${shots}/report-480.png`, fullPage: true });
  result.narrow = widths;
  check(requests.length === 0, `the page fetched ${requests.join(', ')}`);
  check(problems.length === 0, problems.join('\n'));
  console.log('ok');
  console.log(JSON.stringify(result));
} finally {
  await browser.close();
}
