// Validate a glTF / GLB file with Khronos's glTF validator and print its report as JSON.
//
// Usage: node tests/gltf_validate.mjs VALIDATOR_DIR FILE
//   VALIDATOR_DIR: the installed npm package (e.g. .cache/node/node_modules/gltf-validator)
// Exit status 0 when the report was printed (whatever it says), 2 on bad usage or failure.
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";

const [validatorDir, file] = process.argv.slice(2);
if (!validatorDir || !file) {
  console.error("usage: node gltf_validate.mjs VALIDATOR_DIR FILE");
  process.exit(2);
}
const require = createRequire(import.meta.url);
const validator = require(path.resolve(validatorDir));

try {
  const data = await readFile(file);
  const report = await validator.validateBytes(new Uint8Array(data), {
    uri: path.basename(file),
    maxIssues: 1000,
    // a GLB export is self-contained: any external resource is a bug
    externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}`)),
  });
  process.stdout.write(JSON.stringify(report, null, 1) + "\n");
} catch (error) {
  console.error(`validation failed: ${error}`);
  process.exit(2);
}
