// Opens a .glb in the three.js viewer (viewer/index.html) in headless Chromium and saves a
// screenshot. Everything is served from this folder on 127.0.0.1 (no network).
// usage: node screenshot_gltf.mjs FILE.glb OUT.png [--t SECONDS] [--size WxH] [--yaw DEG]
import http from 'node:http';
import { readFile } from 'node:fs/promises';
import { spawn } from 'node:child_process';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  return i >= 0 ? args.splice(i, 2)[1] : def;
};
const t = opt('--t', null), size = opt('--size', '640x640'), yaw = opt('--yaw', '20');
const [glb, out] = args;
if (!glb || !out) {
  console.error('usage: node screenshot_gltf.mjs FILE.glb OUT.png [--t SECONDS] [--size WxH] [--yaw DEG]');
  process.exit(2);
}
const types = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.glb': 'model/gltf-binary' };
const server = http.createServer(async (req, res) => {
  const url = new URL(req.url, 'http://localhost');
  let file;
  if (url.pathname === '/model.glb') file = path.resolve(glb);
  else if (url.pathname === '/' || url.pathname === '/index.html') file = path.join(here, 'viewer', 'index.html');
  else file = path.join(here, path.normalize(url.pathname));
  if (!file.startsWith(here) && file !== path.resolve(glb)) { res.writeHead(403); res.end(); return; }
  try {
    const body = await readFile(file);
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
    res.end(body);
  } catch {
    res.writeHead(404);
    res.end();
  }
});
server.listen(0, '127.0.0.1', () => {
  const port = server.address().port;
  const query = `?file=/model.glb&yaw=${yaw}&size=${size}` + (t !== null ? `&t=${t}` : '');
  const chromium = process.env.CHROMIUM || 'chromium';
  const child = spawn(chromium, [
    '--headless=new', '--no-sandbox', '--disable-gpu-sandbox', '--use-angle=swiftshader',
    '--enable-unsafe-swiftshader', '--hide-scrollbars', '--no-first-run', '--disable-extensions',
    `--window-size=${size.replace('x', ',')}`, '--virtual-time-budget=20000',
    `--screenshot=${path.resolve(out)}`, `http://127.0.0.1:${port}/${query}`,
  ], { stdio: ['ignore', 'inherit', 'inherit'] });
  child.on('exit', (code) => {
    server.close();
    process.exit(code ?? 1);
  });
});
