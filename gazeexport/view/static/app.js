// gazeexport view: two panels (A, B), each samples a clip from the server (/api/sample) and
// plays it on the head or the user's character with three.js, looping, with play/pause, a time
// slider, the track's trace and the clip's downloads. The camera frames the eyes the clip turns,
// from the side the face is on, and orbits and zooms (OrbitControls); "Whole body" frames it all.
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

// Where the camera stands and what it looks at: the face (the eyes centred, seen along the character's
// forward: perpendicular to the line between the eyes and to up, as the mapping takes it, on the side
// the face is on, so a VRM 0.x character facing -Z is seen from the front) or the whole character.
function framing(model, clip, whole) {
  model.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(model, true);
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3());
  const { eyes, meshes } = animatedObjects(model, clip);
  const points = eyes.length
    ? eyes.map((eye) => eye.getWorldPosition(new THREE.Vector3()))
    : meshes.map((mesh) => new THREE.Box3().setFromObject(mesh, true).getCenter(new THREE.Vector3()));
  const face = points.length ? points.reduce((sum, p) => sum.add(p), new THREE.Vector3()).divideScalar(points.length) : centre;
  const outward = new THREE.Vector3(face.x - centre.x, 0, face.z - centre.z);
  const front = eyes.length > 1 ? new THREE.Vector3().subVectors(points[0], points[1]).cross(new THREE.Vector3(0, 1, 0)) : outward.clone();
  front.y = 0;
  if (front.length() < 1e-6) front.set(0, 0, 1);
  front.normalize();
  if (front.dot(outward) < 0) front.negate();
  const spacing = eyes.length > 1 ? points[0].distanceTo(points[1]) : EYE_SPACING_M;
  const target = whole ? centre : face;
  const halfHeight = whole ? 0.6 * Math.max(size.x, size.y) : FACE_HALF_HEIGHT * Math.max(spacing, 1e-3);
  const distance = halfHeight / Math.tan(THREE.MathUtils.degToRad(15)) + (whole ? Math.max(size.x, size.z) / 2 : 0);
  return { target, position: target.clone().addScaledVector(front, distance), distance };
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
    this.playing = false;
  }

  query() {
    const data = new FormData(this.form);
    const ocean = TRAITS.map((trait) => data.get(trait)).join('');
    return { ocean, seed: data.get('seed'), duration: data.get('duration'), model: data.get('model') };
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
    this.frameView();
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
    const view = framing(this.model, this.clip, this.whole);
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
    this.renderer.render(this.scene, this.camera);
    this.drawTrace(t);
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

  // The head canvas at ``time`` as 8-bit grey levels, every 2nd pixel of every 2nd row (for the tests).
  pixels(time) {
    this.setPlaying(false);
    this.seek(time);
    this.renderer.render(this.scene, this.camera);
    const canvas = this.renderer.domElement;
    const grab = new OffscreenCanvas(canvas.width, canvas.height).getContext('2d');
    grab.drawImage(canvas, 0, 0);
    const { data } = grab.getImageData(0, 0, canvas.width, canvas.height);
    const grey = [];
    for (let y = 0; y < canvas.height; y += 2) {
      for (let x = 0; x < canvas.width; x += 2) {
        const i = 4 * (y * canvas.width + x);
        grey.push(Math.round((data[i] + data[i + 1] + data[i + 2]) / 3));
      }
    }
    return grey;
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
  pixels: (name, time) => panels[name].pixels(time),
  message: (name) => ({ text: panels[name].message.textContent, error: panels[name].message.classList.contains('error') }),
  playing: (name) => panels[name].playing,
  now: (name) => panels[name].now(),
};
