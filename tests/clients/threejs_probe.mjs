// three.js client probe: loads a glTF file in headless Chromium with three.js's
// GLTFLoader and reports what a real client sees at the given animation times.
//
// Usage: node tests/clients/threejs_probe.mjs FILE.glb|FILE.gltf|FILE.vrm TIMES_JSON
//          [--animation NAME] [--screenshot OUT.png]
//        TIMES_JSON is a JSON array of seconds, e.g. '[0.5,1.0,2.25]'.
//
// Prints one JSON object on stdout:
//   {"client": "three.js r<REVISION> in Chromium <version>",
//    "samples": [{"time": t, "pupils": {"left": [x,y,z], "right": [x,y,z]},
//                 "eye_centres": {"left": [x,y,z], "right": [x,y,z]},
//                 "weights": {targetName: weight, ...}}, ...]}
// pupils: mean of the deformed (morphed and skinned) world positions of the vertices
//   of the meshes whose material is named "PupilLeft" (left) or "PupilRight" (right), the
//   character's sides, or "Pupil", split by the sign of the vertex's rest-pose x (x > 0 is
//   "left"); null for a side without such vertices.
//   Metres, glTF axes: +Y up (our reference head faces +Z, its left is +X).
// eye_centres: the centre of the eyeball each side's pupil belongs to, so that the gaze
//   seen is normalize(pupil - eye_centre): the mean of the deformed world positions of
//   the eyeball's vertices, one per distinct rest position (glTF splits vertices at
//   material and UV seams). The eyeball is the part of the pupil's glTF mesh (all its
//   primitives on that node) connected to the pupil triangles, vertices of equal rest
//   position joined; when that part is the pupil alone, all of the mesh's vertices
//   nearer to this pupil than to the other one. Exact for a UV-sphere eyeball with its
//   pupil on it (tests/clients/build_avatar.py), an estimate otherwise; null without pupil.
// weights: morphTargetInfluences by target name (glTF mesh.extras.targetNames), once
//   per name over all meshes.
// The first animation clip (--animation NAME: the clip named NAME, alone; an unknown name
// is an error that lists the clips) is played once and held at its ends (glTF's
// clamping); a time past the clip's end samples its last frame.
// --screenshot: also renders the first time from the front (+Z, looking toward -Z)
//   into an 800x800 PNG; if WebGL is unavailable that is said on stderr, JSON still printed.
// Draco and meshopt files load with the decoders shipped beside three.js, as a three.js app sets them up.
// Errors (bad arguments, load failure, page errors, 60 s timeout) go to stderr, exit code 1.

import http from 'node:http';
import { readFile, writeFile } from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchChromium } from './chromium.mjs';

const TIMEOUT_MS = 60_000;
const THREE_DIR = fileURLToPath(new URL('../../node_modules/three/', import.meta.url));
const PAGE = `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,"><title>three.js probe</title>
<script type="importmap">{"imports": {
  "three": "/node_modules/three/build/three.module.js",
  "three/addons/": "/node_modules/three/examples/jsm/"}}</script>`;
const TYPES = { '.js': 'text/javascript', '.glb': 'model/gltf-binary', '.vrm': 'model/gltf-binary', '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream', '.wasm': 'application/wasm', '.png': 'image/png', '.jpg': 'image/jpeg',
  '.jpeg': 'image/jpeg', '.webp': 'image/webp', '.ktx2': 'image/ktx2' };

function parseArgs(argv) {
  const args = [...argv];
  const usage = 'usage: threejs_probe.mjs FILE.glb|FILE.gltf|FILE.vrm TIMES_JSON [--animation NAME] [--screenshot OUT.png]';
  const option = (flag) => {
    const i = args.indexOf(flag);
    if (i < 0) return null;
    const [, value] = args.splice(i, 2);
    if (!value) throw new Error(usage);
    return value;
  };
  const screenshot = option('--screenshot');
  const animation = option('--animation');
  const [file, timesJson] = args;
  const times = timesJson === undefined ? null : JSON.parse(timesJson);
  if (args.length !== 2 || !Array.isArray(times) || !times.every(Number.isFinite)) {
    throw new Error(usage);
  }
  return { file: path.resolve(file), times, screenshot, animation };
}

