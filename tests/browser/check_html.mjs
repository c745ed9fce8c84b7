// Opens an HTML file in headless Chromium (Debian's /usr/bin/chromium, driven by playwright-core
// from scripts/setup_browser.sh) and checks that it renders and that every <img> loaded:
// complete with naturalWidth > 0 and decode() resolving, once the page and every image (lazy ones
// too) have settled. A PNG cut short still shows its top rows and counts as loaded: that is the
// writer's to prevent (core/plot writes to a temporary name and renames).
//
//   node tests/browser/check_html.mjs PAGE.html [--expect-broken=N] [--min-images=N]
//
// Exits 0 when the page renders, has at least --min-images images (default 1) and exactly
// --expect-broken of them (default 0) failed to load; 1 otherwise, naming each broken image; 2
// on a usage error or when the browser cannot be started. --expect-broken=N is how the check's
// own test proves it fails on a broken image.
// Environment: TT_NODE_MODULES (default <repo>/.cache/node/node_modules), TT_CHROMIUM (default
// /usr/bin/chromium).
import { createRequire } from 'node:module';
import { existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');

function usage(message) {
  console.error(`check_html: ${message}\n  usage: node check_html.mjs PAGE.html [--expect-broken=N] [--min-images=N]`);
  process.exit(2);
}

function parse_args(argv) {
  const args = { page: null, expect_broken: 0, min_images: 1 };
  for (const a of argv) {
    const m = a.match(/^--(expect-broken|min-images)=(\d+)$/);
    if (m) args[m[1] === 'expect-broken' ? 'expect_broken' : 'min_images'] = Number(m[2]);
    else if (a.startsWith('--')) usage(`unknown option '${a}' (valid: --expect-broken=N, --min-images=N)`);
    else if (args.page) usage(`one page only, found '${args.page}' and '${a}'`);
    else args.page = a;
  }
  if (!args.page) usage('no page given');
  if (!existsSync(args.page)) usage(`page '${args.page}' does not exist`);
  return args;
}

function load_playwright() {
  const modules = process.env.TT_NODE_MODULES || join(repo, '.cache', 'node', 'node_modules');
  try {
    return createRequire(join(modules, 'noop.js'))('playwright-core');
  } catch (e) {
    console.error(`check_html: cannot load playwright-core from '${modules}' (${e.code || e.message}); ` +
                  'run scripts/setup_browser.sh');
    process.exit(2);
  }
}

// In the page: every image made eager and awaited (load or error, 15 s at most), then each one's
// state; and whether the page rendered at all (a body with a size and some content).
async function inspect(page) {
  return page.evaluate(async () => {
    const images = Array.from(document.images);
    await Promise.all(images.map((img) => {
      img.loading = 'eager';
      if (img.complete) return null;
      return new Promise((done) => {
        img.addEventListener('load', done, { once: true });
        img.addEventListener('error', done, { once: true });
        setTimeout(done, 15000);
      });
    }));
    const decoded = await Promise.all(images.map((img) => img.decode().then(() => true, () => false)));
    const box = document.body ? document.body.getBoundingClientRect() : { width: 0, height: 0 };
    return {
      title: document.title,
      body_width: box.width,
      body_height: box.height,
      text_length: document.body ? document.body.innerText.trim().length : 0,
      images: images.map((img, i) => ({
        index: i,
        alt: img.alt,
        src: img.getAttribute('src') && img.getAttribute('src').length > 80
          ? img.getAttribute('src').slice(0, 77) + '...' : img.getAttribute('src'),
        complete: img.complete,
        natural_width: img.naturalWidth,
        natural_height: img.naturalHeight,
        decoded: decoded[i],
      })),
    };
  });
}

const args = parse_args(process.argv.slice(2));
const { chromium } = load_playwright();
const executable = process.env.TT_CHROMIUM || '/usr/bin/chromium';
let browser;
try {
  browser = await chromium.launch({ executablePath: executable, headless: true,
                                    args: ['--no-sandbox', '--disable-gpu'] });
} catch (e) {
  console.error(`check_html: cannot start Chromium '${executable}': ${e.message}`);
  process.exit(2);
}

const problems = [];
let report;
try {
  const page = await browser.newPage();
  page.on('pageerror', (e) => problems.push(`script error on the page: ${e.message}`));
  const url = pathToFileURL(resolve(args.page)).href;
  await page.goto(url, { waitUntil: 'load', timeout: 60000 });
  report = await inspect(page);
} finally {
  await browser.close();
}

if (!(report.body_width > 0 && report.body_height > 0))
  problems.push(`the page did not render: its body is ${report.body_width} x ${report.body_height} px`);
if (report.text_length === 0 && report.images.length === 0)
  problems.push('the page rendered nothing: no text and no images');
if (report.images.length < args.min_images)
  problems.push(`expected at least ${args.min_images} <img>, found ${report.images.length}`);
const broken = report.images.filter((i) => !(i.complete && i.natural_width > 0 && i.decoded));
for (const b of broken)
  console.log(`check_html: broken image #${b.index} (alt '${b.alt}', src '${b.src}'): ` +
              `complete=${b.complete}, naturalWidth=${b.natural_width}, decode() ${b.decoded ? 'resolved' : 'rejected'}`);
if (broken.length !== args.expect_broken)
  problems.push(`expected ${args.expect_broken} broken image(s), found ${broken.length} of ${report.images.length}`);

const loaded = report.images.filter((i) => i.complete && i.natural_width > 0 && i.decoded);
console.log(`check_html: '${args.page}' (title '${report.title}'): rendered ${report.body_width} x ` +
            `${report.body_height} px, ${loaded.length} of ${report.images.length} images loaded ` +
            `(${loaded.map((i) => `${i.natural_width}x${i.natural_height}`).join(', ')})`);
for (const p of problems) console.error(`check_html: FAILED: ${p}`);
process.exit(problems.length ? 1 : 0);
