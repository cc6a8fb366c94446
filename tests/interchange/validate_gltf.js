// Runs the Khronos glTF-Validator (npm package gltf-validator) on one .glb/.gltf file and prints its
// report as JSON on stdout: {"errors": N, "warnings": N, "infos": N, "messages": [...]}. Test-only.
// Usage: NODE_PATH=<folder holding gltf_validator> node validate_gltf.js FILE
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

const file = process.argv[2];
const bytes = new Uint8Array(fs.readFileSync(file));
validator.validateBytes(bytes, {
  uri: path.basename(file),
  maxIssues: 100,
  externalResourceFunction: (uri) => Promise.reject(new Error('external resource not expected: ' + uri)),
}).then((report) => {
  const issues = report.issues;
  const messages = issues.messages.map((m) => ({code: m.code, severity: m.severity, pointer: m.pointer, message: m.message}));
  console.log(JSON.stringify({errors: issues.numErrors, warnings: issues.numWarnings, infos: issues.numInfos,
                              hints: issues.numHints, messages: messages, info: report.info}));
}).catch((error) => {
  console.error('validator failed: ' + error);
  process.exit(2);
});
