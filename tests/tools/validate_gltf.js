#!/usr/bin/env node
// Runs the Khronos glTF validator (npm package gltf-validator) on one .gltf/.glb and prints its
// JSON report on stdout: report.issues has numErrors, numWarnings, numInfos, numHints and the
// messages. External resources (a .gltf's .bin and images) are read relative to the file.
//
//   node tests/tools/validate_gltf.js FILE [NODE_MODULES_DIR]
//
// The package is found through NODE_MODULES_DIR, else KILN_GLTF_VALIDATOR (a node_modules
// directory, or the gltf-validator package directory itself), else node's own resolution.
// Exit 0 when the report was printed (whatever it says), 2 on a usage or I/O error, 3 when the
// package cannot be found.
'use strict';
const fs = require('fs');
const path = require('path');

function load_validator(dir) {
  const candidates = [];
  for (const d of [dir, process.env.KILN_GLTF_VALIDATOR]) {
    if (!d) continue;
    candidates.push(path.resolve(d));
    candidates.push(path.resolve(d, 'gltf-validator'));
    candidates.push(path.resolve(d, 'node_modules', 'gltf-validator'));
  }
  candidates.push('gltf-validator');
  for (const c of candidates) {
    try {
      return require(c);
    } catch (e) {
      if (e.code !== 'MODULE_NOT_FOUND') throw e;
    }
  }
  return null;
}

async function main() {
  const file = process.argv[2];
  if (!file) {
    process.stderr.write('usage: validate_gltf.js FILE [NODE_MODULES_DIR]\n');
    return 2;
  }
  const validator = load_validator(process.argv[3]);
  if (!validator) {
    process.stderr.write('gltf-validator not found (npm install gltf-validator, then set KILN_GLTF_VALIDATOR to its node_modules)\n');
    return 3;
  }
  let bytes;
  try {
    bytes = new Uint8Array(fs.readFileSync(file));
  } catch (e) {
    process.stderr.write(file + ': ' + e.message + '\n');
    return 2;
  }
  const dir = path.dirname(path.resolve(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(dir, decodeURIComponent(uri)), (err, data) => {
          if (err) reject(err.toString());
          else resolve(new Uint8Array(data));
        });
      }),
  });
  process.stdout.write(JSON.stringify(report, null, 2) + '\n');
  return 0;
}

main().then((code) => process.exit(code), (e) => {
  process.stderr.write(String(e && e.stack ? e.stack : e) + '\n');
  process.exit(2);
});
