// three-vrm client probe: plays a VRM Animation (.vrma) on a VRM avatar in headless Chromium,
// with @pixiv/three-vrm and @pixiv/three-vrm-animation as their examples do, and reports the eyes
// and the blink expressions at the given times.
//
// Usage: node tests/clients/threevrm_probe.mjs AVATAR.vrm CLIP.vrma TIMES_JSON LOOKS_JSON [--fps 60]
//   TIMES_JSON: a JSON array of seconds, ascending; LOOKS_JSON: per time, the [yaw, pitch] (degrees,
//   three-vrm's VRMLookAt convention: yaw + toward the avatar's left, pitch + down) that the
//   reference instance is set to.
//
// Two instances of the avatar are loaded (GLTFLoader + the stock VRMLoaderPlugin, which refuses an avatar
// lacking a humanoid bone VRM requires; then VRMUtils' removeUnnecessaryVertices, combineSkeletons and
// combineMorphs as three-vrm's basic example does).
// The played one gets the .vrma (VRMAnimationLoaderPlugin, createVRMAnimationClip, a
// VRMLookAtQuaternionProxy) on an AnimationMixer, stepped in the standard loop
// `mixer.update(dt); vrm.update(dt)` at --fps frames per second from 0; each time is sampled at its
// nearest frame. The reference one plays nothing: at each sample its vrm.lookAt.yaw and .pitch are
// set from LOOKS_JSON and vrm.update(dt) runs, which is what three-vrm's own lookAt does for that gaze.
//
// Prints one JSON object on stdout:
//   {"client": "three-vrm <v> + three-vrm-animation <v>, three.js r<N> in Chromium <v>",
//    "meta_version": "0" | "1", "console": [warnings and errors the page logged],
//    "animated_bones": [the humanoid bones the clip made by createVRMAnimationClip has tracks for],
//    "samples": [{"time": t, "eyes": {"left": [x,y,z], "right": [x,y,z]}, "eyes_in_head": {...},
//                 "head": [x,y,z], "reference_eyes": {...}, "look_at": [yaw, pitch],
//                 "expressions": {"blink": w, "blinkLeft": w, "blinkRight": w}}, ...]}
// eyes: each raw eye bone's world direction, its world rotation applied to the bone-local vector
//   that pointed along the avatar's face front (lookAt.getLookAtWorldDirection) at rest; unit
//   vectors in the scene's axes. head: the raw head bone's world direction, taken alike. eyes_in_head:
//   the eyes' directions turned back by the head bone's world rotation from its rest (the eyes as the
//   head carries them; the eyes themselves while the head is at rest).
//   look_at: the played instance's vrm.lookAt yaw and pitch (degrees).
// expressions: vrm.expressionManager.getValue(name), null for an expression the avatar lacks.
// Errors (bad arguments, load failure, page errors, 60 s timeout) go to stderr, exit code 1.

import http from 'node:http';
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const MODULES = fileURLToPath(new URL('../../node_modules/', import.meta.url));
const TIMEOUT_MS = 60_000;
const BROWSER_FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];
const IMPORTS = {
  three: '/modules/three/build/three.module.js',
  'three/addons/': '/modules/three/examples/jsm/',
  '@pixiv/three-vrm': '/modules/@pixiv/three-vrm/lib/three-vrm.module.js',
  '@pixiv/three-vrm-animation': '/modules/@pixiv/three-vrm-animation/lib/three-vrm-animation.module.js',
};
const HTML = `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,"><title>three-vrm probe</title>
<script type="importmap">${JSON.stringify({ imports: IMPORTS })}</script>`;

function readArgs(argv) {
  const usage = 'usage: threevrm_probe.mjs AVATAR.vrm CLIP.vrma TIMES_JSON LOOKS_JSON [--fps 60]';
  const rest = [...argv];
  const at = rest.indexOf('--fps');
  const fps = at < 0 ? 60 : Number(rest.splice(at, 2)[1]);
  if (rest.length !== 4 || !(fps > 0)) throw new Error(usage);
  const [avatar, clip, times, looks] = [path.resolve(rest[0]), path.resolve(rest[1]), ...rest.slice(2).map(JSON.parse)];
  const ascending = times.every((t, i) => Number.isFinite(t) && t >= 0 && (i === 0 || t >= times[i - 1]));
  if (!ascending || !Array.isArray(looks) || looks.length !== times.length) throw new Error(usage);
  return { avatar, clip, times, looks, fps };
}

