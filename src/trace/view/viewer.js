// tensile replay page: a canvas-2D renderer with its own perspective projection and a
// painter's sort (no library, no WebGL: it runs the same in a headless browser without a GPU).
// Data: #scene (scene.json) and #frames (positions in mm, tensions in 0.1 N), see
// src/trace/view/mod.rs. Status for tests: window.tensileStatus, mirrored into <pre id="status">.
(function () {
  "use strict";
  var status = (window.tensileStatus = {
    ready: false, framesDrawn: 0, frame: 0, frames: 0, time: 0, playing: false, errors: [],
  });
  var statusEl = document.getElementById("status");
  function mirror() {
    statusEl.textContent = JSON.stringify(status);
  }
  function pushError(msg) {
    status.errors.push(String(msg));
    mirror();
  }
  window.onerror = function (msg, src, line, col) {
    pushError(msg + " at " + (src || "?") + ":" + (line || 0) + ":" + (col || 0));
  };
  window.addEventListener("unhandledrejection", function (e) {
    pushError("unhandled rejection: " + (e.reason && e.reason.message ? e.reason.message : e.reason));
  });

  var STRUT = "rgb(240,140,0)", STRUT_LIGHT = "rgb(255,200,120)", PATH = "rgb(194,37,92)";
  var SKY = [223, 231, 238];
  var VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];

  var scene = JSON.parse(document.getElementById("scene").textContent);
  var F = JSON.parse(document.getElementById("frames").textContent);
  var N = F.t.length;
  status.frames = N;
  var T = scene.terrain;
  var tEnd = F.t[N - 1];

  var q = new URLSearchParams(location.search);
  var num = function (k, d) { var v = parseFloat(q.get(k)); return isFinite(v) ? v : d; };
  var speed = Math.min(4, Math.max(0.25, num("speed", 1)));
  var playing = q.get("autoplay") !== "0";
  var playT = Math.min(tEnd, Math.max(F.t[0], num("t", F.t[0])));
  var follow = q.get("follow") !== "0";

  // The tension colour scale: 0 to a round number above the 99th percentile of the run's
  // tensions (brief peaks above it show in the top colour).
  var all = [];
  F.tension.forEach(function (row) { row.forEach(function (v) { all.push(v); }); });
  all.sort(function (a, b) { return a - b; });
  var tMax = niceCeil(Math.max(10, all[Math.floor(0.99 * (all.length - 1))] || 0) / 10);
  all = null;
  function niceCeil(x) {
    var p = Math.pow(10, Math.floor(Math.log10(x))), m = x / p;
    var steps = [1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10];
    for (var i = 0; i < steps.length; i++) if (m <= steps[i] + 1e-9) return steps[i] * p;
    return 10 * p;
  }
  function viridis(s) {
    s = Math.min(1, Math.max(0, s)) * (VIRIDIS.length - 1);
    var i = Math.min(VIRIDIS.length - 2, Math.floor(s)), f = s - i, a = VIRIDIS[i], b = VIRIDIS[i + 1];
    return "rgb(" + [0, 1, 2].map(function (c) { return Math.round(a[c] + (b[c] - a[c]) * f); }).join(",") + ")";
  }

  // Vectors.
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function unit(a) { var n = Math.sqrt(dot(a, a)) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }

  // Frame data in metres.
  function node(k, i) { var r = F.nodes[k]; return [r[3 * i] / 1000, r[3 * i + 1] / 1000, r[3 * i + 2] / 1000]; }
  function m3(v) { return [v[0] / 1000, v[1] / 1000, v[2] / 1000]; }
  function frameAt(t) {
    var lo = 0, hi = N - 1;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (F.t[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
    return lo;
  }

  // Terrain height (bilinear in the grid; clamped at its edges).
  function height(x, z) {
    var u = Math.min(T.nx - 1.001, Math.max(0, (x - T.x0) / T.cell));
    var v = Math.min(T.nz - 1.001, Math.max(0, (z - T.z0) / T.cell));
    var j = Math.floor(u), i = Math.floor(v), fu = u - j, fv = v - i, h = T.heights;
    var a = h[i * T.nx + j] * (1 - fu) + h[i * T.nx + j + 1] * fu;
    var b = h[(i + 1) * T.nx + j] * (1 - fu) + h[(i + 1) * T.nx + j + 1] * fu;
    return (a * (1 - fv) + b * fv) / 1000;
  }

  // Camera: orbit (yaw, pitch, distance) about a target; perspective projection.
  var cam = {};
  function resetCamera() {
    cam.yaw = 0.45; cam.pitch = 0.36; cam.dist = 3.0; cam.target = m3(F.com[frameAt(playT)]);
  }
  resetCamera();
  var canvas = document.getElementById("view"), ctx = canvas.getContext("2d");
  var W = 0, H = 0, view = {};
  function resize() {
    var dpr = window.devicePixelRatio || 1;
    W = canvas.clientWidth || window.innerWidth; H = canvas.clientHeight || window.innerHeight;
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    dirty = true;
  }
  function setupView() {
    var cp = Math.cos(cam.pitch), t = cam.target;
    var eye = [t[0] + cam.dist * cp * Math.sin(cam.yaw), t[1] + cam.dist * Math.sin(cam.pitch), t[2] + cam.dist * cp * Math.cos(cam.yaw)];
    var f = unit(sub(t, eye)), r = unit(cross(f, [0, 1, 0]));
    view = { eye: eye, f: f, r: r, u: cross(r, f), focal: 0.5 * H / Math.tan((50 * Math.PI) / 360), cx: W / 2, cy: H * 0.45 };
  }
  function proj(p) {
    var d = sub(p, view.eye), z = dot(d, view.f);
    if (z < 0.05) return null;
    return [view.cx + (view.focal * dot(d, view.r)) / z, view.cy - (view.focal * dot(d, view.u)) / z, z];
  }

  function drawSky() {
    var g = ctx.createLinearGradient(0, 0, 0, H);
    g.addColorStop(0, "rgb(170,195,220)"); g.addColorStop(1, "rgb(" + SKY.join(",") + ")");
    ctx.fillStyle = g; ctx.fillRect(0, 0, W, H);
  }

  // Terrain: shaded quads (1 m checker), far to near; fogged with distance.
  var LIGHT = unit([0.4, 1, 0.3]);
  function drawTerrain() {
    var P = [], quads = [], h = T.heights, nx = T.nx;
    for (var i = 0; i < T.nz; i++)
      for (var j = 0; j < nx; j++) P.push(proj([T.x0 + j * T.cell, h[i * nx + j] / 1000, T.z0 + i * T.cell]));
    for (i = 0; i + 1 < T.nz; i++) {
      for (j = 0; j + 1 < nx; j++) {
        var a = P[i * nx + j], b = P[i * nx + j + 1], c = P[(i + 1) * nx + j + 1], d = P[(i + 1) * nx + j];
        if (!a || !b || !c || !d) continue;
        var minx = Math.min(a[0], b[0], c[0], d[0]), maxx = Math.max(a[0], b[0], c[0], d[0]);
        var miny = Math.min(a[1], b[1], c[1], d[1]), maxy = Math.max(a[1], b[1], c[1], d[1]);
        if (maxx < 0 || minx > W || maxy < 0 || miny > H) continue;
        quads.push([(a[2] + b[2] + c[2] + d[2]) / 4, i, j, a, b, c, d]);
      }
    }
    quads.sort(function (p, q2) { return q2[0] - p[0]; });
    for (var k = 0; k < quads.length; k++) {
      var qd = quads[k]; i = qd[1]; j = qd[2];
      var hx = (h[i * nx + j + 1] - h[i * nx + j]) / 1000, hz = (h[(i + 1) * nx + j] - h[i * nx + j]) / 1000;
      var n = unit([-hx, T.cell, -hz]), shade = 0.55 + 0.45 * Math.max(0, dot(n, LIGHT));
      var xc = T.x0 + (j + 0.5) * T.cell, zc = T.z0 + (i + 0.5) * T.cell;
      var base = (Math.floor(xc) + Math.floor(zc)) & 1 ? [150, 170, 128] : [132, 153, 112];
      var fog = Math.min(0.75, Math.max(0, (qd[0] - 5) / 25));
      var col = [0, 1, 2].map(function (ch) { return Math.round(base[ch] * shade * (1 - fog) + SKY[ch] * fog); });
      ctx.fillStyle = ctx.strokeStyle = "rgb(" + col.join(",") + ")";
      ctx.lineWidth = 0.6;
      ctx.beginPath();
      ctx.moveTo(qd[3][0], qd[3][1]); ctx.lineTo(qd[4][0], qd[4][1]); ctx.lineTo(qd[5][0], qd[5][1]); ctx.lineTo(qd[6][0], qd[6][1]);
      ctx.closePath(); ctx.fill(); ctx.stroke();
    }
    T.boxes.forEach(drawBox);
  }
  function drawBox(b) {
    var c = b.center, e = b.half_extents, y = (b.yaw_deg * Math.PI) / 180, cs = Math.cos(y), sn = Math.sin(y);
    var corner = function (sx, sy, sz) {
      var x = sx * e[0], z = sz * e[2];
      return [c[0] + cs * x + sn * z, c[1] + sy * e[1], c[2] - sn * x + cs * z];
    };
    var faces = [[[-1, 1, -1], [1, 1, -1], [1, 1, 1], [-1, 1, 1]], [[-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]],
      [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]], [[1, -1, -1], [1, -1, 1], [1, 1, 1], [1, 1, -1]],
      [[-1, -1, -1], [-1, -1, 1], [-1, 1, 1], [-1, 1, -1]]];
    var polys = faces.map(function (fc) { return fc.map(function (s) { return proj(corner(s[0], s[1], s[2])); }); })
      .filter(function (p) { return p.every(Boolean); })
      .map(function (p) { return [p.reduce(function (s, v) { return s + v[2]; }, 0) / 4, p]; })
      .sort(function (a, b2) { return b2[0] - a[0]; });
    polys.forEach(function (pp) {
      ctx.fillStyle = "rgb(150,140,130)"; ctx.strokeStyle = "rgb(90,85,80)"; ctx.lineWidth = 1;
      ctx.beginPath(); pp[1].forEach(function (v, i) { if (i) ctx.lineTo(v[0], v[1]); else ctx.moveTo(v[0], v[1]); });
      ctx.closePath(); ctx.fill(); ctx.stroke();
    });
  }

  function line(a, b, width, color) {
    ctx.strokeStyle = color; ctx.lineWidth = width;
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }
  function onGround(p) { return proj([p[0], height(p[0], p[2]) + 0.004, p[2]]); }

  // Shadows of the struts and the payload, and the centre-of-mass track so far, on the ground.
  function drawGroundMarks(k) {
    ctx.lineCap = "round";
    scene.struts.forEach(function (s) {
      var a = onGround(node(k, s[0])), b = onGround(node(k, s[1]));
      if (a && b) line(a, b, Math.max(2, (view.focal * 2 * scene.strut_radius) / a[2]), "rgba(40,50,30,0.28)");
    });
    ctx.strokeStyle = PATH; ctx.lineWidth = 2.5; ctx.beginPath();
    var open = false;
    for (var i = 0; i <= k; i++) {
      var p = onGround(m3(F.com[i]));
      if (!p) { open = false; continue; }
      if (open) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]);
      open = true;
    }
    ctx.stroke();
  }

  // The robot: struts, strings and payload sorted far to near.
  function drawRobot(k) {
    var items = [], pay = m3(F.payload[k]), pp = proj(pay);
    var end = function (i, other) {
      if (i >= 0) return node(k, i);
      var n = node(k, other), d = unit(sub(n, pay)), r = scene.anchor_radius;
      return [pay[0] + d[0] * r, pay[1] + d[1] * r, pay[2] + d[2] * r];
    };
    scene.struts.forEach(function (s) {
      var a = proj(node(k, s[0])), b = proj(node(k, s[1]));
      if (!a || !b) return;
      items.push([(a[2] + b[2]) / 2, function () {
        var w = Math.max(3, (view.focal * 2 * scene.strut_radius) / ((a[2] + b[2]) / 2));
        line(a, b, w, STRUT);
        line(a, b, Math.max(1, w * 0.3), STRUT_LIGHT);
      }]);
    });
    scene.strings.forEach(function (s, i) {
      var a = proj(end(s[0], s[1])), b = proj(end(s[1], s[0]));
      if (!a || !b) return;
      var ten = F.tension[k][i] / 10;
      items.push([(a[2] + b[2]) / 2 - 0.001, function () {
        var w = Math.max(1.2, (view.focal * 0.008) / ((a[2] + b[2]) / 2));
        line(a, b, w, ten > 0 ? viridis(ten / tMax) : "rgba(120,120,120,0.7)");
      }]);
    });
    if (pp) {
      items.push([pp[2], function () {
        var r = Math.max(3, (view.focal * scene.payload_radius) / pp[2]);
        var g = ctx.createRadialGradient(pp[0] - r / 3, pp[1] - r / 3, r / 8, pp[0], pp[1], r);
        g.addColorStop(0, "rgb(235,240,250)"); g.addColorStop(1, "rgb(70,90,130)");
        ctx.fillStyle = g; ctx.beginPath(); ctx.arc(pp[0], pp[1], r, 0, 2 * Math.PI); ctx.fill();
      }]);
    }
    items.sort(function (a, b) { return b[0] - a[0]; });
    ctx.lineCap = "round";
    items.forEach(function (it) { it[1](); });
  }

  function drawLegend() {
    var x = W - 62, y0 = 60, h = Math.min(180, H * 0.35);
    ctx.fillStyle = "rgba(255,255,255,0.8)"; ctx.fillRect(x - 8, y0 - 26, 62, h + 44);
    for (var i = 0; i < h; i++) { ctx.fillStyle = viridis(1 - i / h); ctx.fillRect(x, y0 + i, 12, 1.5); }
    ctx.fillStyle = "#222"; ctx.font = "11px system-ui, sans-serif"; ctx.textBaseline = "middle";
    ctx.fillText("tension", x - 4, y0 - 15);
    [0, 0.5, 1].forEach(function (s) { ctx.fillText(String(Math.round(tMax * s)) + " N", x + 16, y0 + h * (1 - s)); });
  }

  var timeEl = document.getElementById("time"), slider = document.getElementById("slider");
  var playBtn = document.getElementById("play");
  slider.max = String(N - 1);
  document.getElementById("subtitle").textContent = [F.caption, "terrain: " + T.description].filter(Boolean).join(" · ");

  function draw(k) {
    if (follow) cam.target = m3(F.com[k]);
    setupView();
    drawSky();
    drawTerrain();
    drawGroundMarks(k);
    drawRobot(k);
    drawLegend();
    timeEl.textContent = "t = " + F.t[k].toFixed(2) + " / " + tEnd.toFixed(2) + " s";
    if (document.activeElement !== slider) slider.value = String(k);
  }

  var dirty = true, lastWall = null, lastDraw = -1e9;
  function tick() {
    var now = performance.now();
    if (playing && lastWall !== null) {
      playT += (Math.min(250, now - lastWall) / 1000) * speed;
      if (playT >= tEnd) { playT = tEnd; setPlaying(false); }
      dirty = true;
    }
    lastWall = now;
    if (!dirty) return;
    dirty = false;
    var k = frameAt(playT);
    try {
      draw(k);
      status.framesDrawn++;
      status.ready = true;
    } catch (e) {
      pushError("draw: " + (e && e.stack ? e.stack : e));
    }
    lastDraw = now;
    status.frame = k; status.time = F.t[k]; status.playing = playing;
    mirror();
  }
  function setPlaying(p) {
    if (p && playT >= tEnd) playT = F.t[0];
    playing = p; playBtn.textContent = p ? "pause" : "play"; dirty = true;
  }

  // Controls.
  playBtn.addEventListener("click", function () { setPlaying(!playing); });
  var speedSel = document.getElementById("speed");
  var best = Array.prototype.reduce.call(speedSel.options, function (b, o) {
    return Math.abs(o.value - speed) < Math.abs(b.value - speed) ? o : b; });
  best.selected = true; speed = parseFloat(best.value);
  speedSel.addEventListener("change", function () { speed = parseFloat(speedSel.value); });
  slider.addEventListener("input", function () { playT = F.t[parseInt(slider.value, 10)]; dirty = true; });
  var followBox = document.getElementById("follow");
  followBox.checked = follow;
  followBox.addEventListener("change", function () { follow = followBox.checked; dirty = true; });
  document.getElementById("reset").addEventListener("click", function () { resetCamera(); dirty = true; });
  window.addEventListener("keydown", function (e) {
    if (e.target && e.target.tagName === "SELECT") return;
    var k = frameAt(playT);
    if (e.key === " ") { setPlaying(!playing); e.preventDefault(); }
    else if (e.key === "ArrowRight") { playT = F.t[Math.min(N - 1, k + 1)]; dirty = true; e.preventDefault(); }
    else if (e.key === "ArrowLeft") { playT = F.t[Math.max(0, k - 1)]; dirty = true; e.preventDefault(); }
    else if (e.key === "f") { follow = !follow; followBox.checked = follow; dirty = true; }
    else if (e.key === "r") { resetCamera(); dirty = true; }
  });
  var drag = null;
  canvas.addEventListener("pointerdown", function (e) {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
    canvas.classList.add("dragging");
    if (canvas.setPointerCapture) canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan && !follow) {
      var s = cam.dist / view.focal, fg = unit([view.f[0], 0, view.f[2]]), t = cam.target;
      cam.target = [t[0] - s * dx * view.r[0] + s * dy * fg[0], t[1], t[2] - s * dx * view.r[2] + s * dy * fg[2]];
    } else {
      cam.yaw -= dx * 0.008;
      cam.pitch = Math.min(1.5, Math.max(0.03, cam.pitch + dy * 0.008));
    }
    dirty = true;
  });
  function endDrag() { drag = null; canvas.classList.remove("dragging"); }
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  canvas.addEventListener("wheel", function (e) {
    cam.dist = Math.min(80, Math.max(0.4, cam.dist * Math.exp(e.deltaY * 0.0015)));
    dirty = true; e.preventDefault();
  }, { passive: false });
  window.addEventListener("resize", resize);

  // requestAnimationFrame drives the page; a timer stands in where it does not fire (a
  // hidden tab, a headless browser).
  function raf() { tick(); requestAnimationFrame(raf); }
  resize();
  setPlaying(playing);
  tick();
  requestAnimationFrame(raf);
  setInterval(function () { if (performance.now() - lastDraw > 40) tick(); }, 33);
})();
