// Measures `roost view` with a large swarm in headless chromium: frames per
// second received and drawn, frame size, ticks per second, redraw cost
// while zooming. Not part of CI (timings); run by hand:
//   node tests/e2e/perf.mjs [robots]
import { spawn } from 'node:child_process';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const bin = process.env.ROOST_BIN || path.join(root, 'target/ci/roost');
const n = Number(process.argv[2] || 10000);
const server = spawn(bin, ['view', '--robots', String(n), '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve) => {
  let buf = '';
  server.stdout.on('data', (d) => { buf += d; const m = buf.match(/^roost view: (\S+)\n/); if (m) resolve(m[1]); });
});
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-quic',
    '--no-first-run', '--disable-component-update', '--disable-sync'] });
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 760 } });
  await page.goto(url);
  await page.waitForFunction((k) => window.__roost && __roost.robots === k, n, { timeout: 30000 });
  const measure = async (label, ms) => {
    const a = await page.evaluate(() => ({ f: __roost.framesReceived, t: __roost.tick, now: performance.now() }));
    await page.waitForTimeout(ms);
    const b = await page.evaluate(() => ({ f: __roost.framesReceived, t: __roost.tick, now: performance.now(),
      bytes: __roost.frameBytes, drawMs: __roost.drawMs }));
    const dt = (b.now - a.now) / 1000;
    console.log(`${label}: ${((b.f - a.f) / dt).toFixed(1)} frames/s, ${((b.t - a.t) / dt).toFixed(0)} ticks/s, ` +
      `${b.bytes} bytes/frame, redraw ${b.drawMs.toFixed(1)} ms`);
  };
  await page.click('#play');
  await measure(`N=${n} real time`, 3000);
  await page.selectOption('#speed', '0');
  await measure(`N=${n} as fast as possible`, 3000);
  // Zoom in and out with the wheel while playing.
  const box = await page.locator('#arena').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  const t0 = Date.now();
  for (let i = 0; i < 20; i++) { await page.mouse.wheel(0, -120); await page.waitForTimeout(16); }
  for (let i = 0; i < 20; i++) { await page.mouse.wheel(0, 120); await page.waitForTimeout(16); }
  console.log(`40 wheel steps in ${Date.now() - t0} ms; redraw ${(await page.evaluate(() => __roost.drawMs)).toFixed(1)} ms`);
  await page.screenshot({ path: path.join(root, `target/e2e/viewer-${n}.png`) });
} finally {
  await browser.close();
  server.kill();
}
