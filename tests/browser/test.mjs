// Headless-Chromium tests of the wmr playground page and of the run report's replay.
// Run by tests/browser/run.sh, which builds what they need and sets:
//   WMR   the wmr binary          PAGE  the playground page (index.html)
//   OUT   a scratch folder (screenshots are left in OUT/screens for people to look at)
//   CHROMIUM  the browser (default /usr/bin/chromium)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const WMR = process.env.WMR;
const PAGE = process.env.PAGE;
const OUT = process.env.OUT;
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
for (const [k, v] of Object.entries({ WMR, PAGE, OUT })) if (!v) throw new Error(`set ${k} (tests/browser/run.sh does)`);
const SCREENS = path.join(OUT, 'screens');
fs.mkdirSync(SCREENS, { recursive: true });
const pageUrl = (hash = '') => pathToFileURL(PAGE).href + hash;

let browser;
before(async () => {
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--disable-quic', '--no-first-run'],
  });
});
after(async () => { await browser?.close(); });

/** A new page that records console errors and uncaught exceptions. */
async function open(url, viewport = { width: 1280, height: 800 }) {
  const context = await browser.newContext({ viewport, acceptDownloads: true });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`exception: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  await page.goto(url);
  return { page, context, errors };
}

/** The last row of a run's trajectory.csv, as {t, x, y, theta}. */
function csvLast(dir) {
  const lines = fs.readFileSync(path.join(dir, 'trajectory.csv'), 'utf8').trimEnd().split('\n');
  const head = lines[0].split(','), last = lines[lines.length - 1].split(',');
  const get = (k) => Number(last[head.indexOf(k)]);
  return { t: get('t'), x: get('x'), y: get('y'), theta: get('theta') };
}

function wmrRun(scenario, dir) {
  fs.rmSync(dir, { recursive: true, force: true });
  execFileSync(WMR, ['run', scenario, '--out', dir, '--quiet'], { stdio: ['ignore', 'inherit', 'inherit'] });
  return csvLast(dir);
}

function assertSameState(got, want, what) {
  for (const k of ['t', 'x', 'y', 'theta']) {
    assert.ok(Number.isFinite(got[k]), `${what}: ${k} is ${got[k]}`);
    assert.ok(Math.abs(got[k] - want[k]) <= 1e-9, `${what}: ${k} = ${got[k]}, native ${want[k]}`);
  }
}

/** Decode an 8-bit RGB(A) PNG (what Chromium writes) to {width, height, channels, pixels}. */
function decodePng(buf) {
  let off = 8, width = 0, height = 0, type = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off), kind = buf.toString('ascii', off + 4, off + 8);
    const body = buf.subarray(off + 8, off + 8 + len);
    if (kind === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4); type = body[9];
      assert.equal(body[8], 8, 'bit depth 8');
      assert.equal(body[12], 0, 'not interlaced');
    } else if (kind === 'IDAT') idat.push(body);
    off += 12 + len;
  }
  const ch = type === 6 ? 4 : type === 2 ? 3 : 0;
  assert.ok(ch, `colour type ${type}`);
  const raw = zlib.inflateSync(Buffer.concat(idat)), stride = width * ch;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= ch ? px[y * stride + x - ch] : 0, b = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= ch && y > 0 ? px[(y - 1) * stride + x - ch] : 0;
      let v = src[x];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      px[y * stride + x] = v & 255;
    }
  }
  return { width, height, channels: ch, pixels: px };
}

/** Fractions of non-white pixels and the number of distinct colours of a screenshot. */
function ink(png) {
  const { width, height, channels, pixels } = decodePng(png);
  let dark = 0;
  const colours = new Set();
  for (let i = 0; i < width * height; i++) {
    const r = pixels[i * channels], g = pixels[i * channels + 1], b = pixels[i * channels + 2];
    if (r < 235 || g < 235 || b < 235) dark++;
    if (colours.size < 5000) colours.add((r << 16) | (g << 8) | b);
  }
  return { width, height, inked: dark / (width * height), colours: colours.size };
}

/** Play the loaded scenario to its end at top speed; returns the last row as {t, x, y, theta}. */
async function playToEnd(page) {
  await page.selectOption('#speed', 'Infinity');
  await page.evaluate(() => { if (!window.wmrPlayground.playing) window.wmrPlayground.toggle(); });
  return finalState(page);
}

/** The page's logged path: [t, x, y] every 100th kept row (1 s). */
function trail(page) {
  return page.evaluate(() => {
    const p = window.wmrPlayground, t = p.col('t'), x = p.col('x'), y = p.col('y'), out = [];
    for (let i = 0; i < p.n; i += 100) out.push([t(i), x(i), y(i)]);
    return out;
  });
}

/** Wait until the run has finished (and caught up after a change), then read its last row. */
async function finalState(page) {
  await page.waitForFunction(() => {
    const p = window.wmrPlayground;
    return p.pending === null && p.e.x.wmr_status() === 1 && p.e.x.wmr_ticks_done() >= p.target;
  }, null, { timeout: 60000 });
  return page.evaluate(() => {
    const l = window.wmrPlayground.e.last();
    return { t: l[0], x: l[1], y: l[2], theta: l[3] };
  });
}

test('the playground page loads with no console errors and answers the keys', async () => {
  const { page, context, errors } = await open(pageUrl());
  await page.waitForSelector('body.ready', { timeout: 30000 });
  const names = await page.$$eval('#scenario option', (o) => o.map((x) => x.value));
  for (const n of ['paper', 'paper-pd', 'table1', 'paper-mismatch', 'complex', 'corridor']) assert.ok(names.includes(n), n);
  const laws = await page.$$eval('#law option', (o) => o.map((x) => x.value));
  for (const n of ['scenario', 'paper', 'pd', 'enhanced']) assert.ok(laws.includes(n), n);
  // s steps 0.1 s, space plays, space again pauses
  await page.keyboard.press('s');
  await page.waitForFunction(() => window.wmrPlayground.e.x.wmr_ticks_done() === 100);
  await page.keyboard.press(' ');
  await page.waitForFunction(() => window.wmrPlayground.e.x.wmr_ticks_done() > 300);
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.wmrPlayground.playing), false);
  const k = await page.evaluate(() => window.wmrPlayground.e.x.wmr_ticks_done());
  await page.keyboard.press('ArrowRight');
  await page.waitForFunction((k0) => window.wmrPlayground.e.x.wmr_ticks_done() === k0 + 100, k);
  // every shipped scenario and law loads, runs a little and draws without error
  for (const n of names) {
    await page.selectOption('#scenario', n);
    for (const l of ['scenario', 'pd', 'enhanced']) {
      await page.selectOption('#law', l);
      await page.keyboard.press('s');
      await page.waitForFunction(() => window.wmrPlayground.e.x.wmr_ticks_done() >= window.wmrPlayground.target);
    }
  }
  assert.equal(await page.textContent('#message'), '');
  assert.deepEqual(errors, []);
  await context.close();
});

test('paper for 60 s in the browser matches native wmr run to 1e-9', async () => {
  const { page, context, errors } = await open(pageUrl('#test=paper:60'));
  await page.waitForFunction(() => document.getElementById('wmr-test-result').textContent.length > 0, null, { timeout: 60000 });
  const el = await page.$('#wmr-test-result');
  const got = JSON.parse(await el.textContent());
  assert.deepEqual(Object.keys(got), ['t', 'x', 'y', 'theta']);
  const native = wmrRun('paper', path.join(OUT, 'native-paper'));
  assertSameState(got, native, 'paper:60');
  const tps = Number(await el.getAttribute('data-ticks-per-second'));
  console.log(`# browser: paper 60 s = ${await el.getAttribute('data-ticks')} ticks in ${await el.getAttribute('data-ms')} ms = ${tps} ticks/s`);
  fs.writeFileSync(path.join(OUT, 'browser-ticks-per-second.txt'), `${tps}\n`);
  assert.deepEqual(errors, []);
  await context.close();
});

