// viewplan 3-D viewer: a small painter's-algorithm renderer on a 2-D canvas (no
// WebGL, no libraries, no network). Reads the JSON in <script id="viewplan-scene">:
//   triangles: [[x0,y0,z0, x1,y1,z1, x2,y2,z2, colourIndex], ...] (world, metres)
//   colours: ["#rrggbb", ...]; lines: [{points: [[x,y,z], ...], colour, width, dash}]
//   centre: [x,y,z]; radius: metres; light: [x,y,z] (unit, world)
// Drag: orbit; shift-drag or right-drag: pan; wheel: zoom; double-click: reset.
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("viewplan-scene").textContent);
  const canvas = document.getElementById("viewplan-canvas");
  const context = canvas.getContext("2d");
  const rgb = data.colours.map((hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16)));
  const initial = { azimuth: -2.0, elevation: 0.5, distance: 2.0 * data.radius, centre: data.centre.slice() };
  let view = JSON.parse(JSON.stringify(initial));

  // Per-triangle world normal shading, computed once.
  const shaded = data.triangles.map((t) => {
    const u = [t[3] - t[0], t[4] - t[1], t[5] - t[2]];
    const v = [t[6] - t[0], t[7] - t[1], t[8] - t[2]];
    const n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    const length = Math.hypot(n[0], n[1], n[2]) || 1;
    const light = Math.abs(n[0] * data.light[0] + n[1] * data.light[1] + n[2] * data.light[2]) / length;
    const shade = 0.55 + 0.45 * light;
    const c = rgb[t[9]];
    return "rgb(" + c.map((x) => Math.round(x * shade)).join(",") + ")";
  });

  function basis() {
    // Eye on a sphere round the centre; returns the eye and camera axes (world).
    const ce = Math.cos(view.elevation), se = Math.sin(view.elevation);
    const back = [ce * Math.cos(view.azimuth), ce * Math.sin(view.azimuth), se];
    const eye = view.centre.map((c, i) => c + view.distance * back[i]);
    const right = [-Math.sin(view.azimuth), Math.cos(view.azimuth), 0];
    const up = [back[1] * right[2] - back[2] * right[1], back[2] * right[0] - back[0] * right[2],
      back[0] * right[1] - back[1] * right[0]];
    return { eye, right, up, back };
  }

  function projector() {
    const { eye, right, up, back } = basis();
    const focal = 0.5 * Math.min(canvas.width, canvas.height) / Math.tan(0.35);
    const cx = canvas.width / 2, cy = canvas.height / 2;
    return function (x, y, z) {
      const d = [x - eye[0], y - eye[1], z - eye[2]];
      const depth = -(d[0] * back[0] + d[1] * back[1] + d[2] * back[2]);
      const safe = Math.max(depth, 1e-3);
      return [cx + focal * (d[0] * right[0] + d[1] * right[1] + d[2] * right[2]) / safe,
        cy - focal * (d[0] * up[0] + d[1] * up[1] + d[2] * up[2]) / safe, depth];
    };
  }

  function draw() {
    const project = projector();
    context.fillStyle = "#ffffff";
    context.fillRect(0, 0, canvas.width, canvas.height);
    const faces = [];
    data.triangles.forEach((t, k) => {
      const a = project(t[0], t[1], t[2]), b = project(t[3], t[4], t[5]), c = project(t[6], t[7], t[8]);
      if (a[2] > 1e-3 && b[2] > 1e-3 && c[2] > 1e-3) faces.push([a[2] + b[2] + c[2], a, b, c, k]);
    });
    faces.sort((p, q) => q[0] - p[0]);
    for (const [, a, b, c, k] of faces) {
      context.beginPath();
      context.moveTo(a[0], a[1]);
      context.lineTo(b[0], b[1]);
      context.lineTo(c[0], c[1]);
      context.closePath();
      context.fillStyle = shaded[k];
      context.strokeStyle = shaded[k];
      context.lineWidth = 0.6;
      context.fill();
      context.stroke();
    }
    for (const line of data.lines) {
      context.beginPath();
      line.points.forEach((p, i) => {
        const q = project(p[0], p[1], p[2]);
        if (i === 0) context.moveTo(q[0], q[1]); else context.lineTo(q[0], q[1]);
      });
      context.strokeStyle = line.colour;
      context.lineWidth = line.width;
      context.setLineDash(line.dash ? [8, 5] : []);
      context.stroke();
    }
    context.setLineDash([]);
  }

  function resize() {
    const box = canvas.getBoundingClientRect();
    canvas.width = Math.max(1, Math.round(box.width));
    canvas.height = Math.max(1, Math.round(box.height));
    draw();
  }

  let drag = null;
  canvas.addEventListener("contextmenu", (event) => event.preventDefault());
  canvas.addEventListener("mousedown", (event) => {
    drag = { x: event.clientX, y: event.clientY, pan: event.shiftKey || event.button === 2 };
  });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (event) => {
    if (!drag) return;
    const dx = event.clientX - drag.x, dy = event.clientY - drag.y;
    drag.x = event.clientX;
    drag.y = event.clientY;
    if (drag.pan) {
      const { right, up } = basis();
      const scale = view.distance / Math.min(canvas.width, canvas.height);
      view.centre = view.centre.map((c, i) => c - scale * (dx * right[i] - dy * up[i]));
    } else {
      view.azimuth -= 0.01 * dx;
      view.elevation = Math.max(-1.5, Math.min(1.5, view.elevation + 0.01 * dy));
    }
    draw();
  });
  canvas.addEventListener("wheel", (event) => {
    event.preventDefault();
    view.distance *= Math.exp(0.001 * event.deltaY);
    draw();
  }, { passive: false });
  canvas.addEventListener("dblclick", () => { view = JSON.parse(JSON.stringify(initial)); draw(); });
  window.addEventListener("resize", resize);
  resize();
  document.body.dataset.viewerReady = "yes";
})();
