// Opens a URL in Debian's Chromium (headless, software GL: SwiftShader) with playwright-core and
// saves a screenshot every few seconds to OUT (overwritten), until DONE_FILE appears or the time
// is up. Usage: node shot.mjs URL OUT SECONDS DONE_FILE
import { openPage } from './browser.mjs';
import { existsSync } from 'node:fs';

const [url, out, seconds, done] = process.argv.slice(2);
const { browser, page } = await openPage();
await page.goto(url, { waitUntil: 'load', timeout: 60000 });
const end = Date.now() + Number(seconds) * 1000;
// Software rendering makes a screenshot slow: a generous timeout, and a failed one is retried.
while (Date.now() < end && !existsSync(done)) {
  await page.waitForTimeout(5000);
  try {
    await page.screenshot({ path: out, timeout: 90000 });
  } catch (e) {
    console.error(`screenshot: ${e.message}`);
  }
}
await browser.close();
