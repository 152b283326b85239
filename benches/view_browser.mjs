// Opens a viewer page in headless Chromium through playwright-core (benches/view.sh installs
// it) and prints, as one JSON line: the milliseconds from navigation to the page's first draw
// (its `ready_ms`) and to the load event, then a playback of SECONDS at speed 1: the frames
// the clock advanced, the frames drawn, the draws per second against the take's frame rate, the
// draws' durations, and the draws whose picture was not decoded yet. Real time, not virtual.
//
// node benches/view_browser.mjs PAGE.html [SECONDS] [CHROMIUM]
import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';

const [page_path, seconds = '5', executable = '/usr/bin/chromium'] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: executable,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
const consoleLines = [];
page.on('console', (m) => consoleLines.push(m.type() + ': ' + m.text()));
const requests = [];
page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) requests.push(r.url()); });
await page.goto(pathToFileURL(page_path).href + '#report', { waitUntil: 'load' });
const opened = await page.evaluate(() => ({ ready_ms: window.vkView.state.ready, load_ms: performance.getEntriesByType('navigation')[0].loadEventEnd, fps: JSON.parse(document.getElementById('data').textContent).fps }));
const before = await page.evaluate(() => ({ draws: window.vkView.state.draws.length }));
await page.evaluate(() => { window.vkView.state.draws.length = 0; window.vkView.state.missed = 0; window.vkView.setPlaying(true); });
await page.waitForTimeout(Number(seconds) * 1000);
const played = await page.evaluate(() => { const s = window.vkView.state; s.playing = false; return { played: s.played, draws: s.draws.slice(), missed: s.missed }; });
const sorted = played.draws.slice().sort((a, b) => a - b);
const q = (p) => sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))];
console.log(JSON.stringify({
  page: page_path,
  ready_ms: opened.ready_ms,
  load_ms: opened.load_ms,
  fps: opened.fps,
  seconds: Number(seconds),
  frames_advanced: played.played,
  frames_drawn: played.draws.length,
  draws_per_s: played.draws.length / Number(seconds),
  draw_ms_p50: q(0.5),
  draw_ms_p95: q(0.95),
  draw_ms_max: sorted[sorted.length - 1],
  pictures_not_ready: played.missed,
  first_draws: before.draws,
  console: consoleLines,
  requests,
}));
await browser.close();
