// node tools/gltf-validate.js FILE...: the Khronos glTF validator's verdict on each file, one JSON line each
// ({"file", "errors", "warnings", "messages": [{code, message, pointer}]}). Used by tests/test_gltf_bvh.py.
const fs = require('fs');
const path = require('path');
const validator = require(path.join(__dirname, '..', 'node_modules', 'gltf-validator'));

(async () => {
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {maxIssues: 100});
    const messages = report.issues.messages.filter(m => m.severity <= 1)
      .map(m => ({code: m.code, message: m.message, pointer: m.pointer, severity: m.severity}));
    console.log(JSON.stringify({file, errors: report.issues.numErrors, warnings: report.issues.numWarnings,
                                messages}));
  }
})().catch(err => { console.error(err); process.exit(1); });
