// Opens the web viewer's URL in Debian's Chromium (headless, software GL: SwiftShader) with
// playwright-core and takes a screenshot at each of the given moments, T0 + OFFSET seconds
// (T0 in seconds since 1970, the moment the served run started), and two more right after it
// (for the reading: one of them may not OCR cleanly), writing OUTDIR/at-OFFSET-K.png and a line
// of JSON per shot to OUTDIR/shots.jsonl: the offset and the wall clock when the screenshot was
// asked for and when it was done. Usage: node latency.mjs URL OUTDIR T0 OFFSET...
import { openPage } from './browser.mjs';
import { appendFileSync } from 'node:fs';

const [url, outdir, t0, ...offsets] = process.argv.slice(2);
const { browser, page } = await openPage();
await page.goto(url, { waitUntil: 'load', timeout: 60000 });
// A clock drawn into every frame the page paints, beside the timeline's label, so that a
// screenshot says when the frame it holds was drawn: the viewer's label and the wall clock of
// one and the same frame. In a sans-serif face: tesseract read the dotted zero of the bold
// monospace one as a 6 (all three shots at 180 s of one CI run; 6 of 40 clocks rendered by
// imagemagick in DejaVu Sans Mono Bold, none of 40 in DejaVu Sans Bold).
await page.evaluate(() => {
  const c = document.createElement('div');
  c.id = 'wall-clock';
  c.style.cssText = 'position:fixed;left:480px;top:748px;z-index:99999;background:#fff;' +
    'color:#000;font:bold 22px sans-serif;padding:2px 6px;pointer-events:none';
  document.body.appendChild(c);
  const tick = () => {
    c.textContent = (Date.now() / 1000).toFixed(2);
    requestAnimationFrame(tick);
  };
  tick();
});
for (const off of offsets) {
  const at = (Number(t0) + Number(off)) * 1000;
  if (Date.now() < at) await page.waitForTimeout(at - Date.now());
  for (const k of [1, 2, 3]) {
    const start = Date.now() / 1000;
    const file = `${outdir}/at-${off}-${k}.png`;
    try {
      await page.screenshot({ path: file, timeout: 90000, clip: { x: 0, y: 740, width: 700, height: 50 } });
    } catch (e) {
      console.error(`screenshot ${k} at ${off} s: ${e.message}`);
      continue;
    }
    const end = Date.now() / 1000;
    appendFileSync(`${outdir}/shots.jsonl`, JSON.stringify({ offset: Number(off), start, end, file }) + '\n');
  }
}
await browser.close();
