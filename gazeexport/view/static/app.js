// gazeexport view: two panels (A, B), each samples a clip from the server (/api/sample) and
// plays it on the head or the user's character with three.js, looping, with play/pause, a time
// slider, the track's trace and the clip's downloads. The camera frames the eyes the clip turns,
// from the side the face is on, and orbits and zooms (OrbitControls); "Whole body" frames it all.
// An inset in the canvas's corner shows the eyes close up through a second camera, fixed to the
// head (it follows the head, not the orbit), drawn by the same renderer (scissor and viewport). The
// eyes are the eye joints the clip turns, or on a head without them the eyeballs its eyeLook* morph
// targets turn (eyeAnchors).
// Draco and meshopt characters load with the decoders shipped beside three.js. window.gazeexportView
// is what the tests drive.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';

const TRAITS = ['O', 'C', 'E', 'A', 'N'];
const DEFAULT_CODES = { A: 'HMLHL', B: 'LHHLH' };
const TRACE_COLOURS = { x: '#1f77b4', y: '#ff7f0e', pupil_mm: '#222' };
const PUPIL_SCALE_MM = [1.5, 6]; // the trace's pupil axis: the default model's range (1.7-5.8 mm) fits
const FACE_HALF_HEIGHT = 1.6; // the face view shows this many eye spacings above and below the eyes: brow to chin
const EYE_SPACING_M = 0.063; // assumed where the clip turns fewer than two eyes
// The eyes' close-up: WIDTH of the canvas's width, ASPECT wide, in the bottom-right corner MARGIN px in,
// framed by a BORDER px white line; its camera (FOV degrees high) puts the eyes EYE_SHARE of its width apart.
const INSET = { WIDTH: 0.3, ASPECT: 2, MARGIN: 8, BORDER: 2, FOV: 20, EYE_SHARE: 0.55 };

const draco = new DRACOLoader().setDecoderPath('/static/vendor/three/examples/jsm/libs/draco/gltf/');
const loader = new GLTFLoader().setDRACOLoader(draco).setMeshoptDecoder(MeshoptDecoder);

// The eyes a clip turns (the nodes of its rotation tracks), else the meshes whose morph weights it
// moves: what the face view frames.
function animatedObjects(model, clip) {
  const names = (suffix) => [...new Set(clip.tracks.filter((t) => t.name.endsWith(suffix)).map((t) => t.name.slice(0, -suffix.length)))];
  const find = (list) => list.map((name) => model.getObjectByName(name)).filter(Boolean);
  const eyes = find(names('.quaternion'));
  return eyes.length ? { eyes, meshes: [] } : { eyes: [], meshes: find(names('.morphTargetInfluences')) };
}

// A head whose clip turns its eyes by morph targets (no eye joint) names them as ARKit does: the eyeLook
// targets of each eye turn its eyeball's vertices about the eyeball's centre.
const LOOK_TARGET = { left: /^eyeLook(Up|Down|In|Out)Left$/, right: /^eyeLook(Up|Down|In|Out)Right$/ };
const TURN_FIT = 0.02; // a primitive is an eyeball when its look deltas fit one turn centre within this share of their radius
const MOVED_FRACTION = 1e-3; // of a primitive's size (its bounds' diagonal): a shorter delta is noise, not a move

