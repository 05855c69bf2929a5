// The 3D viewer of report.html (issue 20): the run's hair, head, query strands, X_h and camera
// centres, drawn with three.js (a classic script, so that the page works from file://, where
// browsers refuse ES modules). The data comes from report/viewer-data.js as base64 arrays.
// Drag: orbit; wheel: zoom; double-click: the first view again. window.hairViewer.drawnPixels()
// counts the canvas pixels that are not background (the browser test reads it).
(function () {
  'use strict';
  var status = document.getElementById('viewer-status');
  var host = document.getElementById('viewer');
  function say(text) { if (status) status.textContent = text; }
  var data = window.HAIR_REPORT_DATA;
  if (!host || !data) { say('No 3D data in this report.'); return; }
  if (!window.THREE) { say('The 3D viewer needs report/three.min.js, which was not found when the report was written (scripts/install-deps.sh installs three.js).'); return; }
  var THREE = window.THREE;

  function decode(base64, Type) {
    var text = atob(base64), bytes = new Uint8Array(text.length);
    for (var i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
    return new Type(bytes.buffer);
  }
  // Strands as line segments: positions (x y z per vertex) and the first vertex of each strand.
  function strandLines(layer, defaultColour) {
    var positions = decode(layer.positions, Float32Array), offsets = decode(layer.offsets, Uint32Array);
    var indices = [];
    for (var s = 0; s + 1 < offsets.length; ++s)
      for (var v = offsets[s]; v + 1 < offsets[s + 1]; ++v) indices.push(v, v + 1);
    var geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    geometry.setIndex(indices);
    var material;
    if (layer.colours) {
      geometry.setAttribute('color', new THREE.BufferAttribute(decode(layer.colours, Float32Array), 3));
      material = new THREE.LineBasicMaterial({vertexColors: true});
    } else {
      material = new THREE.LineBasicMaterial({color: defaultColour});
    }
    return new THREE.LineSegments(geometry, material);
  }
  function triangleMesh(layer, material) {
    var geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(decode(layer.positions, Float32Array), 3));
    if (layer.colours) {  // The fitted head's texture, at its vertices (linear RGB).
      geometry.setAttribute('color', new THREE.BufferAttribute(decode(layer.colours, Float32Array), 3));
      material.vertexColors = true;
      material.color.set(0xffffff);
    }
    geometry.setIndex(new THREE.BufferAttribute(decode(layer.triangles, Uint32Array), 1));
    geometry.computeVertexNormals();
    return new THREE.Mesh(geometry, material);
  }

  var renderer;
  try {
    renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  } catch (e) {
    say('This browser could not start WebGL, so the 3D view is off (' + e.message + ').');
    return;
  }
  renderer.outputEncoding = THREE.sRGBEncoding;  // The hair's colours are linear RGB.
  var background = new THREE.Color(0xf2f2f2);
  renderer.setClearColor(background);
  host.appendChild(renderer.domElement);

  var scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x606060, 0.8));
  var key = new THREE.DirectionalLight(0xffffff, 0.7);
  key.position.set(0.4, 0.8, 0.6);
  scene.add(key);

  var layers = {};
  if (data.head) layers.head = triangleMesh(data.head, new THREE.MeshStandardMaterial({color: 0xd9a58c, roughness: 0.8}));
  if (data.hair) layers.hair = strandLines(data.hair, 0x4a3020);
  if (data.query) layers.query = strandLines(data.query, 0xd01010);
  if (data.hair_hull) layers.hair_hull = triangleMesh(data.hair_hull, new THREE.MeshStandardMaterial({color: 0x3070e0, transparent: true, opacity: 0.25, depthWrite: false}));
  if (data.cameras) {
    var cameraGeometry = new THREE.BufferGeometry();
    cameraGeometry.setAttribute('position', new THREE.BufferAttribute(decode(data.cameras.positions, Float32Array), 3));
    layers.cameras = new THREE.Points(cameraGeometry, new THREE.PointsMaterial({color: 0x109030, size: 6, sizeAttenuation: false}));
  }
  Object.keys(layers).forEach(function (name) {
    var box = document.getElementById('layer-' + name);
    if (box) {
      layers[name].visible = box.checked;
      box.addEventListener('change', function () { layers[name].visible = box.checked; draw(); });
    }
    scene.add(layers[name]);
  });

  // The orbit: around the hair's centre, starting from the front (+z in the head frame), y up.
  var centre = new THREE.Vector3().fromArray(data.centre), radius = data.radius;
  var camera = new THREE.PerspectiveCamera(35, 1, radius * 0.05, radius * 40);
  var view = {azimuth: 0, elevation: 0.15, distance: radius * 3.4};
  var first = {azimuth: view.azimuth, elevation: view.elevation, distance: view.distance};
  function place() {
    var c = Math.cos(view.elevation);
    camera.position.set(centre.x + view.distance * c * Math.sin(view.azimuth), centre.y + view.distance * Math.sin(view.elevation),
                        centre.z + view.distance * c * Math.cos(view.azimuth));
    camera.lookAt(centre);
  }
  function resize() {
    var width = host.clientWidth || 640, height = Math.round(width * 0.75);
    renderer.setSize(width, height);
    camera.aspect = width / height;
    camera.updateProjectionMatrix();
  }
  function draw() { place(); renderer.render(scene, camera); }

  var dragging = null;
  renderer.domElement.addEventListener('pointerdown', function (e) { dragging = {x: e.clientX, y: e.clientY}; renderer.domElement.setPointerCapture(e.pointerId); });
  renderer.domElement.addEventListener('pointerup', function () { dragging = null; });
  renderer.domElement.addEventListener('pointermove', function (e) {
    if (!dragging) return;
    view.azimuth -= (e.clientX - dragging.x) * 0.01;
    view.elevation = Math.max(-1.5, Math.min(1.5, view.elevation + (e.clientY - dragging.y) * 0.01));
    dragging = {x: e.clientX, y: e.clientY};
    draw();
  });
  renderer.domElement.addEventListener('wheel', function (e) {
    e.preventDefault();
    view.distance = Math.max(radius * 0.5, Math.min(radius * 20, view.distance * Math.exp(e.deltaY * 0.001)));
    draw();
  }, {passive: false});
  renderer.domElement.addEventListener('dblclick', function () { view.azimuth = first.azimuth; view.elevation = first.elevation; view.distance = first.distance; draw(); });
  window.addEventListener('resize', function () { resize(); draw(); });

  resize();
  draw();
  say('Drag to turn, wheel to zoom, double-click for the front view.');

  window.hairViewer = {
    // Pixels of the canvas that differ from the background (the drawing buffer is preserved).
    drawnPixels: function () {
      draw();
      var gl = renderer.getContext(), w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      var pixels = new Uint8Array(w * h * 4);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
      var bg = [Math.round(background.r * 255), Math.round(background.g * 255), Math.round(background.b * 255)], drawn = 0;
      for (var i = 0; i < pixels.length; i += 4)
        if (Math.abs(pixels[i] - bg[0]) + Math.abs(pixels[i + 1] - bg[1]) + Math.abs(pixels[i + 2] - bg[2]) > 24) ++drawn;
      return {drawn: drawn, total: w * h};
    },
    turn: function (azimuthRadians) { view.azimuth = azimuthRadians; draw(); }
  };
})();
