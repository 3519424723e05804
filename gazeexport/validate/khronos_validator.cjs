// Runs the Khronos glTF-Validator (npm package gltf-validator) on one .glb or .gltf file
// and prints its report as JSON. External resources (.bin) are read beside the file.
// Usage: node khronos_validator.cjs FILE   (gltf-validator found through NODE_PATH)
const fs = require("fs");
const path = require("path");
const validator = require("gltf-validator");

const file = process.argv[2];
const readBeside = (uri) =>
  Promise.resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri)))));

validator
  .validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    externalResourceFunction: readBeside,
    maxIssues: 100,
  })
  .then((report) => console.log(JSON.stringify({ version: validator.version(), issues: report.issues })))
  .catch((error) => {
    console.error(String(error));
    process.exit(1);
  });
