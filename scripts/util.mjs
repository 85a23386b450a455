// Small helpers shared by the scripts in this folder. Node builtins only.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { homedir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');

/** Directory where `cargo install` puts binaries (honours CARGO_HOME). */
export const cargoBin = path.join(process.env.CARGO_HOME || path.join(homedir(), '.cargo'), 'bin');

/** process.env with cargo's bin directory on PATH (so wasm-bindgen and
 * wasm-bindgen-test-runner are found even if the shell has not sourced
 * ~/.cargo/env). */
export function toolEnv(extra = {}) {
  const parts = (process.env.PATH || '').split(path.delimiter).filter(Boolean);
  if (!parts.includes(cargoBin)) parts.unshift(cargoBin);
  return { ...process.env, PATH: parts.join(path.delimiter), ...extra };
}

/** Full path of a tool: cargo's bin dir first, then PATH; null if absent. */
export function findTool(name) {
  const inCargo = path.join(cargoBin, name);
  if (existsSync(inCargo)) return inCargo;
  for (const dir of (process.env.PATH || '').split(path.delimiter).filter(Boolean)) {
    const p = path.join(dir, name);
    if (existsSync(p)) return p;
  }
  return null;
}

/** Run a command, inheriting stdio (output streams live). Resolves on exit
 * code 0, rejects otherwise. */
export function run(cmd, args = [], opts = {}) {
  console.log(`\n$ ${[cmd, ...args].join(' ')}`);
  return new Promise((resolve, reject) => {
    const child = spawn(cmd, args, { cwd: repoRoot, env: toolEnv(), stdio: 'inherit', ...opts });
    child.on('error', (err) => reject(new Error(`${cmd}: ${err.message}`)));
    child.on('exit', (code, signal) => {
      if (code === 0) resolve();
      else reject(new Error(`${[cmd, ...args].join(' ')} failed (${signal ? `signal ${signal}` : `exit code ${code}`})`));
    });
  });
}

/** A `run` for a job that runs beside others: every line of its output is prefixed with
 * `[label] `, so that the jobs' logs can be told apart. */
export function prefixedRun(label) {
  return (cmd, args = [], opts = {}) => {
    console.log(`[${label}] $ ${[cmd, ...args].join(' ')}`);
    return new Promise((resolve, reject) => {
      const child = spawn(cmd, args, { cwd: repoRoot, env: toolEnv(), ...opts, stdio: ['ignore', 'pipe', 'pipe'] });
      for (const [from, to] of [[child.stdout, process.stdout], [child.stderr, process.stderr]]) {
        let rest = '';
        from.setEncoding('utf8');
        from.on('data', (chunk) => {
          const lines = (rest + chunk).split(/\r?\n/);
          rest = lines.pop();
          for (const l of lines) to.write(`[${label}] ${l}\n`);
        });
        from.on('end', () => rest && to.write(`[${label}] ${rest}\n`));
      }
      child.on('error', (err) => reject(new Error(`${cmd}: ${err.message}`)));
      child.on('close', (code, signal) => {
        if (code === 0) resolve();
        else reject(new Error(`[${label}] ${[cmd, ...args].join(' ')} failed (${signal ? `signal ${signal}` : `exit code ${code}`})`));
      });
    });
  };
}

/** Run a command and capture stdout (trimmed); null if it cannot run or fails. */
export function capture(cmd, args = [], opts = {}) {
  const r = spawnSync(cmd, args, { cwd: repoRoot, env: toolEnv(), encoding: 'utf8', ...opts });
  if (r.error || r.status !== 0) return null;
  return r.stdout.trim();
}

/** True when the given module URL is the script node was started with. */
export function isMain(metaUrl) {
  return !!process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(metaUrl);
}
