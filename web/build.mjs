// SPDX-License-Identifier: MIT
// Builds the report page template: bundles src/report.js with three.js, urdf-loader and
// plotly.js from node_modules (esbuild, one IIFE, minified, licence comments kept) and
// inlines it into src/report.html. Usage: node build.mjs OUT.html (run by CMake).
import { build } from 'esbuild';
import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = process.argv[2];
if (!out) {
  console.error('usage: node build.mjs OUT.html');
  process.exit(2);
}
const result = await build({
  entryPoints: [join(here, 'src/report.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: 'es2020',
  legalComments: 'inline',
  write: false,
  logLevel: 'warning',
});
// "</script" inside the code would end the inline script element early.
const js = result.outputFiles[0].text.replace(/<\/script/gi, '<\\/script');
const shell = readFileSync(join(here, 'src/report.html'), 'utf8');
if (!shell.includes('<!--TWINCAL_SCRIPT-->') || !shell.includes('<!--TWINCAL_DATA-->')) {
  console.error('src/report.html: missing the TWINCAL_SCRIPT or TWINCAL_DATA marker');
  process.exit(1);
}
mkdirSync(dirname(out), { recursive: true });
writeFileSync(out, shell.replace('<!--TWINCAL_SCRIPT-->', () => `<script>${js}</script>`));
console.log(`report template: ${out} (${(js.length / 1e6).toFixed(2)} MB of script)`);
