#!/usr/bin/env node
// Runs the Khronos glTF validator (npm package `gltf-validator`) on .gltf / .glb files.
//
//   node tools/validate-gltf.mjs [--all] FILE.glb [FILE.gltf ...]
//
// Prints, per file, one summary line
//   FILE: numErrors=E numWarnings=W numInfos=I numHints=H
// followed by one line per error and warning (code, JSON pointer, message); with --all, per
// info and hint too. Exits 1 when any
// file has an error, 2 when a file cannot be read or validated, 0 otherwise.
// Install the validator with `npm install --no-save --prefix tools gltf-validator` (.ci/run
// does it).

import fs from 'node:fs/promises';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
let validator;
try {
    validator = require('gltf-validator');
} catch (e) {
    console.error('validate-gltf: the npm package gltf-validator is missing; run: npm install --no-save --prefix tools gltf-validator');
    process.exit(2);
}

const all = process.argv.includes('--all');
const files = process.argv.slice(2).filter((a) => a !== '--all');
if (files.length === 0) {
    console.error('usage: node tools/validate-gltf.mjs FILE.gltf|FILE.glb ...');
    process.exit(2);
}

const severityName = ['error', 'warning', 'info', 'hint'];
let failed = false;
for (const file of files) {
    let bytes;
    try {
        bytes = await fs.readFile(file);
    } catch (e) {
        console.error(`${file}: cannot read: ${e.message}`);
        process.exit(2);
    }
    const dir = path.dirname(path.resolve(file));
    let report;
    try {
        report = await validator.validateBytes(new Uint8Array(bytes), {
            uri: path.basename(file),
            maxIssues: 0,
            writeTimestamp: false,
            externalResourceFunction: (uri) =>
                fs.readFile(path.resolve(dir, decodeURIComponent(uri))).then((data) => new Uint8Array(data)),
        });
    } catch (e) {
        console.error(`${file}: the validator could not run: ${e}`);
        process.exit(2);
    }
    const i = report.issues;
    console.log(
        `${file}: numErrors=${i.numErrors} numWarnings=${i.numWarnings} numInfos=${i.numInfos} numHints=${i.numHints}`,
    );
    for (const m of i.messages) {
        if (m.severity <= 1 || all) {
            console.log(`  ${severityName[m.severity]} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
        }
    }
    if (i.numErrors > 0) {
        failed = true;
    }
}
process.exit(failed ? 1 : 0);