// Local files only: the page, the npm modules, and the two files by fixed names.
function serve(files) {
  const server = http.createServer(async (request, response) => {
    const url = decodeURIComponent(new URL(request.url, 'http://local').pathname);
    let file = files[url];
    if (url.startsWith('/modules/')) {
      file = path.join(MODULES, url.slice('/modules/'.length));
      if (!file.startsWith(MODULES)) file = undefined;
    }
    try {
      if (url === '/') return response.writeHead(200, { 'content-type': 'text/html' }).end(HTML);
      const body = await readFile(file);
      const type = file.endsWith('.js') ? 'text/javascript' : 'application/octet-stream';
      response.writeHead(200, { 'content-type': type }).end(body);
    } catch {
      response.writeHead(404).end();
    }
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

// Runs inside the page.
async function playInPage({ times, looks, fps }) {
  const THREE = await import('three');
  const { GLTFLoader } = await import('three/addons/loaders/GLTFLoader.js');
  const { VRMLoaderPlugin, VRMUtils } = await import('@pixiv/three-vrm');
  const vrma = await import('@pixiv/three-vrm-animation');
  const loader = new GLTFLoader();
  loader.register((parser) => new VRMLoaderPlugin(parser));
  loader.register((parser) => new vrma.VRMAnimationLoaderPlugin(parser));
  async function loadAvatar() {
    const vrm = (await loader.loadAsync('/avatar.vrm')).userData.vrm;
    VRMUtils.removeUnnecessaryVertices(vrm.scene);
    VRMUtils.combineSkeletons(vrm.scene);
    VRMUtils.combineMorphs(vrm);
    vrm.scene.updateMatrixWorld(true);
    const front = vrm.lookAt.getLookAtWorldDirection(new THREE.Vector3());
    const eyes = {};
    for (const side of ['left', 'right']) {
      const bone = vrm.humanoid.getRawBoneNode(`${side}Eye`);
      const local = front.clone().applyQuaternion(bone.getWorldQuaternion(new THREE.Quaternion()).invert());
      eyes[side] = { bone, local };
    }
    const head = vrm.humanoid.getRawBoneNode('head');
    const headRest = head.getWorldQuaternion(new THREE.Quaternion());
    const headFront = front.clone().applyQuaternion(headRest.clone().invert());
    const pose = () => {
      vrm.scene.updateMatrixWorld(true);
      const headNow = head.getWorldQuaternion(new THREE.Quaternion());
      const back = headNow.clone().multiply(headRest.clone().invert()).invert(); // undoes the head's turn
      const eyeDirections = Object.fromEntries(Object.entries(eyes).map(([side, { bone, local }]) =>
        [side, local.clone().applyQuaternion(bone.getWorldQuaternion(new THREE.Quaternion()))]));
      return {
        eyes: Object.fromEntries(Object.entries(eyeDirections).map(([side, v]) => [side, v.toArray()])),
        eyes_in_head: Object.fromEntries(Object.entries(eyeDirections).map(([side, v]) =>
          [side, v.clone().applyQuaternion(back).toArray()])),
        head: headFront.clone().applyQuaternion(headNow).toArray(),
      };
    };
    return { vrm, pose };
  }
  const played = await loadAvatar();
  const reference = await loadAvatar();
  const animation = (await loader.loadAsync('/clip.vrma')).userData.vrmAnimations[0];
  const proxy = new vrma.VRMLookAtQuaternionProxy(played.vrm.lookAt);
  proxy.name = 'lookAtQuaternionProxy';
  played.vrm.scene.add(proxy);
  const mixer = new THREE.AnimationMixer(played.vrm.scene);
  const clip = vrma.createVRMAnimationClip(animation, played.vrm);
  mixer.clipAction(clip).play();

  const dt = 1 / fps;
  const samples = [];
  let frame = 0;
  mixer.update(0); // frame 0 at time 0, then one dt a frame
  played.vrm.update(0);
  times.forEach((time, i) => {
    for (const last = Math.round(time * fps); frame < last; frame++) {
      mixer.update(dt);
      played.vrm.update(dt);
    }
    reference.vrm.lookAt.yaw = looks[i][0];
    reference.vrm.lookAt.pitch = looks[i][1];
    reference.vrm.update(dt);
    const expressions = Object.fromEntries(['blink', 'blinkLeft', 'blinkRight'].map((name) =>
      [name, played.vrm.expressionManager.getValue(name)]));
    const seen = played.pose();
    samples.push({ time, eyes: seen.eyes, eyes_in_head: seen.eyes_in_head, head: seen.head,
      reference_eyes: reference.pose().eyes, look_at: [played.vrm.lookAt.yaw, played.vrm.lookAt.pitch], expressions });
  });
  const bones = Object.fromEntries(Object.keys(played.vrm.humanoid.humanBones).map((name) =>
    [played.vrm.humanoid.getNormalizedBoneNode(name)?.name, name]));
  const animated = [...new Set(clip.tracks.map((track) => bones[track.name.split('.')[0]]).filter(Boolean))];
  return { revision: THREE.REVISION, meta_version: played.vrm.meta.metaVersion, animated_bones: animated, samples };
}

async function version(name) {
  return JSON.parse(await readFile(path.join(MODULES, name, 'package.json'), 'utf8')).version;
}

async function run(args, held) {
  held.server = serve({ '/avatar.vrm': args.avatar, '/clip.vrma': args.clip });
  held.browser = chromium.launch({ executablePath: '/usr/bin/chromium', args: BROWSER_FLAGS });
  const [server, browser] = await Promise.all([held.server, held.browser]);
  const page = await browser.newPage();
  const logged = [];
  page.on('pageerror', (error) => held.fail(new Error(`page error: ${error.message}`)));
  page.on('console', (message) => ['error', 'warning'].includes(message.type()) &&
    logged.push(`console.${message.type()}: ${message.text()}`));
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
  const result = await page.evaluate(playInPage, { times: args.times, looks: args.looks, fps: args.fps });
  const client = `three-vrm ${await version('@pixiv/three-vrm')} + three-vrm-animation ` +
    `${await version('@pixiv/three-vrm-animation')}, three.js r${result.revision} in Chromium ${browser.version()}`;
  const { meta_version, animated_bones, samples } = result;
  process.stdout.write(JSON.stringify({ client, meta_version, console: logged, animated_bones, samples }) + '\n');
}

const held = {};
let timer;
const failed = new Promise((_, reject) => {
  held.fail = reject;
  timer = setTimeout(() => reject(new Error(`timed out after ${TIMEOUT_MS / 1000} s`)), TIMEOUT_MS);
});
try {
  await Promise.race([run(readArgs(process.argv.slice(2)), held), failed]);
} catch (error) {
  console.error(`threevrm_probe: ${error.message}`);
  process.exitCode = 1;
} finally {
  clearTimeout(timer);
  await (await held.browser?.catch(() => null))?.close();
  const server = await held.server?.catch(() => null);
  server?.close();
  server?.closeAllConnections();
}
