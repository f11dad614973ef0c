// End-to-end check of `roost view` in headless Debian chromium, driven by
// Playwright (playwright-core; no downloaded browser). Run from anywhere:
//   node tests/e2e/viewer.mjs
// Env: ROOST_BIN (default target/ci/roost), CHROMIUM (default /usr/bin/chromium),
// E2E_OUT (default target/e2e, where viewer.png goes).
import { spawn, spawnSync } from 'node:child_process';
import { mkdirSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const bin = process.env.ROOST_BIN || path.join(root, 'target/ci/roost');
const outDir = process.env.E2E_OUT || path.join(root, 'target/e2e');
const N = 50;

let server, browser;
const steps = [];
function ok(name, detail = '') { steps.push(name); console.log(`ok   ${name}${detail ? ': ' + detail : ''}`); }
function fail(msg) { throw new Error(msg); }

function startServer(args = ['--robots', String(N)]) {
  return new Promise((resolve, reject) => {
    if (server) { server.removeAllListeners('exit'); server.kill(); }
    server = spawn(bin, ['view', ...args, '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
    let buf = '';
    const timer = setTimeout(() => reject(new Error(`no URL from ${bin} within 20 s; got ${JSON.stringify(buf)}`)), 20000);
    server.stdout.on('data', (d) => {
      buf += d;
      const m = buf.match(/^roost view: (http:\/\/\S+)\n/);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    server.stderr.on('data', (d) => process.stderr.write(`[roost] ${d}`));
    server.on('exit', (code) => reject(new Error(`roost view exited with ${code}`)));
  });
}

async function waitFor(page, fn, arg, what, timeout = 10000) {
  try {
    await page.waitForFunction(fn, arg, { timeout, polling: 50 });
  } catch (e) {
    const state = await page.evaluate(() => ({ tick: __roost.tick, informed: __roost.informedCount,
      playing: __roost.playing, selected: __roost.selected, errors: __roost.errors })).catch(() => ({}));
    fail(`timed out waiting for ${what}; page state ${JSON.stringify(state)}`);
  }
}

async function main() {
  const url = await startServer();
  ok('server started', url);
  // Playwright gives the browser a fresh temporary profile of its own.
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-quic',
      '--no-first-run', '--disable-component-update', '--disable-sync'],
  });
  const page = await browser.newPage({ viewport: { width: 1200, height: 760 } });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });

  // 1. The page loads and receives the run.
  await page.goto(url);
  await waitFor(page, (n) => window.__roost && __roost.connected && __roost.robots === n && __roost.tick === 0, N, 'the first frame');
  ok('page loads', `${await page.title()}, ${N} robots, frame of ${await page.evaluate(() => __roost.frameBytes)} bytes`);

  // 2. Robots are drawn: the canvas holds the robot colours.
  await page.waitForTimeout(200);
  const pixels = await page.evaluate(() => {
    const c = document.getElementById('arena'), g = c.getContext('2d');
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const robotColours = [[0x3b, 0x82, 0xf6], [0xf5, 0x9e, 0x0b], [0xa8, 0x55, 0xf7]];
    let robot = 0, floor = 0;
    const distinct = new Set();
    for (let i = 0; i < d.length; i += 4 * 7) {
      distinct.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      if (robotColours.some(([r, g2, b]) => Math.abs(d[i] - r) < 8 && Math.abs(d[i + 1] - g2) < 8 && Math.abs(d[i + 2] - b) < 8)) robot++;
      if (d[i] === 0x80 && d[i + 1] === 0x80 && d[i + 2] === 0x80) floor++;
    }
    return { robot, floor, distinct: distinct.size };
  });
  if (pixels.robot < 20 || pixels.floor < 1000 || pixels.distinct < 5) fail(`canvas looks blank: ${JSON.stringify(pixels)}`);
  ok('robots drawn', JSON.stringify(pixels));

  // 3. Play advances the tick counter (page text and debug hook).
  await page.selectOption('#speed', '100');
  await page.click('#play');
  await waitFor(page, () => __roost.tick >= 20 && Number(document.getElementById('tick').textContent) >= 20, null, 'ticks to advance');
  ok('play advances the tick', `tick ${await page.evaluate(() => __roost.tick)}`);

  // 4. Changing rho_I restarts the run: tick back near 0, informed count changes.
  const before = await page.evaluate(() => ({ tick: __roost.tick, informed: __roost.informedCount }));
  if (before.informed !== 0) fail(`expected no informed robots at first, got ${before.informed}`);
  await page.evaluate(() => {
    const el = document.getElementById('informed');
    el.value = '0.5';
    el.dispatchEvent(new Event('input', { bubbles: true }));
    el.dispatchEvent(new Event('change', { bubbles: true }));
  });
  await waitFor(page, ([n, t]) => __roost.informedCount === n / 2 && __roost.tick < Math.min(t, 15), [N, before.tick], 'the restart with rho_I = 0.5');
  ok('rho_I restarts the run', `tick ${before.tick} -> ${await page.evaluate(() => __roost.tick)}, informed 0 -> ${N / 2}`);

  // 5. Dragging a robot moves it.
  await page.click('#play'); // pause
  await waitFor(page, () => !__roost.playing, null, 'pause');
  const p0 = await page.evaluate(() => __roost.robot(0));
  const target = p0.x > 0 ? { x: -2.0, y: 1.2 } : { x: 2.0, y: -1.2 };
  const from = await page.evaluate(([x, y]) => __roost.toClient(x, y), [p0.x, p0.y]);
  const to = await page.evaluate(([x, y]) => __roost.toClient(x, y), [target.x, target.y]);
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(to.x, to.y, { steps: 12 });
  await page.mouse.up();
  await waitFor(page, ([tx, ty]) => {
    const r = __roost.robot(0);
    return __roost.selected === 0 && Math.hypot(r.x - tx, r.y - ty) < 0.3;
  }, [target.x, target.y], 'robot 0 at the drop point');
  const p1 = await page.evaluate(() => __roost.robot(0));
  ok('dragging moves a robot', `(${p0.x.toFixed(2)}, ${p0.y.toFixed(2)}) -> (${p1.x.toFixed(2)}, ${p1.y.toFixed(2)}) m`);

  // 6. Human in the loop: toggle informed, drive with the arrows, release.
  const informedBefore = await page.evaluate(() => __roost.informedCount);
  await page.keyboard.press('i');
  await waitFor(page, (n) => __roost.informedCount === n - 1, informedBefore, 'robot 0 no longer informed');
  await page.click('#play');
  await page.keyboard.down('ArrowUp');
  await waitFor(page, () => __roost.robot(0).driven, null, 'robot 0 tele-operated');
  await page.waitForTimeout(600);
  await page.keyboard.up('ArrowUp');
  const p2 = await page.evaluate(() => __roost.robot(0));
  await page.keyboard.press('Escape');
  await waitFor(page, () => !__roost.robot(0).driven && __roost.selected === -1, null, 'robot 0 released');
  ok('informed toggle, arrow-key drive, release', `informed ${informedBefore} -> ${informedBefore - 1}; driven to (${p2.x.toFixed(2)}, ${p2.y.toFixed(2)})`);

  // 7. Bounds are enforced server-side with a message that names them.
  await page.evaluate(() => __roost.send({ type: 'configure', arena: 1, robots: 30000, informed: 0, profile: 'paper' }));
  await page.evaluate(() => __roost.send({ type: 'nonsense' }));
  await waitFor(page, () => __roost.errors.some((e) => e.includes('20000')) && __roost.errors.some((e) => e.includes('malformed')), null, 'error replies');
  if (await page.evaluate(() => __roost.robots) !== N) fail('an invalid configure changed the run');
  ok('invalid commands answered with errors', JSON.stringify(await page.evaluate(() => __roost.errors)));

  // 8. Screenshot (CI artefact), after some simulated time.
  await page.selectOption('#speed', '0');
  await page.waitForTimeout(1500);
  mkdirSync(outDir, { recursive: true });
  const shot = path.join(outDir, 'viewer.png');
  await page.screenshot({ path: shot });
  ok('screenshot', `${shot}; ${await page.evaluate(() => __roost.perf)}`);

  // 9. Replay: `roost run --record` then `roost view --replay` with its time slider.
  const trj = path.join(outDir, 'e2e-replay.trj');
  const rec = spawnSync(bin, ['run', '--robots', '20', '--ticks', '2000', '--record', trj, '--record-every', '20']);
  if (rec.status !== 0) fail(`roost run --record failed: ${rec.stderr}`);
  const replayUrl = await startServer(['--replay', trj]);
  await page.goto(replayUrl);
  await waitFor(page, () => window.__roost && __roost.robots === 20 && __roost.scenario && __roost.scenario.mode === 'replay', null, 'the replay');
  const sliderMax = await page.evaluate(() => Number(document.getElementById('slider').max));
  if (sliderMax !== 100) fail(`replay slider max ${sliderMax}, expected 100 (101 frames)`);
  await page.evaluate(() => {
    const el = document.getElementById('slider');
    el.value = '50';
    el.dispatchEvent(new Event('input', { bubbles: true }));
  });
  await waitFor(page, () => __roost.tick === 1000, null, 'the slider to seek to tick 1000');
  await page.screenshot({ path: path.join(outDir, 'viewer-replay.png') });
  ok('replay with a time slider', `${replayUrl}, frame 50 = tick 1000`);

  // 10. Four kinds of site: one Phi per kind in the frames, the readout and the chart.
  const four = path.join(outDir, 'e2e-best-of-4.toml');
  writeFileSync(four, 'version = 1\nrobots = 20\n[arena]\npreset = "best-of-4"\n');
  const fourUrl = await startServer(['--scenario', four, '--seed', '3']);
  await page.goto(fourUrl);
  await waitFor(page, () => window.__roost && __roost.robots === 20 && __roost.scenario && __roost.scenario.kinds.length === 4,
    null, 'the best-of-4 scenario');
  await page.evaluate(() => __roost.send({ type: 'speed', ticks_per_second: 0 }));
  await page.click('#play');
  await waitFor(page, () => __roost.tick > 3000 && __roost.phi.length === 4 && __roost.phi.some((p) => p > 0),
    null, 'a resting robot on one of four kinds', 20000);
  const fourState = await page.evaluate(() => ({ phi: __roost.phi, lines: __roost.chartLines,
    readout: document.getElementById('phi-readout').textContent }));
  if (fourState.lines !== 4) fail(`chart has ${fourState.lines} lines, expected 4`);
  for (const name of ['black', 'white', 'k3', 'k4']) {
    if (!fourState.readout.includes(name)) fail(`readout ${JSON.stringify(fourState.readout)} lacks ${name}`);
  }
  await page.screenshot({ path: path.join(outDir, 'viewer-best-of-4.png') });
  ok('four kinds charted', `Phi ${JSON.stringify(fourState.phi.map((p) => +p.toFixed(2)))}; ${fourState.readout.trim()}`);

  if (pageErrors.length) fail(`page errors: ${pageErrors.join(' | ')}`);
  ok('no page errors');
}

main()
  .then(() => { console.log(`e2e viewer: ${steps.length} checks passed`); })
  .catch((e) => { console.error(`FAIL after ${steps.length} checks: ${e.message}`); process.exitCode = 1; })
  .finally(async () => {
    if (browser) await browser.close().catch(() => {});
    if (server) { server.removeAllListeners('exit'); server.kill(); }
  });
