/* ARE's 3D view of a robot: a small WebGL viewer with no library and no network.
 *
 * The page holds the robot as binary glTF (robot.glb, as exports.glb writes it) in base64,
 * the text of a script element of type "application/octet-stream" and id ID (never run),
 * shown by a <canvas class="are-view" data-model="ID">; optionally a
 * <select class="are-view-choice" data-canvas="CANVAS_ID"> whose options' values are such
 * IDs (one canvas shows the chosen robot). Drag to turn the robot, use the
 * wheel to zoom, double-click to return to the first view (the previews' 3/4 view).
 *
 * It reads the part of glTF that exports.glb writes: nodes with matrices, triangle
 * primitives with indices, float positions, one base colour per material. Triangles are
 * shaded flat by a light beside the camera (0.35 + 0.65 cos, as exports.raster).
 * Once a robot is drawn, the canvas gets data-drawn="N triangles" (so does the page's
 * body); where WebGL is missing, data-error says why and the canvas is replaced by text.
 */
(function () {
  "use strict";

  function decodeBase64(text) {
    var chars = atob(text.replace(/\s+/g, "")), bytes = new Uint8Array(chars.length);
    for (var i = 0; i < chars.length; i++) bytes[i] = chars.charCodeAt(i);
    return bytes.buffer;
  }

  function multiply(a, b) {  // 4x4, column-major (glTF's order): a * b
    var out = new Array(16);
    for (var c = 0; c < 4; c++) {
      for (var r = 0; r < 4; r++) {
        var sum = 0;
        for (var k = 0; k < 4; k++) sum += a[k * 4 + r] * b[c * 4 + k];
        out[c * 4 + r] = sum;
      }
    }
    return out;
  }

  var IDENTITY = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  var TYPES = {5121: Uint8Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array};
  var SIZES = {SCALAR: 1, VEC3: 3};

  function toSrgb(c) {  // glTF colours are linear light; the page shows sRGB
    return c <= 0.0031308 ? 12.92 * c : 1.055 * Math.pow(c, 1 / 2.4) - 0.055;
  }

  /* The triangles of a GLB, unindexed, in glTF's axes: positions, flat normals and
   * colours (Float32Array, 3 per corner), the bounds' centre and radius. */
  function readGlb(buffer) {
    var view = new DataView(buffer);
    if (view.getUint32(0, true) !== 0x46546C67) throw new Error("not a GLB file");
    var jsonLength = view.getUint32(12, true);
    var gltf = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 20, jsonLength)));
    var bin = 20 + jsonLength + 8;
    function accessor(k) {
      var a = gltf.accessors[k], bufferView = gltf.bufferViews[a.bufferView];
      var Type = TYPES[a.componentType];
      var start = bin + (bufferView.byteOffset || 0) + (a.byteOffset || 0);
      return new Type(buffer.slice(start, start + a.count * SIZES[a.type] * Type.BYTES_PER_ELEMENT));
    }
    var positions = [], normals = [], colours = [];
    var low = [Infinity, Infinity, Infinity], high = [-Infinity, -Infinity, -Infinity];
    function addMesh(mesh, m) {
      mesh.primitives.forEach(function (primitive) {
        var points = accessor(primitive.attributes.POSITION), index = accessor(primitive.indices);
        var material = gltf.materials ? gltf.materials[primitive.material] : null;
        var factor = material ? material.pbrMetallicRoughness.baseColorFactor : [0.5, 0.5, 0.5];
        var rgb = factor.slice(0, 3).map(toSrgb);
        for (var t = 0; t + 2 < index.length; t += 3) {
          var corner = [];
          for (var j = 0; j < 3; j++) {
            var i = index[t + j] * 3, x = points[i], y = points[i + 1], z = points[i + 2];
            corner.push([m[0] * x + m[4] * y + m[8] * z + m[12],
                         m[1] * x + m[5] * y + m[9] * z + m[13],
                         m[2] * x + m[6] * y + m[10] * z + m[14]]);
          }
          var u = [0, 1, 2].map(function (a) { return corner[1][a] - corner[0][a]; });
          var v = [0, 1, 2].map(function (a) { return corner[2][a] - corner[0][a]; });
          var n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
          var length = Math.hypot(n[0], n[1], n[2]) || 1;
          corner.forEach(function (p) {
            for (var a = 0; a < 3; a++) {
              positions.push(p[a]); normals.push(n[a] / length); colours.push(rgb[a]);
              low[a] = Math.min(low[a], p[a]); high[a] = Math.max(high[a], p[a]);
            }
          });
        }
      });
    }
    function visit(k, parent) {
      var node = gltf.nodes[k], m = node.matrix ? multiply(parent, node.matrix) : parent;
      if (node.mesh !== undefined) addMesh(gltf.meshes[node.mesh], m);
      (node.children || []).forEach(function (child) { visit(child, m); });
    }
    gltf.scenes[gltf.scene || 0].nodes.forEach(function (k) { visit(k, IDENTITY); });
    var centre = [0, 1, 2].map(function (a) { return (low[a] + high[a]) / 2; });
    var radius = Math.hypot(high[0] - low[0], high[1] - low[1], high[2] - low[2]) / 2 || 1;
    return {positions: new Float32Array(positions), normals: new Float32Array(normals),
            colours: new Float32Array(colours), centre: centre, radius: radius,
            triangles: positions.length / 9};
  }

  var VERTEX = "attribute vec3 position, normal, colour; uniform mat4 transform;" +
    "uniform vec3 light; varying vec3 shade;" +
    "void main() { gl_Position = transform * vec4(position, 1.0);" +
    "  shade = colour * (0.35 + 0.65 * max(dot(normal, light), 0.0)); }";
  var FRAGMENT = "precision mediump float; varying vec3 shade;" +
    "void main() { gl_FragColor = vec4(shade, 1.0); }";

  function compile(gl, kind, source) {
    var shader = gl.createShader(kind);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
    return shader;
  }

  /* A camera looking at `centre` from azimuth/elevation (radians, about the robot's +z,
   * which is glTF's +Y) at `distance`: the clip transform (column-major) and the
   * direction towards the light (up and to the left of the camera). */
  function camera(state, aspect) {
    var ce = Math.cos(state.elevation), se = Math.sin(state.elevation);
    var ca = Math.cos(state.azimuth), sa = Math.sin(state.azimuth);
    var back = [ce * ca, se, -ce * sa];  // robot (x, y, z) is glTF (x, z, -y)
    var right = [-sa, 0, -ca];  // the robot frame's z x back: the camera's x axis
    var up = [back[1] * right[2] - back[2] * right[1], back[2] * right[0] - back[0] * right[2],
              back[0] * right[1] - back[1] * right[0]];
    var c = state.centre, d = state.distance;
    var eye = [c[0] + d * back[0], c[1] + d * back[1], c[2] + d * back[2]];
    function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
    var viewMatrix = [right[0], up[0], back[0], 0, right[1], up[1], back[1], 0,
                      right[2], up[2], back[2], 0, -dot(right, eye), -dot(up, eye), -dot(back, eye), 1];
    var near = Math.max(d - 2 * state.radius, d / 100), far = d + 2 * state.radius;
    var f = 1 / Math.tan(state.fov / 2);
    var projection = [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / (near - far), -1,
                      0, 0, 2 * far * near / (near - far), 0];
    var light = [0, 1, 2].map(function (a) { return 0.8 * back[a] + 0.45 * up[a] - 0.35 * right[a]; });
    var length = Math.hypot(light[0], light[1], light[2]);
    return {transform: multiply(projection, viewMatrix), light: light.map(function (x) { return x / length; })};
  }

  function Viewer(canvas) {
    var gl = canvas.getContext("webgl", {antialias: true, preserveDrawingBuffer: true});
    if (!gl) throw new Error("this browser has no WebGL");
    var program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
    this.gl = gl; this.program = program; this.canvas = canvas; this.buffers = {};
    this.state = null; this.pending = false;
    var self = this, drag = null;
    canvas.addEventListener("pointerdown", function (e) {
      drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener("pointermove", function (e) {
      if (!drag || !self.state) return;
      self.state.azimuth -= (e.clientX - drag[0]) * 0.01;
      self.state.elevation = Math.max(-1.55, Math.min(1.55, self.state.elevation + (e.clientY - drag[1]) * 0.01));
      drag = [e.clientX, e.clientY]; self.redraw();
    });
    canvas.addEventListener("pointerup", function () { drag = null; });
    canvas.addEventListener("wheel", function (e) {
      if (!self.state) return;
      e.preventDefault();
      self.state.distance *= Math.exp(Math.max(-1, Math.min(1, e.deltaY * 0.002)));
      self.redraw();
    }, {passive: false});
    canvas.addEventListener("dblclick", function () { if (self.model) self.show(self.model); });
  }

  Viewer.prototype.show = function (model) {
    var gl = this.gl;
    this.model = model;
    ["positions", "normals", "colours"].forEach(function (name) {
      var buffer = this.buffers[name] || (this.buffers[name] = gl.createBuffer());
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
      gl.bufferData(gl.ARRAY_BUFFER, model[name], gl.STATIC_DRAW);
    }, this);
    var fov = 0.5;  // radians, vertical
    this.state = {azimuth: -Math.PI / 3, elevation: 25 * Math.PI / 180, centre: model.centre,
                  radius: model.radius, fov: fov, distance: model.radius / Math.sin(fov / 2)};
    this.redraw();
  };

  Viewer.prototype.redraw = function () {
    var self = this;
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(function () { self.pending = false; self.draw(); });
  };

  Viewer.prototype.draw = function () {
    var gl = this.gl, canvas = this.canvas, ratio = window.devicePixelRatio || 1;
    var width = Math.max(1, Math.round(canvas.clientWidth * ratio));
    var height = Math.max(1, Math.round(canvas.clientHeight * ratio));
    if (canvas.width !== width || canvas.height !== height) { canvas.width = width; canvas.height = height; }
    gl.viewport(0, 0, width, height);
    gl.clearColor(1, 1, 1, 1);
    gl.enable(gl.DEPTH_TEST);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.useProgram(this.program);
    var view = camera(this.state, width / height), program = this.program;
    gl.uniformMatrix4fv(gl.getUniformLocation(program, "transform"), false, new Float32Array(view.transform));
    gl.uniform3fv(gl.getUniformLocation(program, "light"), view.light);
    [["positions", "position"], ["normals", "normal"], ["colours", "colour"]].forEach(function (pair) {
      var location = gl.getAttribLocation(program, pair[1]);
      gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers[pair[0]]);
      gl.enableVertexAttribArray(location);
      gl.vertexAttribPointer(location, 3, gl.FLOAT, false, 0, 0);
    }, this);
    gl.drawArrays(gl.TRIANGLES, 0, this.model.triangles * 3);
    canvas.dataset.drawn = document.body.dataset.drawn = this.model.triangles + " triangles";
  };

  function load(id) {
    var source = document.getElementById(id);
    if (!source) throw new Error("no robot " + id + " on the page");
    return readGlb(decodeBase64(source.textContent));
  }

  function start(canvas) {
    try {
      var viewer = new Viewer(canvas);
      viewer.show(load(canvas.dataset.model));
      document.querySelectorAll('select.are-view-choice[data-canvas="' + canvas.id + '"]').forEach(function (choice) {
        choice.addEventListener("change", function () { viewer.show(load(choice.value)); });
      });
    } catch (error) {
      canvas.dataset.error = document.body.dataset.error = String(error.message || error);
      var note = document.createElement("p");
      note.textContent = "The 3D view cannot be shown here (" + canvas.dataset.error + ").";
      canvas.replaceWith(note);
    }
  }

  document.querySelectorAll("canvas.are-view").forEach(start);
})();