// A mesh's vertices that the look targets of one eye move, in world space at rest: [{v (rest), d (the
// target's delta), index}]. A skinned mesh's vertices are placed by their bones, as three draws them.
function lookDeltas(mesh, pattern) {
  const { position } = mesh.geometry.attributes;
  if (!mesh.geometry.boundingBox) mesh.geometry.computeBoundingBox();
  const least = MOVED_FRACTION * mesh.geometry.boundingBox.getSize(new THREE.Vector3()).length();
  const moved = [];
  const world = (local, index) => (mesh.isSkinnedMesh ? mesh.applyBoneTransform(index, local) : local).applyMatrix4(mesh.matrixWorld);
  for (const [name, target] of Object.entries(mesh.morphTargetDictionary || {})) {
    const deltas = pattern.test(name) && mesh.geometry.morphAttributes.position?.[target];
    if (!deltas) continue;
    for (let i = 0; i < position.count; i++) {
      const rest = new THREE.Vector3().fromBufferAttribute(position, i);
      const delta = new THREE.Vector3().fromBufferAttribute(deltas, i);
      if (delta.length() <= least) continue;
      const v = world(rest.clone(), i);
      moved.push({ v, d: world(rest.add(delta), i).sub(v), index: i });
    }
  }
  return moved;
}

// The point the deltas turn vertices about, or null where they are no turn: a turn moves v by d with d
// perpendicular to v + d/2 - c, so d.c = d.(v + d/2), solved by least squares; the fit must hold within
// TURN_FIT of the vertices' distance from c.
function turnCentre(moved) {
  const a = new THREE.Matrix3().set(0, 0, 0, 0, 0, 0, 0, 0, 0);
  const b = new THREE.Vector3();
  for (const { v, d } of moved) {
    const e = a.elements;
    for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) e[3 * c + r] += d.getComponent(r) * d.getComponent(c);
    b.addScaledVector(d, d.dot(v.clone().addScaledVector(d, 0.5)));
  }
  const scale = (a.elements[0] + a.elements[4] + a.elements[8]) / 3;
  if (!moved.length || Math.abs(a.determinant()) < 1e-6 * scale ** 3) return null; // all deltas in a plane: no single centre
  const centre = b.applyMatrix3(a.invert());
  let misfit = 0;
  let radius = 0;
  for (const { v, d } of moved) {
    misfit += (d.dot(v.clone().addScaledVector(d, 0.5).sub(centre)) / d.length()) ** 2;
    radius += v.distanceToSquared(centre);
  }
  return misfit <= TURN_FIT ** 2 * radius ? centre : null;
}

// The node that carries most of the turned vertices (each a mesh's {mesh, moved}): the bone with the
// largest sum of their skin weights, or the mesh itself when it is not skinned.
function carrier(turned) {
  const carried = new Map();
  const add = (node, weight) => carried.set(node, (carried.get(node) || 0) + weight);
  for (const { mesh, moved } of turned) {
    const { skinIndex, skinWeight } = mesh.geometry.attributes;
    for (const { index } of moved) {
      if (!mesh.isSkinnedMesh) { add(mesh, 1); continue; }
      const bones = new THREE.Vector4().fromBufferAttribute(skinIndex, index);
      const weights = new THREE.Vector4().fromBufferAttribute(skinWeight, index);
      for (let k = 0; k < 4; k++) add(mesh.skeleton.bones[bones.getComponent(k)], weights.getComponent(k));
    }
  }
  return [...carried].reduce((best, entry) => (entry[1] > best[1] ? entry : best))[0];
}

// The eyes a clip turns by morph targets: for each eye, its eyeball's centre (the turn centre of the
// moved meshes' primitives whose look deltas are one turn), as {anchor, local}: the node that carries
// those vertices (carrier) and the centre in its frame. [] unless both eyeballs turn.
function morphEyes(meshes) {
  const eyes = [];
  for (const pattern of Object.values(LOOK_TARGET)) {
    const turned = meshes.map((mesh) => ({ mesh, moved: lookDeltas(mesh, pattern) })).filter((part) => turnCentre(part.moved));
    const centre = turned.length ? turnCentre(turned.flatMap((part) => part.moved)) : null;
    if (!centre) return [];
    const anchor = carrier(turned);
    eyes.push({ anchor, local: anchor.worldToLocal(centre) });
  }
  return eyes;
}

