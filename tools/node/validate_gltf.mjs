// Runs the Khronos glTF validator (npm gltf-validator) on each file named on the command
// line. Prints the validator's summary per file; exit 1 if any file has an error, 2 for
// usage, 0 otherwise. `--json` prints the whole report instead.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const args = process.argv.slice(2);
const json = args.includes('--json');
const files = args.filter((a) => a !== '--json');
if (files.length === 0) {
  console.error('usage: node validate_gltf.mjs [--json] FILE.glb ...');
  process.exit(2);
}
let failed = false;
for (const file of files) {
  let report;
  try {
    const data = new Uint8Array(await readFile(file));
    report = await validator.validateBytes(data, {
      uri: path.basename(file),
      maxIssues: 100,
      externalResourceFunction: () => Promise.reject(new Error('external resources are not expected')),
    });
  } catch (e) {
    console.error(`${file}: ${e.message ?? e}`);
    failed = true;
    continue;
  }
  const i = report.issues;
  if (json) {
    console.log(JSON.stringify(report, null, 2));
  } else {
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints`);
    for (const m of i.messages) {
      if (m.severity <= 1) console.log(`  [${m.severity === 0 ? 'error' : 'warning'}] ${m.code} ${m.pointer ?? ''}: ${m.message}`);
    }
  }
  if (i.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
