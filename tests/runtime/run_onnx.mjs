// Runs an ONNX model in ONNX Runtime (npm onnxruntime-node, CPU, one thread) on raw inputs: each
// INPUT file holds the model's single input as little-endian float32 values (its shape read from
// the model), and the model's single output is written to OUTPUT the same way. Prints
// "output NAME DIMS" (DIMS comma-separated) for each pair. How the tests check our ONNX export
// against a reference forward, and how any frame saved by `infer --save-input` can be fed to it.
//
//   node tests/runtime/run_onnx.mjs MODEL.onnx INPUT.f32 OUTPUT.f32 [INPUT2.f32 OUTPUT2.f32 ...]
//
// Exits 0 on success; 1 when the model cannot be loaded or run, or an input has the wrong size;
// 2 on a usage error or when onnxruntime-node is missing (run scripts/setup_onnxruntime.sh).
// Environment: TT_ONNXRUNTIME_MODULES (default <repo>/.cache/node/onnxruntime/node_modules).
import { createRequire } from 'node:module';
import { existsSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const usage_line = 'usage: node run_onnx.mjs MODEL.onnx INPUT.f32 OUTPUT.f32 [INPUT2.f32 OUTPUT2.f32 ...]';

function fail(code, message) {
  console.error(`run_onnx: ${message}`);
  process.exit(code);
}

function load_onnxruntime() {
  const modules = process.env.TT_ONNXRUNTIME_MODULES ||
                  join(repo, '.cache', 'node', 'onnxruntime', 'node_modules');
  try {
    return createRequire(join(modules, 'noop.js'))('onnxruntime-node');
  } catch (e) {
    fail(2, `cannot load onnxruntime-node from '${modules}' (${e.code || e.message}); ` +
            'run scripts/setup_onnxruntime.sh');
  }
}

const args = process.argv.slice(2);
if (args.length < 3 || args.length % 2 !== 1) fail(2, `expected a model and input/output pairs\n  ${usage_line}`);
const [model_path, ...pairs] = args;
if (!existsSync(model_path)) fail(2, `model '${model_path}' does not exist`);

const ort = load_onnxruntime();
let session;
try {
  session = await ort.InferenceSession.create(model_path, {
    executionProviders: ['cpu'], intraOpNumThreads: 1, interOpNumThreads: 1,
  });
} catch (e) {
  fail(1, `ONNX Runtime cannot load '${model_path}': ${e.message}`);
}
if (session.inputNames.length !== 1 || session.outputNames.length !== 1)
  fail(1, `'${model_path}' has inputs [${session.inputNames}] and outputs [${session.outputNames}], expected one of each`);
const input = session.inputMetadata[0];
if (!input.isTensor || input.type !== 'float32' || !input.shape.every((d) => typeof d === 'number'))
  fail(1, `'${model_path}' input '${input.name}' is not a float32 tensor of fixed shape`);
const numel = input.shape.reduce((a, b) => a * b, 1);

for (let k = 0; k < pairs.length; k += 2) {
  const [in_path, out_path] = [pairs[k], pairs[k + 1]];
  if (!existsSync(in_path)) fail(2, `input '${in_path}' does not exist`);
  const bytes = readFileSync(in_path);
  if (bytes.length !== numel * 4)
    fail(1, `input '${in_path}' has ${bytes.length} bytes, expected ${numel * 4} (float32 [${input.shape}])`);
  // Copied into its own buffer: a Buffer's bytes may start at an offset not a multiple of 4.
  const values = new Float32Array(numel);
  new Uint8Array(values.buffer).set(bytes);
  let results;
  try {
    results = await session.run({ [input.name]: new ort.Tensor('float32', values, input.shape) });
  } catch (e) {
    fail(1, `ONNX Runtime failed on '${in_path}': ${e.message}`);
  }
  const name = session.outputNames[0];
  const out = results[name];
  if (out.type !== 'float32') fail(1, `output '${name}' is ${out.type}, expected float32`);
  writeFileSync(out_path, Buffer.from(out.data.buffer, out.data.byteOffset, out.data.byteLength));
  console.log(`output ${name} ${out.dims.join(',')}`);
}
