// The report in a real browser: Debian's chromium driven by Playwright (playwright-core, pinned
// in package.json / package-lock.json, installed into the build tree by crosslight.sh).
//
//   node report_test.mjs REPORT_DIR WIDE_HTML ARTIFACT_DIR
//
// REPORT_DIR: a report `crosslight validate` wrote from tests/browser/scenes (a failing
// comparison, an n.a. cell, a study figure). WIDE_HTML: a page with the calibration table of a
// full run (13 columns, the longest names and reasons; tests/browser/wide_report.cpp). Screenshots
// of the failing comparison go to ARTIFACT_DIR. After the checks pass, the self-test runs the
// filter and flip checks again on copies of the page with their script removed: they must fail,
// or the checks prove nothing. Exit 0 all pass, 1 a check failed (each failure is printed).

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import path from 'node:path';

const [reportDir, wideHtml, artifacts] = process.argv.slice(2);
if (!reportDir || !wideHtml || !artifacts) {
  console.error('usage: node report_test.mjs REPORT_DIR WIDE_HTML ARTIFACT_DIR');
  process.exit(2);
}
fs.mkdirSync(artifacts, { recursive: true });
const chromiumPath = process.env.CL_CHROMIUM || '/usr/bin/chromium';
// The width: the calibration table must not scroll on a 1400 px wide window.
const viewport = { width: 1400, height: 900 };

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
  return ok;
}

/// Opens a page and collects console errors and uncaught exceptions while it loads.
async function open(browser, file) {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto('file://' + path.resolve(file), { waitUntil: 'load' });
  return { page, errors };
}

/// Hovering a test image shows the reference in its place; leaving shows the test again.
async function flipWorks(page) {
  const img = page.locator('.card[data-verdict="fail"] img[data-flip]').first();
  if ((await img.count()) === 0) return false;
  const before = await img.getAttribute('src');
  const ref = await img.getAttribute('data-flip');
  await img.hover();
  const during = await img.evaluate((e) => e.getAttribute('src'));
  await page.mouse.move(0, 0);
  const after = await img.evaluate((e) => e.getAttribute('src'));
  return during.endsWith(ref) && !during.endsWith(before) && after.endsWith(before);
}

/// Unticking "pass" hides every pass row and card and nothing else; ticking shows them again.
async function filterWorks(page) {
  const box = page.locator('.filter input[data-verdict="pass"]');
  if ((await box.count()) !== 1) return false;
  const visible = (sel) => page.locator(sel).evaluateAll((els) =>
    els.filter((e) => e.getClientRects().length > 0).length);
  const passRows = await visible('#comparison-table tr[data-verdict="pass"]');
  const failRows = await visible('#comparison-table tr[data-verdict="fail"]');
  if (passRows === 0 || failRows === 0) return false;
  await box.uncheck();
  const hidden = (await visible('[data-verdict="pass"]:not(input)')) === 0 &&
                 (await visible('#comparison-table tr[data-verdict="fail"]')) === failRows;
  await box.check();
  return hidden && (await visible('#comparison-table tr[data-verdict="pass"]')) === passRows;
}

async function checkReport(browser) {
  const { page, errors } = await open(browser, path.join(reportDir, 'index.html'));
  check(errors.length === 0, `report loads with no console errors (${errors.join(' | ')})`);

  const card = page.locator('.card[data-verdict="fail"]').first();
  if (check((await card.count()) === 1, 'a failing comparison has a card (data-verdict=fail)'))
    await checkCard(page, card);
  else
    check(false, 'flip, zoom and heatmaps: no failing card to look at');

  const plots = await page.locator('svg').evaluateAll((els) =>
    els.filter((e) => e.closest('.study, figure, section') && !e.classList.contains('spark') &&
                      e.getBoundingClientRect().width > 100 &&
                      e.querySelectorAll('path, polyline, circle, line').length > 2).length);
  check(plots > 0, `a study plot renders (${plots} plot(s))`);

  check(await filterWorks(page), 'the verdict filter hides pass rows and cards and shows them again');
  await naCompact(page, 'report');
  await page.close();
}

/// The failing comparison's card: screenshots, flip, zoom, heatmaps.
async function checkCard(page, card) {
  await card.scrollIntoViewIfNeeded();
  await card.screenshot({ path: path.join(artifacts, 'failing-comparison.png') });

  check(await flipWorks(page), 'hover flips the test image to the reference and back');

  const img = card.locator('img[data-flip]');
  const w0 = (await img.boundingBox()).width;
  await img.click();
  const w1 = (await img.boundingBox()).width;
  await card.screenshot({ path: path.join(artifacts, 'failing-comparison-zoomed.png') });
  await img.click();
  check(w1 > 2 * w0, `click zooms the image (${w0} -> ${w1} px)`);

  const heat = await card.locator('img[alt="abs diff"], img[alt="FLIP"]').evaluateAll((els) =>
    els.map((e) => e.complete && e.naturalWidth > 0));
  check(heat.length === 2 && heat.every(Boolean), `diff and FLIP heatmaps load (${heat})`);
}

