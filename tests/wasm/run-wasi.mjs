// Runs a WASI build of `arena` under Node: `node run-wasi.mjs ARENA.wasm REPO_ROOT -- ARGS...`.
// The repository root is visible to the program as `/repo`, which is also its working directory
// for relative paths; stdout and stderr pass straight through.
import { readFile } from 'node:fs/promises';
import { WASI } from 'node:wasi';
import process from 'node:process';

const [wasmPath, repoRoot, separator, ...args] = process.argv.slice(2);
if (!wasmPath || !repoRoot || separator !== '--') {
  console.error('usage: node run-wasi.mjs ARENA.wasm REPO_ROOT -- ARGS...');
  process.exit(2);
}
const wasi = new WASI({
  version: 'preview1',
  args: ['arena', ...args],
  env: { PWD: '/repo' },
  preopens: { '/repo': repoRoot, '.': repoRoot },
  returnOnExit: true,
});
const module = await WebAssembly.compile(await readFile(wasmPath));
const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
const code = wasi.start(instance);
process.exitCode = code;