test('every shipped scenario run in the browser ends where wmr run ends', async () => {
  const { page, context, errors } = await open(pageUrl());
  await page.waitForSelector('body.ready', { timeout: 30000 });
  const names = await page.$$eval('#scenario option', (o) => o.map((x) => x.value));
  for (const name of names) {
    const got = await page.evaluate((n) => {
      const e = window.wmrPlayground.e;
      window.wmrPlayground.playing = false;
      e.command('wmr_load_shipped', n);
      while (e.x.wmr_status() === 0) e.x.wmr_step(1000000, 0x7fffffff);
      const l = e.last();
      return { t: l[0], x: l[1], y: l[2], theta: l[3] };
    }, name);
    assertSameState(got, wmrRun(name, path.join(OUT, `native-${name}`)), name);
  }
  assert.deepEqual(errors, []);
  await context.close();
});

test('dragging an obstacle changes the trajectory; the exported TOML reruns to the same final state', async () => {
  const { page, context, errors } = await open(pageUrl());
  await page.waitForSelector('body.ready', { timeout: 30000 });
  const before = await playToEnd(page);
  assertSameState(before, csvLast(path.join(OUT, 'native-paper')), 'paper played in the page');
  const path0 = await trail(page);
  // drag the obstacle by its centre, 50 px down and 20 px left
  const at = await page.evaluate(() => {
    const p = window.wmrPlayground, q = p.view.px(p.setup.anchors[0]), r = p.view.canvas.getBoundingClientRect();
    return { x: r.left + q[0], y: r.top + q[1], anchor: p.setup.anchors[0] };
  });
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  for (let k = 1; k <= 10; k++) await page.mouse.move(at.x - 2 * k, at.y + 5 * k);
  await page.mouse.up();
  const moved = await page.evaluate(() => window.wmrPlayground.setup.anchors[0]);
  assert.ok(moved[1] < at.anchor[1] - 0.05, `the obstacle moved: ${JSON.stringify(at.anchor)} -> ${JSON.stringify(moved)}`);
  const after = await finalState(page);
  assert.equal(after.t, 60);
  // the paths part (the robot is pushed elsewhere) and meet again once past the obstacle
  const path1 = await trail(page);
  assert.equal(path1.length, path0.length);
  const apart = Math.max(...path0.map((p, i) => (assert.equal(p[0], path1[i][0]), Math.hypot(p[1] - path1[i][1], p[2] - path1[i][2]))));
  assert.ok(apart > 0.05, `the path moved by at most ${apart} m`);
  // a slider too, then export and rerun natively
  await page.evaluate(() => {
    const k = document.getElementById('knob-k1');
    k.value = '600';
    k.dispatchEvent(new Event('input', { bubbles: true }));
  });
  await page.waitForFunction(() => window.wmrPlayground.pending === null && window.wmrPlayground.scenario.controller.kinematic.k1 !== Math.SQRT2 / 4);
  const edited = await finalState(page);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
  const file = path.join(OUT, 'exported.toml');
  await download.saveAs(file);
  const text = fs.readFileSync(file, 'utf8');
  assert.match(text, /\[\[obstacles\]\]/);
  assertSameState(edited, wmrRun(file, path.join(OUT, 'exported-run')), 'exported set-up under wmr run');
  assert.deepEqual(errors, []);
  await context.close();
});