/// n.a. cells show a short label; the whole reason is in the title and behind a click.
async function naCompact(page, which) {
  const na = page.locator('details.why');
  const n = await na.count();
  check(n > 0, `${which}: has compact n.a. reasons (${n})`);
  const tall = await na.evaluateAll((els) =>
    els.filter((e) => !e.open && e.getBoundingClientRect().height > 24).length);
  check(tall === 0, `${which}: closed n.a. reasons are one line (${tall} taller)`);
  if (n === 0) return;
  const first = na.first();
  const title = await first.getAttribute('title');
  check(title && title.length > 0, `${which}: the full reason is the title`);
  await first.locator('summary').click();
  const text = await first.innerText();
  check(text.includes(title.slice(0, 20)), `${which}: a click shows the full reason`);
}

/// The tables of the Calibration section (by its heading, not a class: the check must also run
/// on a page from before the fix), with their right edges and the comparisons they link to.
async function calibrationTables(page) {
  return page.evaluate(() => {
    const h2 = [...document.querySelectorAll('h2')].find((e) => e.textContent === 'Calibration');
    const tables = [];
    for (let e = h2 && h2.nextElementSibling; e && e.tagName !== 'H2'; e = e.nextElementSibling)
      if (e.tagName === 'TABLE') tables.push(e);
    return tables.map((t) => ({
      right: t.getBoundingClientRect().right,
      links: [...t.querySelectorAll('a[href^="#c-"]')].map((a) => a.getAttribute('href').slice(1)),
    }));
  });
}

async function checkWide(browser) {
  const { page, errors } = await open(browser, wideHtml);
  check(errors.length === 0, `wide calibration page loads with no console errors (${errors})`);
  const tables = await calibrationTables(page);
  const scroll = await page.evaluate(() => document.documentElement.scrollWidth);
  await page.screenshot({ path: path.join(artifacts, 'calibration.png'), clip: { x: 0, y: 0, width: viewport.width, height: viewport.height } });
  const widest = Math.max(0, ...tables.map((t) => t.right));
  check(tables.length > 0 && widest <= viewport.width && scroll <= viewport.width,
        `calibration tables fit ${viewport.width} px (right edge ${widest}, page ${scroll})`);
  // Without losing information: every comparison of the page (its card) is linked from them.
  const cards = await page.locator('.card').evaluateAll((els) => els.map((e) => e.id));
  const linked = new Set(tables.flatMap((t) => t.links));
  const missing = cards.filter((id) => !linked.has(id));
  check(cards.length >= 25 && missing.length === 0,
        `calibration tables link all ${cards.length} comparisons (missing: ${missing.join(', ')})`);
  await naCompact(page, 'wide page');
  await page.close();
}

/// The checks must be able to fail: the same page with the filter's or the flip's script
/// removed must fail the filter or the flip check.
async function selfTest(browser) {
  const html = fs.readFileSync(path.join(reportDir, 'index.html'), 'utf8');
  const cut = (startMarker) => {
    const a = html.indexOf(startMarker);
    const b = html.indexOf('});\n});', a);
    if (a < 0 || b < 0) return null;
    return html.slice(0, a) + html.slice(b + '});\n});'.length);
  };
  for (const [name, marker, run] of [
    ['filter', "document.querySelectorAll('.filter input[data-verdict]')", filterWorks],
    ['flip', "document.querySelectorAll('img[data-flip]')", flipWorks],
  ]) {
    const broken = cut(marker);
    if (!check(broken !== null, `self-test: the ${name} script is in the page`)) continue;
    // Beside the original, so the relative image paths still resolve.
    const file = path.join(reportDir, `.selftest-no-${name}.html`);
    fs.writeFileSync(file, broken);
    const { page } = await open(browser, file);
    check(!(await run(page)), `self-test: the ${name} check fails without the ${name} script`);
    await page.close();
    fs.unlinkSync(file);
  }
}

const browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox'] });
try {
  await checkReport(browser);
  await checkWide(browser);
  await selfTest(browser);
} finally {
  await browser.close();
}
console.log(failures.length ? `${failures.length} check(s) failed` : 'all browser checks pass');
process.exit(failures.length ? 1 : 0);