// The eyes the views frame, each as {anchor, local}: a node and the eye's centre in its frame. The eye
// joints the clip turns (each at its origin, in its parent's frame, so the eye's own turn does not move it), else the eyeballs its look targets turn
// (morphEyes), else one point on the character: the middle of the meshes whose morph weights it moves;
// none where it moves nothing. Found once per clip, at rest.
function eyeAnchors(model, clip) {
  model.updateMatrixWorld(true);
  const { eyes, meshes } = animatedObjects(model, clip);
  if (eyes.length) return eyes.map((eye) => ({ anchor: eye.parent, local: eye.position }));
  const turned = morphEyes(meshes);
  if (turned.length || !meshes.length) return turned;
  const middle = new THREE.Vector3();
  for (const mesh of meshes) middle.add(new THREE.Box3().setFromObject(mesh, true).getCenter(new THREE.Vector3()));
  return [{ anchor: model, local: model.worldToLocal(middle.divideScalar(meshes.length)) }];
}

// The face as the views see it: the eyes' world positions (points: the eye anchors where the head now
// is), their middle (face), the character's forward (front: perpendicular to the line between the eyes
// and to up, as the mapping takes it, on the side the face is on, so a VRM 0.x character facing -Z is
// seen from the front), the eye spacing and the character's bounds.
function faceOf(model, eyes) {
  model.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(model, true);
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3());
  const points = eyes.map(({ anchor, local }) => anchor.localToWorld(local.clone()));
  const face = points.length ? points.reduce((sum, p) => sum.add(p), new THREE.Vector3()).divideScalar(points.length) : centre;
  const outward = new THREE.Vector3(face.x - centre.x, 0, face.z - centre.z);
  const front = points.length > 1 ? new THREE.Vector3().subVectors(points[0], points[1]).cross(new THREE.Vector3(0, 1, 0)) : outward.clone();
  front.y = 0;
  if (front.length() < 1e-6) front.set(0, 0, 1);
  front.normalize();
  if (front.dot(outward) < 0) front.negate();
  const spacing = points.length > 1 ? points[0].distanceTo(points[1]) : EYE_SPACING_M;
  return { points, face, front, spacing, centre, size };
}

// Where the camera stands and what it looks at: the face (the eyes centred, seen along the
// character's forward) or the whole character.
function framing(model, eyes, whole) {
  const { face, front, spacing, centre, size } = faceOf(model, eyes);
  const target = whole ? centre : face;
  const halfHeight = whole ? 0.6 * Math.max(size.x, size.y) : FACE_HALF_HEIGHT * Math.max(spacing, 1e-3);
  const distance = halfHeight / Math.tan(THREE.MathUtils.degToRad(15)) + (whole ? Math.max(size.x, size.z) / 2 : 0);
  return { target, position: target.clone().addScaledVector(front, distance), distance };
}

// The inset's camera, fitted to the eyes: it looks at their middle along the character's forward,
// upright, from where the eyes are INSET.EYE_SHARE of its width apart. Returned with the node it is
// fixed to (the eyes' anchors' nearest common ancestor or the anchor itself: the head; the character
// where no eye turns) and its pose in that node's frame, so that it follows the head and nothing else.
function insetFraming(model, eyes, camera) {
  const { face, front, spacing } = faceOf(model, eyes);
  const halfWidth = Math.max(spacing, 1e-3) / (2 * INSET.EYE_SHARE);
  const distance = halfWidth / INSET.ASPECT / Math.tan(THREE.MathUtils.degToRad(INSET.FOV / 2));
  camera.fov = INSET.FOV;
  camera.aspect = INSET.ASPECT;
  camera.near = distance / 10;
  camera.far = distance * 100;
  camera.updateProjectionMatrix();
  camera.up.set(0, 1, 0);
  camera.position.copy(face).addScaledVector(front, distance);
  camera.lookAt(face);
  camera.updateMatrixWorld(true);
  const lineage = (node) => { const list = []; for (let n = node; n; n = n.parent) list.push(n); return list; };
  let anchor = model;
  if (eyes.length) {
    const others = eyes.slice(1).map((eye) => lineage(eye.anchor));
    anchor = lineage(eyes[0].anchor).find((node) => others.every((list) => list.includes(node))) || model;
  }
  return { anchor, local: anchor.matrixWorld.clone().invert().multiply(camera.matrixWorld) };
}

