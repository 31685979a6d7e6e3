// Headless Chromium loads the headset page from the gateway, waits for the drone and the voxels,
// takes a screenshot, and drags the interaction cube with the mouse.
//   node browser.mjs <port> <namespace> <screenshot.png> [token]
import { chromium } from 'playwright-core';

const [port, ns, shot, token] = process.argv.slice(2);
const fail = (why) => { console.error(`browser: ${why}`); process.exit(1); };
setTimeout(() => fail('timed out'), 60000);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless=new', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
page.on('pageerror', (e) => console.error(`page error: ${e.message}`));
// The page reads the token from its own URL and passes it on to the WebSocket, encoded.
await page.goto(`http://127.0.0.1:${port}/?ns=${encodeURIComponent(ns)}${token ? '&token=' + encodeURIComponent(token) : ''}`);
await page.waitForFunction(() => window.mri && window.mri.status.connected && window.mri.status.odometry > 5 &&
                                 window.mri.status.voxels > 0, null, { timeout: 30000 });
await page.waitForTimeout(500);
await page.screenshot({ path: shot });
const s = await page.evaluate(() => window.mri.status);
console.log(`page connected odometry=${s.odometry} voxels=${s.voxels}`);
// Drag the cube 120 px to the right.
const c = await page.evaluate(() => window.mri.cubeScreenPosition());
await page.mouse.move(c.x, c.y);
await page.mouse.down();
for (let i = 1; i <= 20; ++i) { await page.mouse.move(c.x + 6 * i, c.y); await page.waitForTimeout(30); }
await page.waitForTimeout(800);
const during = await page.evaluate(() => window.mri.status.force);
console.log(`dragged force=${during.map((v) => v.toFixed(2)).join(',')}`);
await page.mouse.up();
await browser.close();
process.exit(0);
