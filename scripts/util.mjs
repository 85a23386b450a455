// Small helpers shared by the scripts in this folder. Node builtins only.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { homedir, setPriority } from 'node:os';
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

/** Sets the niceness of `pid`, every process below it and each of their threads (Linux: through
 * /proc; on Linux a niceness belongs to a thread, and a child takes its spawning thread's).
 * Returns how many threads were set; failures (a lower niceness needs root elsewhere, a process
 * gone meanwhile) are skipped. Elsewhere, `pid` alone. */
export function reniceTree(pid, niceness) {
  if (!existsSync('/proc/self/task')) {
    try {
      setPriority(pid, niceness);
      return 1;
    } catch {
      return 0;
    }
  }
  const children = new Map();
  for (const name of readdirSync('/proc')) {
    if (!/^\d+$/.test(name)) continue;
    try {
      // "pid (comm) state ppid ...": comm may hold spaces and parentheses, so read after the last ')'.
      const stat = readFileSync(`/proc/${name}/stat`, 'utf8');
      const ppid = Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]);
      if (!children.has(ppid)) children.set(ppid, []);
      children.get(ppid).push(Number(name));
    } catch {
      // gone meanwhile
    }
  }
  let set = 0;
  for (const todo = [pid]; todo.length > 0;) {
    const p = todo.pop();
    todo.push(...(children.get(p) ?? []));
    let tids = [p];
    try {
      tids = readdirSync(`/proc/${p}/task`).map(Number);
    } catch {
      // gone meanwhile
    }
    for (const tid of tids) {
      try {
        setPriority(tid, niceness);
        set += 1;
      } catch {
        // not allowed, or gone
      }
    }
  }
  return set;
}

/** A `run` for a job that runs beside others: every line of its output is prefixed with
 * `[label] `, so that the jobs' logs can be told apart. `opts.niceness` starts the command at
 * that niceness (its children inherit it); `opts.onSpawn(child)` is called with the process
 * (for [`reniceTree`] later). */
export function prefixedRun(label) {
  return (cmd, args = [], { niceness, onSpawn, ...opts } = {}) => {
    console.log(`[${label}] $ ${[cmd, ...args].join(' ')}${niceness ? ` (niceness ${niceness})` : ''}`);
    return new Promise((resolve, reject) => {
      // Through nice(1) where there is one, so that the niceness is there before the command
      // starts anything (setting it after the spawn races the command's first children).
      const viaNice = niceness && process.platform !== 'win32' && findTool('nice');
      const [c, a] = viaNice ? [viaNice, ['-n', String(niceness), cmd, ...args]] : [cmd, args];
      const child = spawn(c, a, { cwd: repoRoot, env: toolEnv(), ...opts, stdio: ['ignore', 'pipe', 'pipe'] });
      if (niceness && !viaNice && child.pid) reniceTree(child.pid, niceness);
      onSpawn?.(child);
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