class Panel {
  constructor(name) {
    this.name = name;
    const node = document.getElementById('panel').content.firstElementChild.cloneNode(true);
    document.getElementById('panels').append(node);
    this.node = node;
    node.querySelector('h2').textContent = `Clip ${name}`;
    const traits = node.querySelector('.traits');
    for (const [i, trait] of TRAITS.entries()) {
      const select = document.createElement('select');
      select.name = trait;
      select.title = ['Openness', 'Conscientiousness', 'Extraversion', 'Agreeableness', 'Neuroticism'][i];
      for (const letter of ['L', 'M', 'H', '?']) select.append(new Option(`${trait} ${letter}`, letter));
      select.value = DEFAULT_CODES[name][i];
      traits.append(select);
    }
    this.form = node.querySelector('form');
    this.message = node.querySelector('.message');
    this.playButton = node.querySelector('.play');
    this.slider = node.querySelector('.time');
    this.clock = node.querySelector('.clock');
    this.form.addEventListener('submit', (event) => { event.preventDefault(); this.generate(); });
    this.playButton.addEventListener('click', () => this.setPlaying(!this.playing));
    this.slider.addEventListener('input', () => { this.setPlaying(false); this.seek(Number(this.slider.value)); });

    const canvas = node.querySelector('canvas.head');
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x9a9a9a);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.5);
    sun.position.set(1, 2, 3);
    this.scene.add(sun);
    this.camera = new THREE.PerspectiveCamera(30, canvas.width / canvas.height, 0.01, 100);
    this.controls = new OrbitControls(this.camera, canvas);
    this.framingButton = node.querySelector('.framing');
    this.whole = false;
    this.framingButton.addEventListener('click', () => { this.whole = !this.whole; this.frameView(); });
    this.insetCamera = new THREE.PerspectiveCamera(INSET.FOV, INSET.ASPECT, 0.01, 100);
    this.insetToggle = node.querySelector('.inset');
    this.eyes = []; // the eyes the views frame, once a clip shows (eyeAnchors)
    this.inset = null; // {anchor, local} once a clip shows (insetFraming)
    this.playing = false;
  }

  query() {
    const data = new FormData(this.form);
    const ocean = TRAITS.map((trait) => data.get(trait)).join('');
    const fields = ['seed', 'duration', 'model', 'blink_rate', 'gaze_range', 'pupil_offset'];
    return { ocean, ...Object.fromEntries(fields.map((field) => [field, data.get(field)])) };
  }

  say(text, isError = false) {
    this.message.textContent = text;
    this.message.classList.toggle('error', isError);
  }

  async generate(query = this.query()) {
    this.say(`sampling ${query.ocean}...`);
    const response = await fetch(`/api/sample?${new URLSearchParams(query)}`, {
      method: 'POST',
      headers: { 'X-Gazeexport-Token': document.querySelector('meta[name="gazeexport-token"]').content },
    });
    const result = await response.json();
    if (!response.ok) {
      this.say(result.error, true);
      return null;
    }
    try {
      this.show(await loader.loadAsync(`/api/clip/${result.id}.${result.play}`), result);
    } catch (error) {
      this.say(`the clip could not be shown: ${error.message || error}`, true);
      return null;
    }
    const made = `${result.code} from the ${result.model} model (${result.family}), seed ${query.seed}`;
    this.say(`${made}: ${result.track.time.at(-1).toFixed(1)} s`);
    return result;
  }

  show(gltf, result) {
    if (this.model) this.scene.remove(this.model);
    this.model = gltf.scene;
    this.scene.add(this.model);
    this.result = result;
    this.drawTraceOnce();
    this.clip = gltf.animations.at(-1); // the gaze: appended after a character's own animations
    this.mixer = new THREE.AnimationMixer(this.model);
    this.action = this.mixer.clipAction(this.clip);
    this.action.setLoop(THREE.LoopRepeat).play();
    this.duration = this.clip.duration;
    this.slider.max = String(this.duration);
    this.slider.disabled = this.playButton.disabled = this.framingButton.disabled = false;
    this.eyes = eyeAnchors(this.model, this.clip);
    this.frameView();
    this.inset = insetFraming(this.model, this.eyes, this.insetCamera);
    this.insetToggle.disabled = false;
    const links = this.node.querySelector('.downloads');
    links.replaceChildren('Download: ');
    for (const [fmt, name] of Object.entries(result.files)) {
      const link = document.createElement('a');
      link.href = `/api/clip/${result.id}.${fmt}`;
      link.download = name;
      link.textContent = name;
      links.append(link);
    }
    this.setPlaying(true);
  }

  frameView() {
    const view = framing(this.model, this.eyes, this.whole);
    this.camera.position.copy(view.position);
    this.camera.near = view.distance / 100;
    this.camera.far = view.distance * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(view.target);
    this.controls.update();
    this.framingButton.textContent = this.whole ? 'Face' : 'Whole body';
  }

  setPlaying(playing) {
    this.playing = playing && Boolean(this.mixer);
    this.playButton.textContent = this.playing ? 'Pause' : 'Play';
  }

  seek(time) {
    if (!this.mixer) return;
    this.mixer.setTime(time);
  }

  now() {
    return this.mixer ? this.action.time : 0;
  }

  frame(dt) {
    if (this.playing) this.mixer.update(dt);
    const t = this.now();
    if (this.mixer) {
      this.slider.value = String(t);
      this.clock.textContent = `${t.toFixed(2)} s`;
    }
    this.draw(this.insetToggle.checked);
    this.drawTrace(t);
  }

  // The inset's rectangle in canvas pixels, from the bottom left as setViewport takes it.
  insetRect() {
    const { width, height } = this.renderer.domElement;
    const w = Math.round(INSET.WIDTH * width);
    const h = Math.round(w / INSET.ASPECT);
    return { x: width - w - INSET.MARGIN, y: INSET.MARGIN, w, h };
  }

  // The inset's camera where the head now is: its pose in the head's frame, carried by the head.
  placeInset() {
    this.model.updateMatrixWorld(true);
    const world = new THREE.Matrix4().multiplyMatrices(this.inset.anchor.matrixWorld, this.inset.local);
    world.decompose(this.insetCamera.position, this.insetCamera.quaternion, new THREE.Vector3());
    this.insetCamera.updateMatrixWorld(true);
  }

  // The main view over the whole canvas, then (with inset) the eyes' close-up in its corner.
  draw(inset) {
    const { renderer } = this;
    const { width, height } = renderer.domElement;
    renderer.setScissorTest(false);
    renderer.setViewport(0, 0, width, height);
    renderer.render(this.scene, this.camera);
    if (!inset || !this.inset) return;
    this.placeInset();
    const { x, y, w, h } = this.insetRect();
    const b = INSET.BORDER;
    renderer.setScissorTest(true);
    renderer.setScissor(x - b, y - b, w + 2 * b, h + 2 * b);
    renderer.setClearColor(0xffffff, 1);
    renderer.clear();
    renderer.setScissor(x, y, w, h);
    renderer.setViewport(x, y, w, h);
    renderer.render(this.scene, this.insetCamera);
    renderer.setScissorTest(false);
    renderer.setViewport(0, 0, width, height);
  }

  // The trace is drawn once per clip (drawTraceOnce, into an offscreen canvas); each frame copies it
  // and adds the playhead.
  drawTrace(t) {
    const canvas = this.node.querySelector('canvas.trace');
    const g = canvas.getContext('2d');
    g.clearRect(0, 0, canvas.width, canvas.height);
    if (!this.trace) return;
    g.drawImage(this.trace, 0, 0);
    const x = (t / (this.result.track.time.at(-1) || 1)) * canvas.width;
    g.strokeStyle = '#b00020';
    g.beginPath();
    g.moveTo(x, 0);
    g.lineTo(x, canvas.height);
    g.stroke();
  }

  drawTraceOnce() {
    const { width, height } = this.node.querySelector('canvas.trace');
    this.trace = new OffscreenCanvas(width, height);
    const g = this.trace.getContext('2d');
    const track = this.result.track;
    const end = track.time.at(-1) || 1;
    const px = (time) => (time / end) * width;
    g.fillStyle = '#ccc'; // blinks shaded
    for (let i = 0; i < track.time.length; i++) {
      if (track.blink[i]) g.fillRect(px(track.time[i]), 0, Math.max(1, width / track.time.length), height);
    }
    const [lo, hi] = PUPIL_SCALE_MM; // one scale for both panels, so A and B compare
    const clamp = (v) => Math.min(1, Math.max(0, v));
    const scales = { x: clamp, y: clamp, pupil_mm: (v) => clamp((v - lo) / (hi - lo)) };
    for (const [channel, colour] of Object.entries(TRACE_COLOURS)) {
      g.strokeStyle = colour;
      g.beginPath();
      track.time.forEach((time, i) => {
        const y = height - 4 - scales[channel](track[channel][i]) * (height - 8);
        if (i) g.lineTo(px(time), y); else g.moveTo(px(time), y);
      });
      g.stroke();
    }
    let left = 4; // the key: each label in its line's colour
    for (const [label, colour] of [['x (0-1)', TRACE_COLOURS.x], ['y (0-1)', TRACE_COLOURS.y],
      [`pupil (${lo}-${hi} mm)`, TRACE_COLOURS.pupil_mm], ['blink', '#999']]) {
      g.fillStyle = colour;
      g.fillText(label, left, 12);
      left += g.measureText(label).width + 10;
    }
  }

  eyeRotations(time) {
    this.setPlaying(false);
    this.seek(time);
    this.model.updateMatrixWorld(true);
    const rotations = {};
    for (const eye of animatedObjects(this.model, this.clip).eyes) rotations[eye.name] = eye.quaternion.toArray();
    return rotations;
  }

  // The weights of the morph targets the clip moves at ``time``, by target name, where no eye joint turns
  // (for the tests).
  morphWeights(time) {
    this.setPlaying(false);
    this.seek(time);
    const weights = {};
    for (const mesh of animatedObjects(this.model, this.clip).meshes) {
      for (const [name, i] of Object.entries(mesh.morphTargetDictionary)) weights[name] = mesh.morphTargetInfluences[i];
    }
    return weights;
  }

  // The head canvas at ``time`` as 8-bit grey levels, every 2nd pixel of every 2nd row (for the tests):
  // the main view alone, drawn without the inset.
  pixels(time) {
    this.setPlaying(false);
    this.seek(time);
    this.draw(false);
    return this.grey(0, 0, this.renderer.domElement.width, this.renderer.domElement.height, 2);
  }

  // The inset at ``time`` as 8-bit grey levels, every pixel, row by row from its top (for the tests).
  insetPixels(time) {
    this.setPlaying(false);
    this.seek(time);
    this.draw(true);
    const { x, y, w, h } = this.insetRect();
    return this.grey(x, this.renderer.domElement.height - y - h, w, h, 1);
  }

  // The inset's rectangle and its border as 8-bit grey levels, every pixel, row by row from the top (for
  // the tests): the canvas as the page's own frame last drew it, or redrawn now with the inset or without
  // it (``inset`` true or false).
  cornerPixels(inset) {
    if (typeof inset === 'boolean') this.draw(inset);
    const { x, y, w, h } = this.insetRect();
    const b = INSET.BORDER;
    return this.grey(x - b, this.renderer.domElement.height - y - h - b, w + 2 * b, h + 2 * b, 1);
  }

  // Grey levels of the canvas's w x h pixels from (left, top), every ``step``th of every ``step``th row.
  grey(left, top, w, h, step) {
    const canvas = this.renderer.domElement;
    const grab = new OffscreenCanvas(canvas.width, canvas.height).getContext('2d');
    grab.drawImage(canvas, 0, 0);
    const { data } = grab.getImageData(left, top, w, h);
    const grey = [];
    for (let y = 0; y < h; y += step) {
      for (let x = 0; x < w; x += step) {
        const i = 4 * (y * w + x);
        grey.push(Math.round((data[i] + data[i + 1] + data[i + 2]) / 3));
      }
    }
    return grey;
  }

  // What the inset shows (for the tests): whether it is drawn, its rectangle (canvas pixels from the top
  // left), its camera (projection and world-to-camera matrices, column-major, and world position), the
  // eyes' world positions and where the camera puts them (NDC).
  insetView() {
    if (!this.inset) return null;
    this.placeInset();
    const { x, y, w, h } = this.insetRect();
    const camera = this.insetCamera;
    const eyes = faceOf(this.model, this.eyes).points;
    return {
      shown: this.insetToggle.checked,
      rect: [x, this.renderer.domElement.height - y - h, w, h],
      projection: camera.projectionMatrix.toArray(),
      view: camera.matrixWorldInverse.toArray(),
      position: camera.position.toArray(),
      eyes: eyes.map((p) => p.toArray()),
      ndc: eyes.map((p) => p.clone().project(camera).toArray()),
    };
  }

  // Turns the node the inset is fixed to (the head) by ``degrees`` about world up and moves it by
  // ``offset`` (world metres), as an animated head would (for the tests).
  moveHead(degrees, offset) {
    const head = this.inset.anchor;
    this.model.updateMatrixWorld(true);
    const pivot = head.getWorldPosition(new THREE.Vector3());
    const moved = new THREE.Matrix4().makeTranslation(pivot.clone().add(new THREE.Vector3(...offset)))
      .multiply(new THREE.Matrix4().makeRotationY(THREE.MathUtils.degToRad(degrees)))
      .multiply(new THREE.Matrix4().makeTranslation(pivot.clone().negate()))
      .multiply(head.matrixWorld);
    const local = head.parent ? head.parent.matrixWorld.clone().invert().multiply(moved) : moved;
    local.decompose(head.position, head.quaternion, head.scale);
    this.model.updateMatrixWorld(true);
  }
}

const panels = { A: new Panel('A'), B: new Panel('B') };
const errors = [];
window.addEventListener('error', (event) => errors.push(String(event.message)));
let last = performance.now();
function loop(now) {
  const dt = Math.min(0.1, (now - last) / 1000);
  last = now;
  for (const panel of Object.values(panels)) panel.frame(dt);
  requestAnimationFrame(loop);
}
requestAnimationFrame(loop);

window.gazeexportView = {
  errors,
  generate: (name, query) => panels[name].generate({ ...panels[name].query(), ...query }),
  eyeRotations: (name, time) => panels[name].eyeRotations(time),
  morphWeights: (name, time) => panels[name].morphWeights(time),
  pixels: (name, time) => panels[name].pixels(time),
  insetPixels: (name, time) => panels[name].insetPixels(time),
  cornerPixels: (name, inset) => panels[name].cornerPixels(inset),
  insetView: (name) => panels[name].insetView(),
  moveHead: (name, degrees, offset) => panels[name].moveHead(degrees, offset),
  message: (name) => ({ text: panels[name].message.textContent, error: panels[name].message.classList.contains('error') }),
  playing: (name) => panels[name].playing,
  now: (name) => panels[name].now(),
};
