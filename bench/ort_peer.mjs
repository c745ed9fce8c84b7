// bench/infer's ONNX Runtime peer: single-frame latency of our exported ONNX model
// (runtime/onnx_export.h) in ONNX Runtime (npm onnxruntime-node, CPU execution provider), with
// every graph optimization on and `--threads` intra-op threads (one inter-op thread, sequential
// execution), one frame at a time on the same input as the other runtimes of the bench.
//
//   node bench/ort_peer.mjs MODEL.onnx INPUT.f32 --threads 1 --frames 200 --warmup 20
//       INPUT.f32: the model's input as raw little-endian float32. Prints
//         ort 1.30.0 threads 1 frames 200 median_ms 10.400 p99_ms 11.200
//   node bench/ort_peer.mjs check
//       exits 0 when onnxruntime-node loads (the bench asks before it starts).
//
// Exits 1 when the model cannot be loaded or run; 2 on a usage error or when onnxruntime-node is
// missing (scripts/setup_onnxruntime.sh installs it). Environment: TT_ONNXRUNTIME_MODULES (default
// <repo>/.cache/node/onnxruntime/node_modules), as tests/runtime/run_onnx.mjs.
import { createRequire } from 'node:module';
import { existsSync, readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const usage_line = 'usage: node ort_peer.mjs MODEL.onnx INPUT.f32 [--threads N] [--frames N] [--warmup N] | check';

function fail(code, message) {
  console.error(`ort_peer: ${message}`);
  process.exit(code);
}

function load_onnxruntime() {
  const modules = process.env.TT_ONNXRUNTIME_MODULES ||
                  join(repo, '.cache', 'node', 'onnxruntime', 'node_modules');
  const require = createRequire(join(modules, 'noop.js'));
  try {
    return { ort: require('onnxruntime-node'), version: require('onnxruntime-node/package.json').version };
  } catch (e) {
    fail(2, `cannot load onnxruntime-node from '${modules}' (${e.code || e.message}); ` +
            'run scripts/setup_onnxruntime.sh (or set TT_ONNXRUNTIME_MODULES)');
  }
}

const args = process.argv.slice(2);
if (args.length === 1 && args[0] === 'check') {
  load_onnxruntime();
  process.exit(0);
}
const positional = [];
const options = { threads: 1, frames: 200, warmup: 20 };
for (let i = 0; i < args.length; ++i) {
  const key = args[i].startsWith('--') ? args[i].slice(2) : null;
  if (key === null) {
    positional.push(args[i]);
    continue;
  }
  if (!(key in options)) fail(2, `unknown option '${args[i]}'\n  ${usage_line}`);
  const value = Number(args[++i]);
  if (!Number.isInteger(value) || value < (key === 'warmup' ? 0 : 1))
    fail(2, `${args[i - 1]} needs a positive integer, got '${args[i]}'`);
  options[key] = value;
}
if (positional.length !== 2) fail(2, `expected a model and an input\n  ${usage_line}`);
const [model_path, input_path] = positional;
for (const p of positional) if (!existsSync(p)) fail(2, `'${p}' does not exist`);

const { ort, version } = load_onnxruntime();
let session;
try {
  session = await ort.InferenceSession.create(model_path, {
    executionProviders: ['cpu'], intraOpNumThreads: options.threads, interOpNumThreads: 1,
    graphOptimizationLevel: 'all', executionMode: 'sequential',
  });
} catch (e) {
  fail(1, `ONNX Runtime cannot load '${model_path}': ${e.message}`);
}
const input = session.inputMetadata[0];
const numel = input.shape.reduce((a, b) => a * b, 1);
const bytes = readFileSync(input_path);
if (bytes.length !== numel * 4)
  fail(1, `input '${input_path}' has ${bytes.length} bytes, expected ${numel * 4} (float32 [${input.shape}])`);
const values = new Float32Array(numel);
new Uint8Array(values.buffer).set(bytes);
const feeds = { [input.name]: new ort.Tensor('float32', values, input.shape) };

const times_ms = [];
let out;
try {
  for (let f = 0; f < options.warmup + options.frames; ++f) {
    const t0 = process.hrtime.bigint();
    out = await session.run(feeds);
    const t1 = process.hrtime.bigint();
    if (f >= options.warmup) times_ms.push(Number(t1 - t0) / 1e6);
  }
} catch (e) {
  fail(1, `ONNX Runtime failed on '${input_path}': ${e.message}`);
}
if (!out[session.outputNames[0]].data.every(Number.isFinite)) fail(1, 'the joints are not finite');
times_ms.sort((a, b) => a - b);
const n = times_ms.length;
const median = times_ms[Math.floor(n / 2)];
const p99 = times_ms[Math.min(n - 1, Math.max(0, Math.ceil(0.99 * n) - 1))];  // nearest rank
console.log(`ort ${version} threads ${options.threads} frames ${n} median_ms ${median.toFixed(3)} ` +
            `p99_ms ${p99.toFixed(3)}`);