test('the start pose, its heading and a waypoint are dragged with the mouse', async () => {
  const { page, context, errors } = await open(pageUrl());
  await page.waitForSelector('body.ready', { timeout: 30000 });
  await page.selectOption('#scenario', 'corridor');
  /** Drag from world point `p` by (dx, dy) pixels; returns once the change is applied. */
  const drag = async (p, dx, dy) => {
    const at = await page.evaluate((w) => {
      const pg = window.wmrPlayground, q = pg.view.px(w), r = pg.view.canvas.getBoundingClientRect();
      return [r.left + q[0], r.top + q[1]];
    }, p);
    await page.mouse.move(at[0], at[1]);
    await page.mouse.down();
    for (let k = 1; k <= 5; k++) await page.mouse.move(at[0] + dx * k / 5, at[1] + dy * k / 5);
    await page.mouse.up();
    await page.waitForFunction(() => window.wmrPlayground.pending === null);
  };
  const setup = () => page.evaluate(() => {
    const p = window.wmrPlayground;
    return { ref: p.setup.reference_points, start: p.scenario.robot.initial, points: p.scenario.reference.points };
  });
  const s0 = await setup();
  await drag(s0.ref[2], 0, -30);
  const s1 = await setup();
  assert.ok(s1.ref[2][1] > s0.ref[2][1] + 0.1, `waypoint 2: ${s0.ref[2]} -> ${s1.ref[2]}`);
  assert.equal(s1.points[2][0], s0.points[2][0], 'the waypoint keeps its time');
  await drag([s0.start.x, s0.start.y], 25, 0);
  const s2 = await setup();
  assert.ok(s2.start.x > s0.start.x + 0.1, `start x: ${s0.start.x} -> ${s2.start.x}`);
  const handle = await page.evaluate(() => window.wmrPlayground.handles()[0].p);
  await drag(handle, 0, -30);
  const s3 = await setup();
  assert.ok(s3.start.heading_deg > 20, `heading: ${s2.start.heading_deg} -> ${s3.start.heading_deg}`);
  assert.equal(await page.textContent('#message'), '');
  assert.deepEqual(errors, []);
  await context.close();
});