// Serves "/" (the page), /node_modules/three/* and /model/* (the folder holding the file).
function startServer(modelDir) {
  const roots = { '/node_modules/three/': THREE_DIR, '/model/': modelDir };
  const server = http.createServer(async (req, res) => {
    try {
      const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
      if (url === '/') return res.writeHead(200, { 'content-type': 'text/html' }).end(PAGE);
      const prefix = Object.keys(roots).find((p) => url.startsWith(p));
      const file = prefix && path.join(roots[prefix], url.slice(prefix.length));
      if (!file || !file.startsWith(roots[prefix])) throw new Error('outside the served folders');
      const body = await readFile(file);
      res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

// Runs inside the page.
async function probeInPage({ url, times, screenshot, animation }) {
  const THREE = await import('three');
  // material name -> side ('x': by the sign of the vertex's rest x)
  const PUPIL_SIDES = { PupilLeft: 'left', PupilRight: 'right', Pupil: 'x' };
  const { GLTFLoader } = await import('three/addons/loaders/GLTFLoader.js');
  const { DRACOLoader } = await import('three/addons/loaders/DRACOLoader.js');
  const { MeshoptDecoder } = await import('three/addons/libs/meshopt_decoder.module.js');
  const draco = new DRACOLoader().setDecoderPath('/node_modules/three/examples/jsm/libs/draco/gltf/');
  const gltf = await new GLTFLoader().setDRACOLoader(draco).setMeshoptDecoder(MeshoptDecoder).loadAsync(url);
  const scene = gltf.scene;
  const mixer = new THREE.AnimationMixer(scene);
  const clip = animation === null ? gltf.animations[0] : gltf.animations.find((c) => c.name === animation);
  if (animation !== null && !clip) {
    return { error: `no animation ${JSON.stringify(animation)}; the file has ${JSON.stringify(gltf.animations.map((c) => c.name))}` };
  }
  const action = clip ? mixer.clipAction(clip) : null;

  // per side, [mesh, vertex index] pairs, one per distinct rest position of
  // the eyeball its pupil belongs to (see eye_centres above).
  function findEyeballs(meshes) {
    const associations = gltf.parser.associations;
    // the primitives of one glTF mesh on one node: children of one Group, or a lone Mesh
    const nodes = new Map();
    for (const mesh of meshes) {
      const own = associations.get(mesh);
      const parent = mesh.parent && associations.get(mesh.parent);
      const key = own && own.nodes === undefined && parent && parent.meshes === own.meshes ? mesh.parent : mesh;
      if (!nodes.has(key)) nodes.set(key, []);
      nodes.get(key).push(mesh);
    }
    const result = {};
    for (const primitives of nodes.values()) {
      if (!primitives.some((m) => PUPIL_SIDES[m.material.name])) continue;
      // distinct rest positions (weld ids), their first vertex, and each vertex's side if a pupil
      const ids = new Map();
      const first = [];
      const weld = primitives.map((mesh) => {
        const rest = mesh.geometry.attributes.position;
        const out = new Int32Array(rest.count);
        for (let i = 0; i < rest.count; i++) {
          const k = `${rest.getX(i)},${rest.getY(i)},${rest.getZ(i)}`;
          if (!ids.has(k)) { ids.set(k, first.length); first.push([mesh, i]); }
          out[i] = ids.get(k);
        }
        return out;
      });
      const parent = Array.from(first, (_, i) => i);
      const find = (a) => { while (parent[a] !== a) a = parent[a] = parent[parent[a]]; return a; };
      const join = (a, b) => { a = find(a); b = find(b); if (a !== b) parent[Math.max(a, b)] = Math.min(a, b); };
      const pupilIds = { left: new Set(), right: new Set() };
      primitives.forEach((mesh, p) => {
        const geometry = mesh.geometry;
        const count = geometry.index ? geometry.index.count : geometry.attributes.position.count;
        const corner = (c) => weld[p][geometry.index ? geometry.index.getX(c) : c];
        for (let c = 0; c + 2 < count; c += 3) { join(corner(c), corner(c + 1)); join(corner(c + 1), corner(c + 2)); }
        const side = PUPIL_SIDES[mesh.material.name];
        if (!side) return;
        const rest = geometry.attributes.position;
        for (let i = 0; i < rest.count; i++) {
          pupilIds[side === 'x' ? (rest.getX(i) > 0 ? 'left' : 'right') : side].add(weld[p][i]);
        }
      });
      const restOf = ([mesh, i]) => new THREE.Vector3().fromBufferAttribute(mesh.geometry.attributes.position, i);
      const centres = {};
      for (const [side, set] of Object.entries(pupilIds)) {
        if (!set.size) continue;
        const c = new THREE.Vector3();
        for (const id of set) c.add(restOf(first[id]));
        centres[side] = c.divideScalar(set.size);
      }
      for (const [side, set] of Object.entries(pupilIds)) {
        if (!set.size) continue;
        const parts = new Set([...set].map(find));
        let members = first.map((_, id) => parts.has(find(id)));
        if (members.every((m, id) => !m || set.has(id))) { // the pupil is a part of its own
          members = first.map((vertex, id) => {
            const p = restOf(vertex);
            return Object.values(centres).every((c) => p.distanceTo(centres[side]) <= p.distanceTo(c));
          });
        }
        result[side] = (result[side] ?? []).concat(first.filter((_, id) => members[id]));
      }
    }
    return result;
  }
  if (action) {
    action.setLoop(THREE.LoopOnce).play();
    action.clampWhenFinished = true;
  }
  const meshes = [];
  scene.traverse((o) => o.isMesh && meshes.push(o));
  const eyeballs = findEyeballs(meshes);

  function sample(time) {
    action?.reset(); // un-pauses an action clamped at its end by an earlier sample
    mixer.setTime(time);
    scene.updateMatrixWorld(true);
    const sums = { left: [0, 0, 0, 0], right: [0, 0, 0, 0] }; // x, y, z, count
    const v = new THREE.Vector3();
    for (const mesh of meshes) {
      const side = PUPIL_SIDES[mesh.material.name];
      if (!side) continue;
      const rest = mesh.geometry.attributes.position;
      for (let i = 0; i < rest.count; i++) {
        mesh.getVertexPosition(i, v).applyMatrix4(mesh.matrixWorld);
        const s = sums[side === 'x' ? (rest.getX(i) > 0 ? 'left' : 'right') : side];
        s[0] += v.x; s[1] += v.y; s[2] += v.z; s[3] += 1;
      }
    }
    const mean = ([x, y, z, n]) => (n ? [x / n, y / n, z / n] : null);
    const pupils = Object.fromEntries(Object.entries(sums).map(([side, s]) => [side, mean(s)]));
    const eye_centres = {};
    for (const [side, vertices] of Object.entries(eyeballs)) {
      const s = [0, 0, 0, 0];
      for (const [mesh, i] of vertices) {
        mesh.getVertexPosition(i, v).applyMatrix4(mesh.matrixWorld);
        s[0] += v.x; s[1] += v.y; s[2] += v.z; s[3] += 1;
      }
      eye_centres[side] = mean(s);
    }
    const weights = {};
    for (const mesh of meshes) {
      for (const [name, i] of Object.entries(mesh.morphTargetDictionary ?? {})) {
        weights[name] ??= mesh.morphTargetInfluences[i];
      }
    }
    return { time, pupils, eye_centres, weights };
  }

  function render() {
    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setSize(800, 800);
    const stage = new THREE.Scene(); // gltf.scene is a Group, which has no background
    stage.background = new THREE.Color(0x9a9a9a);
    stage.add(scene, new THREE.HemisphereLight(0xffffff, 0x444444, 2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.5);
    sun.position.set(1, 2, 3); // direction only; it shines toward the origin
    stage.add(sun);
    const box = new THREE.Box3().setFromObject(scene, true);
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const camera = new THREE.PerspectiveCamera(30, 1, size.length() / 100, size.length() * 10);
    const fit = (0.6 * Math.max(size.x, size.y)) / Math.tan(THREE.MathUtils.degToRad(15));
    camera.position.set(center.x, center.y, box.max.z + fit);
    camera.lookAt(center);
    renderer.render(stage, camera);
    const png = renderer.domElement.toDataURL('image/png');
    renderer.dispose();
    return png.slice(png.indexOf(',') + 1);
  }

  const samples = times.map(sample);
  let png = null;
  let webglError = null;
  if (screenshot) {
    sample(times[0]);
    try { png = render(); } catch (e) { webglError = String(e?.message ?? e); }
  }
  return { revision: THREE.REVISION, samples, png, webglError };
}

async function probe({ file, times, screenshot, animation }, state) {
  // Promises, so that the cleanup after a timeout also gets what is still starting.
  state.server = startServer(path.dirname(file) + path.sep);
  state.browser = launchChromium();
  const [server, browser] = await Promise.all([state.server, state.browser]);
  const page = await browser.newPage();
  page.on('pageerror', (e) => state.fail(new Error(`page error: ${e.message}`)));
  page.on('console', (m) => ['error', 'warning'].includes(m.type()) &&
    console.error(`page console.${m.type()}: ${m.text()}`));
  const base = `http://127.0.0.1:${server.address().port}`;
  await page.goto(`${base}/`);
  const result = await page.evaluate(probeInPage, {
    url: `${base}/model/${encodeURIComponent(path.basename(file))}`,
    times, screenshot: Boolean(screenshot), animation });
  if (result.error) throw new Error(result.error);
  if (result.png) await writeFile(screenshot, Buffer.from(result.png, 'base64'));
  if (result.webglError) console.error(`no screenshot, WebGL unavailable: ${result.webglError}`);
  const client = `three.js r${result.revision} in Chromium ${browser.version()}`;
  process.stdout.write(JSON.stringify({ client, samples: result.samples }) + '\n');
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const state = {};
  let timer;
  const failure = new Promise((_, reject) => {
    state.fail = reject;
    timer = setTimeout(() => reject(new Error(`timed out after ${TIMEOUT_MS / 1000} s`)), TIMEOUT_MS);
  });
  try {
    await Promise.race([probe(args, state), failure]);
  } finally {
    clearTimeout(timer);
    await (await state.browser?.catch(() => null))?.close();
    const server = await state.server;
    server?.close();
    server?.closeAllConnections();
  }
}

main().catch((e) => {
  console.error(`threejs_probe: ${e.message}`);
  process.exitCode = 1;
});
