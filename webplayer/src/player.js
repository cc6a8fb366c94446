// bvhtok view's player (data-spec/web-player.md). Reads the page's #bvhtok-data JSON: the clips as GLB files
// (the mannequin and its animation, base64), where each stands in the scene (metres, Y up), the speech (the
// #speech audio element) and the caption cues; plays them with three.js (THREE, GLTFLoader, OrbitControls
// are inlined before this script).
//
// The clock: while the speech plays, its currentTime is the time (so the motion follows the sound); without
// speech, or after it ends, the page's clock at the chosen speed. Play, pause, the scrubber and the speed
// drive both. State for tests and tools: document.body.dataset.{ready, readyMs, frame, time, audioTime,
// playing, rate, audioRate, caption}. URL hash: #frame=N or #t=SECONDS (start there), #speed=R, #play (start playing),
// #until=SECONDS (pause on reaching it).
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('bvhtok-data').textContent);
  const stage = document.getElementById('stage');
  const playButton = document.getElementById('play'), scrub = document.getElementById('scrub');
  const speed = document.getElementById('speed'), timeLabel = document.getElementById('time');
  const captionBox = document.getElementById('caption'), message = document.getElementById('message');
  const audio = document.getElementById('speech');
  const body = document.body.dataset;
  const fps = data.fps, lastFrame = Math.max(0, Math.round(data.seconds * fps));
  scrub.max = lastFrame;

  let time = 0, playing = false, rate = 1, lastNow = null, dragging = false, until = Infinity;
  const figures = [];  // {mixer, action, seconds, root, shadow, label, clip}

  function fail(text) {
    message.textContent = text;
    body.ready = 'error: ' + text;
  }

  // --- The scene: studio light, a floor fading into the background, a soft shadow under each figure.
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  } catch (e) {
    fail('this browser cannot draw WebGL: ' + e.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  stage.appendChild(renderer.domElement);
  const background = 0xf4f5f7;
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(background);
  scene.add(new THREE.HemisphereLight(0xf3f6ff, 0x5e5750, 0.85));
  const key = new THREE.DirectionalLight(0xfffaf2, 0.65);
  key.position.set(-0.4, 0.8, 0.6);
  scene.add(key);

  const low = new THREE.Vector3().fromArray(data.low), high = new THREE.Vector3().fromArray(data.high);
  const centre = low.clone().add(high).multiplyScalar(0.5);
  const floorY = Math.min(low.y, 0);

  function radialTexture(inner, outer) {
    const canvas = document.createElement('canvas');
    canvas.width = canvas.height = 128;
    const g = canvas.getContext('2d');
    const gradient = g.createRadialGradient(64, 64, 0, 64, 64, 64);
    gradient.addColorStop(0, inner);
    gradient.addColorStop(1, outer);
    g.fillStyle = gradient;
    g.fillRect(0, 0, 128, 128);
    return new THREE.CanvasTexture(canvas);
  }
  const floorRadius = Math.max(3, (high.x - low.x) * 0.75 + 2.5);
  const floor = new THREE.Mesh(new THREE.CircleGeometry(floorRadius, 64),
                               new THREE.MeshBasicMaterial({map: radialTexture('#dcdde2', '#f4f5f7')}));
  floor.rotation.x = -Math.PI / 2;
  floor.position.set(centre.x, floorY - 0.001, centre.z);
  scene.add(floor);
  const shadowTexture = radialTexture('rgba(40,40,48,0.55)', 'rgba(40,40,48,0)');

  // --- The camera: framed so the box around every body over the whole clip fits, orbit with the mouse.
  const camera = new THREE.PerspectiveCamera(30, 1, 0.01, 1000);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(centre);
  controls.enableDamping = false;
  const radians = Math.PI / 180;
  let direction = new THREE.Vector3(Math.sin(data.yaw * radians) * Math.cos(data.pitch * radians), Math.sin(data.pitch * radians),
                                    Math.cos(data.yaw * radians) * Math.cos(data.pitch * radians));

  // The distance along `direction` from the box centre that keeps all eight corners inside the view, 10 % to spare.
  function fitDistance() {
    const forward = direction.clone().negate();
    const right = new THREE.Vector3().crossVectors(forward, new THREE.Vector3(0, 1, 0));
    if (right.lengthSq() < 1e-9) right.set(1, 0, 0);
    right.normalize();
    const up = new THREE.Vector3().crossVectors(right, forward);
    const tanV = Math.tan(camera.fov / 2 * radians) * 0.9, tanH = tanV * camera.aspect;
    let distance = 0.1;
    for (let k = 0; k < 8; ++k) {
      const corner = new THREE.Vector3(k & 1 ? high.x : low.x, k & 2 ? high.y : low.y, k & 4 ? high.z : low.z).sub(centre);
      const x = corner.dot(right), y = corner.dot(up), z = corner.dot(direction);
      distance = Math.max(distance, z + Math.abs(x) / tanH, z + Math.abs(y) / tanV);
    }
    return distance;
  }
  function fit() {
    const width = stage.clientWidth || 640, height = stage.clientHeight || 480;
    renderer.setSize(width, height, false);
    camera.aspect = width / height;
    camera.updateProjectionMatrix();
    camera.position.copy(centre).addScaledVector(direction, fitDistance());
    camera.lookAt(centre);
    controls.update();
  }
  window.addEventListener('resize', () => {
    direction = camera.position.clone().sub(controls.target).normalize();
    fit();
  });

  // --- Time.
  function frameOf(t) { return Math.min(lastFrame, Math.round(t * fps)); }
  function pose(t) {
    time = Math.max(0, Math.min(t, data.seconds));
    for (const f of figures) {
      if (!f.action) continue;
      f.action.time = Math.min(time, f.seconds);  // a shorter clip holds its last pose
      f.mixer.update(0);
    }
  }
  function audioCovers(t) { return audio && isFinite(audio.duration) ? t < audio.duration : !!audio; }
  function startAudio() {
    if (!audio || !audioCovers(time)) return;
    audio.currentTime = time;
    audio.playbackRate = rate;
    const started = audio.play();
    if (started && started.catch) started.catch((e) => { message.textContent = 'the browser held the sound back (' + e.message + '): press play'; });
  }
  function play() {
    if (time >= data.seconds) pose(0);
    playing = true;
    lastNow = null;
    playButton.textContent = 'pause';
    startAudio();
  }
  function pause() {
    playing = false;
    playButton.textContent = 'play';
    if (audio && !audio.paused) {
      audio.pause();
      pose(audio.currentTime);  // the motion stops where the sound stopped
    }
  }
  function seek(t) {
    pose(t);
    if (audio) {
      if (audioCovers(time)) audio.currentTime = time;
      if (playing && audio.paused && audioCovers(time)) startAudio();
      if (!audioCovers(time)) audio.pause();
    }
  }
  playButton.onclick = () => (playing ? pause() : play());
  scrub.addEventListener('input', () => seek(Number(scrub.value) / fps));
  scrub.addEventListener('pointerdown', () => { dragging = true; });
  window.addEventListener('pointerup', () => { dragging = false; });
  speed.addEventListener('change', () => {
    rate = Number(speed.value);
    if (audio) audio.playbackRate = rate;
  });
  document.addEventListener('keydown', (e) => {
    if (e.key === ' ') { e.preventDefault(); playButton.onclick(); }
    if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
      e.preventDefault();
      pause();
      seek((frameOf(time) + (e.key === 'ArrowRight' ? 1 : -1)) / fps);
    }
  });

  function captionAt(t) {
    let text = '';
    for (const cue of data.captions) {
      if (cue[0] > t) break;
      text = cue[1];
    }
    return text;
  }

  function draw(now) {
    if (playing) {
      if (audio && !audio.paused && !audio.ended) {
        pose(audio.currentTime);  // the speech is the clock
      } else if (lastNow !== null) {
        pose(time + (now - lastNow) / 1000 * rate);
      }
      lastNow = now;
      if (time >= until) {  // #until=SECONDS: stop there once
        until = Infinity;
        pause();
      } else if (time >= data.seconds) {  // loop
        pose(0);
        startAudio();
      }
    }
    const frame = frameOf(time);
    if (!dragging) scrub.value = frame;
    timeLabel.textContent = 'frame ' + frame + ' / ' + lastFrame + '  ' + time.toFixed(2) + ' s';
    const caption = captionAt(time);
    if (captionBox.textContent !== caption) captionBox.textContent = caption;
    const width = stage.clientWidth, height = stage.clientHeight;
    for (const f of figures) {
      if (f.root) {
        const p = new THREE.Vector3();
        f.root.getWorldPosition(p);
        f.shadow.position.set(p.x, floorY + 0.002, p.z);
      }
      // The label at the top of the view, above the clip's column (as the video labels them).
      const anchor = new THREE.Vector3((f.clip.low[0] + f.clip.high[0]) / 2, f.clip.high[1], (f.clip.low[2] + f.clip.high[2]) / 2).project(camera);
      f.label.style.left = ((anchor.x + 1) / 2 * width) + 'px';
      f.label.style.top = '26px';
    }
    controls.update();
    renderer.render(scene, camera);
    body.frame = frame;
    body.time = time.toFixed(4);
    body.audioTime = audio ? audio.currentTime.toFixed(4) : '';
    body.playing = playing ? 'yes' : 'no';
    body.rate = rate;
    body.audioRate = audio ? audio.playbackRate : '';
    body.caption = caption;
    requestAnimationFrame(draw);
  }

  // --- The clips.
  function bytesOf(base64) {
    const text = atob(base64), bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
    return bytes.buffer;
  }
  function load(clip) {
    return new Promise((resolve, reject) => new THREE.GLTFLoader().parse(bytesOf(clip.glb), '', resolve, reject));
  }
  function addFigure(clip, gltf) {
    const root = gltf.scene;
    root.position.fromArray(clip.offset);
    let bone = null;
    root.traverse((o) => {
      if (o.isMesh) o.frustumCulled = false;  // skinned: the bind pose's bounds say nothing of the motion
      if (o.isBone && !bone) bone = o;
    });
    scene.add(root);
    const mixer = new THREE.AnimationMixer(root);
    let action = null;
    if (gltf.animations.length) {
      action = mixer.clipAction(gltf.animations[0]);
      action.play();
    }
    const shadow = new THREE.Mesh(new THREE.PlaneGeometry(0.9, 0.9),
                                  new THREE.MeshBasicMaterial({map: shadowTexture, transparent: true, depthWrite: false}));
    shadow.rotation.x = -Math.PI / 2;
    scene.add(shadow);
    const label = document.createElement('div');
    label.className = 'label';
    label.textContent = clip.label;
    stage.appendChild(label);
    figures.push({mixer: mixer, action: action, seconds: clip.seconds, root: bone, shadow: shadow, label: label, clip: clip});
  }

  function applyHash() {
    const options = {};
    for (const part of location.hash.replace(/^#/, '').split('&')) {
      if (!part) continue;
      const [name, value] = part.split('=');
      options[name] = value === undefined ? true : value;
    }
    if (options.speed && [...speed.options].some((o) => o.value === options.speed)) {
      speed.value = options.speed;
      speed.dispatchEvent(new Event('change'));
    }
    const start = options.frame !== undefined ? Number(options.frame) : options.t !== undefined ? Number(options.t) * fps : NaN;
    if (isFinite(start)) {
      scrub.value = Math.round(start);
      scrub.dispatchEvent(new Event('input'));
    }
    if (options.until !== undefined && isFinite(Number(options.until))) until = Number(options.until);
    if (options.play) play();
  }

  Promise.all(data.clips.map(load)).then((loaded) => {
    loaded.forEach((gltf, i) => addFigure(data.clips[i], gltf));
    fit();
    pose(0);
    applyHash();
    body.ready = 'clips=' + figures.length + ' frames=' + (lastFrame + 1);
    body.readyMs = performance.now().toFixed(1);
    requestAnimationFrame(draw);
  }, (e) => fail('cannot read a clip: ' + (e && e.message ? e.message : e)));
})();