for (const [name, viewport] of [['desktop', { width: 1280, height: 800 }], ['phone', { width: 390, height: 844 }]]) {
  test(`a screenshot of the playground at ${name} width is not blank and fits the width`, async () => {
    const { page, context, errors } = await open(pageUrl(), viewport);
    await page.waitForSelector('body.ready', { timeout: 30000 });
    await page.selectOption('#scenario', 'complex');
    await page.evaluate(() => { window.wmrPlayground.target = 40000; });
    await page.waitForFunction(() => window.wmrPlayground.e.x.wmr_ticks_done() >= 40000, null, { timeout: 60000 });
    await page.waitForTimeout(100);
    const shot = await page.screenshot({ path: path.join(SCREENS, `playground-${name}.png`) });
    const full = await page.screenshot({ path: path.join(SCREENS, `playground-${name}-full.png`), fullPage: true });
    const s = ink(shot);
    assert.equal(s.width, viewport.width);
    assert.ok(s.inked > 0.04 && s.colours > 50, `blank? ${JSON.stringify(s)}`);
    assert.ok(ink(full).inked > 0.04);
    const world = ink(await page.locator('#world').screenshot());
    assert.ok(world.inked > 0.05 && world.colours > 30, `blank world canvas? ${JSON.stringify(world)}`);
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 0, `the page is ${overflow} px wider than the ${name} viewport`);
    assert.deepEqual(errors, []);
    await context.close();
  });
}

/** Pixels of the world canvas within 2 of each colour [r, g, b] of `colours` (by name). */
async function canvasColours(page, colours) {
  return page.evaluate((want) => {
    const c = document.getElementById('world');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const out = {};
    for (const k of Object.keys(want)) out[k] = 0;
    for (let i = 0; i < d.length; i += 4) {
      for (const [k, [r, g, b]] of Object.entries(want)) {
        if (Math.abs(d[i] - r) <= 2 && Math.abs(d[i + 1] - g) <= 2 && Math.abs(d[i + 2] - b) <= 2) out[k]++;
      }
    }
    return out;
  }, colours);
}

