// What the browser test and the frame-rate benchmark share: a graspd server on loopback
// (free ports, a temporary store with the sample meshes) and Debian's Chromium driven by
// playwright-core (no browser download).
import { execFileSync, spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { chromium } from 'playwright-core';

export const ROOT = resolve(new URL('../..', import.meta.url).pathname);

/**
 * Starts `graspd serve` ($GRASPD_BIN, default target/ci/graspd) with `args`; resolves once it
 * listens. With `tls`, a self-signed certificate for 127.0.0.1 is made with openssl and both
 * listeners serve TLS (the URL is then https).
 */
export async function startServer(args = [], { tls = false } = {}) {
  const bin = process.env.GRASPD_BIN || join(ROOT, 'target/ci/graspd');
  const dir = mkdtempSync(join(tmpdir(), 'graspd-ui-'));
  if (tls) {
    const [cert, key] = [join(dir, 'cert.pem'), join(dir, 'key.pem')];
    execFileSync('openssl', ['req', '-x509', '-newkey', 'rsa:2048', '-nodes', '-keyout', key, '-out', cert, '-days', '1', '-subj', '/CN=127.0.0.1', '-addext', 'subjectAltName=IP:127.0.0.1'], { stdio: 'ignore' });
    args = [...args, '--tls-cert', cert, '--tls-key', key];
  }
  const child = spawn(bin, ['serve', '--grpc-addr', '127.0.0.1:0', '--http-addr', '127.0.0.1:0', '--store', join(dir, 'data'), ...args], { cwd: ROOT, stdio: ['ignore', 'pipe', 'pipe'] });
  let err = '';
  child.stderr.on('data', (d) => { err += d; });
  const http = await new Promise((ok, fail) => {
    let out = '';
    const timer = setTimeout(() => fail(new Error(`graspd did not start in 30 s:\n${err}`)), 30000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/graspd listening: grpc=\S+ http=(\S+)/);
      if (m) { clearTimeout(timer); ok(m[1]); }
    });
    child.on('exit', (code) => { clearTimeout(timer); fail(new Error(`graspd exited (${code}):\n${err}`)); });
  });
  return {
    url: `${tls ? 'https' : 'http'}://${http}`,
    dir,
    async stop() {
      const exited = new Promise((ok) => child.on('exit', ok));
      child.kill('SIGTERM');
      await exited;
      rmSync(dir, { recursive: true, force: true });
    },
  };
}

/** Debian's Chromium ($CHROMIUM, default /usr/bin/chromium), headless, with software WebGL. */
export async function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync',
    ],
  });
}
