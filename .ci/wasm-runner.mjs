// Cargo runner for wasm32-wasip1 test binaries on Node 20 (`node:wasi`, preview1).
//
//   CARGO_TARGET_WASM32_WASIP1_RUNNER="node --no-warnings $PWD/.ci/wasm-runner.mjs"
//   (.ci/wasm sets it to .ci/wasm-run, which calls this and retries up to twice on a Node crash)
//
// Cargo calls it as `runner <binary.wasm> <libtest args…>` from the package root.
// - argv: the .wasm path as argv[0], then libtest's arguments (--nocapture, filters…).
// - env: the whole environment, so PROPTEST_CASES, PROPTEST_DISABLE_FAILURE_PERSISTENCE,
//   RUST_BACKTRACE… reach the harness.
// - preopens: the current directory as ".", so relative paths (proptest's regression
//   files next to the test sources) resolve as they do natively.
// - exit status: the guest's own exit code (libtest exits 101 when a test fails). wasm
//   tests are panic=abort, so a panicking test traps (`unreachable`) instead of
//   returning; a trap or any other host error is reported and exits 134 (as SIGABRT
//   would natively). Either way a failure is never a zero exit.

import { readFile } from 'node:fs/promises';
import process from 'node:process';
import { WASI } from 'node:wasi';

const [wasmPath, ...args] = process.argv.slice(2);
if (!wasmPath) {
  process.stderr.write('usage: wasm-runner.mjs <module.wasm> [args...]\n');
  process.exit(2);
}

let code;
try {
  const wasi = new WASI({
    version: 'preview1',
    args: [wasmPath, ...args],
    env: process.env,
    preopens: { '.': process.cwd() },
    returnOnExit: true,
  });
  const module = await WebAssembly.compile(await readFile(wasmPath));
  const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
  code = wasi.start(instance);
} catch (e) {
  process.stderr.write(`wasm-runner: ${wasmPath} aborted: ${e?.stack ?? e}\n`);
  code = 134;
}
process.exitCode = typeof code === 'number' ? code : 134;