test('a lidar scenario draws the latest scan and the controller\'s local map live', async () => {
  const { page, context, errors } = await open(pageUrl());
  await page.waitForSelector('body.ready', { timeout: 30000 });
  // the colours playground.js draws the hits (#e8710a) and the map's points (#8e24aa) in
  const colours = { hit: [232, 113, 10], map: [142, 36, 170] };
  const toml = fs.readFileSync(new URL('../../scenarios/narrow.toml', import.meta.url), 'utf8');
  await page.evaluate((t) => window.wmrPlayground.loadToml(t, 'narrow.toml'), toml);
  assert.equal(await page.textContent('#message'), 'loaded narrow.toml');
  assert.ok(await page.isVisible('.lidar-only'), 'the legend names the beams and the map');
  const pcAt = async (ticks) => {
    await page.evaluate((k) => { window.wmrPlayground.target = k; }, ticks);
    await page.waitForFunction((k) => window.wmrPlayground.e.x.wmr_ticks_done() >= k && !window.wmrPlayground.dirty, ticks, { timeout: 60000 });
    return page.evaluate(() => window.wmrPlayground.perception);
  };
  const early = await pcAt(1001);
  // the API: the scan of t = 1 s with its hits, the map's points, the goal planner's path
  assert.equal(early.scan.t, 1);
  assert.ok(early.scan.hits.length > 300, `${early.scan.hits.length} hits`);
  assert.ok(early.map.points.length > 300, `${early.map.points.length} map points`);
  assert.ok(early.path.length >= 2, 'a planned path');
  const drawnEarly = await canvasColours(page, colours);
  assert.ok(drawnEarly.hit > 100 && drawnEarly.map > 100, JSON.stringify(drawnEarly));
  // live: later the scan is a newer one from elsewhere, and the map has grown
  const late = await pcAt(4001);
  assert.equal(late.scan.t, 4);
  assert.notDeepEqual(late.scan.origin, early.scan.origin);
  const drawnLate = await canvasColours(page, colours);
  assert.ok(drawnLate.hit > 100 && drawnLate.map > 100, JSON.stringify(drawnLate));
  await page.screenshot({ path: path.join(SCREENS, 'playground-lidar.png') });
  // a scenario without a lidar draws neither
  await page.selectOption('#scenario', 'paper');
  const none = await pcAt(1001);
  assert.equal(none, null);
  assert.deepEqual(await canvasColours(page, colours), { hit: 0, map: 0 });
  assert.ok(!(await page.isVisible('.lidar-only')));
  assert.deepEqual(errors, []);
  await context.close();
});

test('the run report replays the run: scrubber, plot marker, no console errors', async () => {
  const dir = path.join(OUT, 'native-paper');
  if (!fs.existsSync(path.join(dir, 'report.html'))) wmrRun('paper', dir);
  for (const [name, viewport] of [['desktop', { width: 1280, height: 800 }], ['phone', { width: 390, height: 844 }]]) {
    const { page, context, errors } = await open(pathToFileURL(path.join(dir, 'report.html')).href, viewport);
    await page.waitForFunction(() => window.wmrReplay && window.wmrReplay.frames > 100);
    assert.equal(await page.evaluate(() => window.wmrReplay.time()), 60);
    await page.evaluate(() => {
      const s = document.getElementById('wmr-replay-time');
      s.value = '300';
      s.dispatchEvent(new Event('input', { bubbles: true }));
    });
    const t = await page.evaluate(() => window.wmrReplay.time());
    assert.ok(Math.abs(t - 18) < 0.1, `scrubbed to ${t}`);
    // a click on a plot seeks there and the scrubber follows
    await page.locator('#wmr-replay-torques').scrollIntoViewIfNeeded();
    const box = await page.locator('#wmr-replay-torques').boundingBox();
    await page.mouse.click(box.x + box.width * 0.75, box.y + box.height / 2);
    const t2 = await page.evaluate(() => window.wmrReplay.time());
    assert.ok(t2 > 35 && t2 < 55, `plot click sought to ${t2}`);
    assert.ok(Math.abs(Number(await page.inputValue('#wmr-replay-time')) / 1000 * 60 - t2) < 0.1);
    await page.click('#wmr-replay-play');
    await page.waitForFunction((t0) => window.wmrReplay.time() > t0 + 0.5, t2);
    await page.click('#wmr-replay-play');
    const replay = page.locator('#wmr-replay');
    await replay.scrollIntoViewIfNeeded();
    const s = ink(await replay.screenshot({ path: path.join(SCREENS, `replay-${name}.png`) }));
    assert.ok(s.inked > 0.05 && s.colours > 50, `blank replay? ${JSON.stringify(s)}`);
    const overflow = await page.evaluate(() => {
      const r = document.getElementById('wmr-replay').getBoundingClientRect();
      return r.right - window.innerWidth;
    });
    assert.ok(overflow <= 0, `the replay is ${overflow} px wider than the ${name} viewport`);
    assert.deepEqual(errors, []);
    await context.close();
  }
});
