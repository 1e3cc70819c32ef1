// gridplan plan viewer: the page's data is the JSON blob #plan-data (gridplan/viewer.py).
// Screen <- world: u = x, v = -y (SVG user units, metres); the view is the (u, v) at the
// top-left corner of #view and the scale in CSS pixels per metre.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("plan-data").textContent);
  const SVGNS = "http://www.w3.org/2000/svg";
  const $ = (id) => document.getElementById(id);
  const viewEl = $("view"), stackEl = $("stack"), canvas = $("raster"), svg = $("vector"), tip = $("tip");
  const ctx = canvas.getContext("2d");
  const [X0, X1, Y0, Y1] = data.map.extent;
  const RES = data.map.resolution_m;
  const RASTERS = Object.keys(data.layers);  // in drawing order (gridplan.viewer.raster_layers)
  const MAX_PX_PER_CELL = 64;
  const GUARD_PX = 4;  // radius of a guard's mark in CSS pixels (plan.png's markersize 4 at 150 dpi)
  const state = { u: X0, v: -Y1, scale: 1 };
  const shown = { guards: true };
  for (const name of RASTERS) shown[name] = true;
  const robotShown = data.robots.map(() => true);
  const floors = Array.isArray(data.floors) && data.floors.length ? data.floors : null;
  let floor = 0;
  let frame = 0;
  let markScale = 0;
  const api = { ready: false, data: data, draws: 0, parsedMs: performance.now() };
  window.gridplanViewer = api;

  // ---- raster pyramid ----
  // a tile's grey PNG decoded; an overlay's grey is the alpha of its layer's colour
  function tileReady(tile, colour) {
    if (tile.loading === undefined) {
      const img = new Image();
      img.src = "data:image/png;base64," + tile.png;
      tile.loading = img.decode().then(() => {
        tile.img = colour ? tinted(img, colour) : img;
        tile.ok = true;
        tile.png = null;
        request();
      });
    }
    return tile.ok === true;
  }
  function tinted(img, colour) {
    const c = document.createElement("canvas");
    c.width = img.width;
    c.height = img.height;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    const pixels = g.getImageData(0, 0, c.width, c.height), d = pixels.data;
    for (let k = 0; k < d.length; k += 4) {
      d[k + 3] = d[k];
      d[k] = colour[0];
      d[k + 1] = colour[1];
      d[k + 2] = colour[2];
    }
    g.putImageData(pixels, 0, 0);
    return c;
  }

  function levelFor(levels, cellsPerPx) {
    let pick = levels[0];
    for (const level of levels) if (level.factor <= cellsPerPx) pick = level;
    return pick;
  }

  function drawRaster(w, h, dpr) {
    const s = state.scale;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    ctx.setTransform(dpr * s, 0, 0, dpr * s, -state.u * dpr * s, -state.v * dpr * s);
    const cellsPerPx = 1 / (RES * s * dpr);
    ctx.imageSmoothingEnabled = cellsPerPx > 1;
    const u0 = state.u, u1 = state.u + w / s, v0 = state.v, v1 = state.v + h / s;
    let finest = Infinity;
    for (const name of RASTERS) {
      if (!shown[name]) continue;
      const layer = data.layers[name], levels = layer.levels;
      const coarse = levels[levels.length - 1];
      const cf = coarse.factor * RES;
      const overview = coarse.tiles[0];
      const overviewOk = overview !== undefined && tileReady(overview, layer.colour);
      const level = levelFor(levels, cellsPerPx);
      const lf = level.factor * RES;
      for (const t of level.tiles) {
        const tu = X0 + t.x * lf, tv = -Y1 + t.y * lf, tw = t.w * lf, th = t.h * lf;
        if (tu > u1 || tu + tw < u0 || tv > v1 || tv + th < v0) continue;
        if (api.ready && tileReady(t, layer.colour)) {  // finer tiles once the overview is up
          ctx.drawImage(t.img, tu, tv, tw, th);
          finest = Math.min(finest, level.factor);
        } else if (overviewOk) {  // the overview's part of the tile until the tile is decoded
          const sx = (tu - X0) / cf, sy = (tv + Y1) / cf;
          ctx.drawImage(overview.img, sx, sy, Math.min(tw / cf, overview.w - sx), Math.min(th / cf, overview.h - sy),
            tu, tv, Math.min(tw, (overview.w - sx) * cf), Math.min(th, (overview.h - sy) * cf));
          finest = Math.min(finest, coarse.factor);
        }
      }
    }
    api.levelShown = finest === Infinity ? null : finest;
    if (highlight) {
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(highlight.canvas, highlight.u, highlight.v, highlight.size, highlight.size);
    }
  }

  // ---- what a guard sees: the certificate's exact relation on the sight tiles ----
  // Cell values: 0 blocks sight, 1 free, 2 a target (gridplan.viewer.sight_tiles).
  const H = data.map.height_px, W = data.map.width_px, RPX = data.range_px, R = Math.floor(RPX);
  function sightTile(tile) {
    if (!tile.loading) {
      const img = new Image();
      img.src = "data:image/png;base64," + tile.png;
      tile.loading = img.decode().then(() => {
        const c = document.createElement("canvas");
        c.width = tile.w;
        c.height = tile.h;
        const g = c.getContext("2d", { willReadFrequently: true });
        g.drawImage(img, 0, 0);
        const rgba = g.getImageData(0, 0, tile.w, tile.h).data;
        tile.cells = new Uint8Array(tile.w * tile.h);
        for (let k = 0; k < tile.cells.length; k++) tile.cells[k] = rgba[4 * k];
        tile.png = null;
      });
    }
    return tile.loading;
  }
  // the cells of rows r0..r1, columns c0..c1 (clipped to the map) as one array, off-map 0
  function sightWindow(r0, c0, r1, c1) {
    const tiles = data.sight.filter((t) => t.y <= r1 && t.y + t.h > r0 && t.x <= c1 && t.x + t.w > c0);
    return Promise.all(tiles.map(sightTile)).then(() => {
      const w = c1 - c0 + 1, cells = new Uint8Array(w * (r1 - r0 + 1));
      for (const t of tiles) {
        for (let r = Math.max(r0, t.y); r <= Math.min(r1, t.y + t.h - 1); r++) {
          const a = Math.max(c0, t.x), b = Math.min(c1, t.x + t.w - 1);
          if (a > b) continue;
          const from = (r - t.y) * t.w + (a - t.x);
          cells.set(t.cells.subarray(from, from + b - a + 1), (r - r0) * w + (a - c0));
        }
      }
      return { r0: r0, c0: c0, w: w, h: r1 - r0 + 1, cells: cells };
    });
  }
  // kernels/exact.py's segment_free: every cell whose interior the centre-to-centre segment
  // crosses (integer crossing parameters) does not block sight. Both ends lie in the window,
  // so every crossed cell does: k walks the window's flat index.
  function segmentFree(win, gr, gc, r1, c1) {
    const cells = win.cells;
    let k = (gr - win.r0) * win.w + (gc - win.c0);
    if (cells[k] === 0) return false;
    const adr = Math.abs(r1 - gr), adc = Math.abs(c1 - gc);
    const sk = r1 > gr ? win.w : -win.w, sc = c1 > gc ? 1 : -1;
    const stepC = 2 * Math.max(adr, 1), stepR = 2 * Math.max(adc, 1);
    let tc = adc > 0 ? stepC / 2 : -1, tr = adr > 0 ? stepR / 2 : -1;  // (2i - 1) max(adr, 1), ...
    let i = 1, j = 1;
    while (i <= adc || j <= adr) {
      if (tr < 0 || (tc >= 0 && tc < tr)) { k += sc; i += 1; tc = i <= adc ? tc + stepC : -1; }
      else if (tc < 0 || tr < tc) { k += sk; j += 1; tr = j <= adr ? tr + stepR : -1; }
      else {
        k += sk + sc;
        i += 1;
        j += 1;
        tc = i <= adc ? tc + stepC : -1;
        tr = j <= adr ? tr + stepR : -1;
      }
      if (cells[k] === 0) return false;
    }
    return true;
  }
  const sightCache = new Map(), sightDone = new Map();
  const pause = () => new Promise((resolve) => setTimeout(resolve, 0));
  // {sees, only, cells: [r, c, alone, ...]}: the targets guard i sees exactly, and which of
  // them no other guard sees (the guards within twice the range checked). Counted in slices
  // of ~15 ms so that the page stays responsive; stopped (null) once stop() says so.
  function sight(i, stop) {
    if (sightCache.has(i)) return sightCache.get(i);
    const g = data.guards[i], gr = g[4], gc = g[5];
    const near = data.guards.filter((o, k) => k !== i && (o[4] - gr) ** 2 + (o[5] - gc) ** 2 <= 4 * RPX * RPX);
    const count = async (win) => {
      const cells = [];
      let only = 0, t = performance.now();
      for (let dr = -R; dr <= R; dr++) {
        if (performance.now() - t > 15) {
          await pause();
          if (stop && stop()) {
            sightCache.delete(i);
            return null;
          }
          t = performance.now();
        }
        const r = gr + dr;
        if (r < 0 || r >= H) continue;
        for (let dc = -R; dc <= R; dc++) {
          const c = gc + dc;
          if (dr * dr + dc * dc > RPX * RPX || c < 0 || c >= W) continue;
          if (win.cells[(r - win.r0) * win.w + (c - win.c0)] !== 2 || !segmentFree(win, gr, gc, r, c)) continue;
          let alone = 1;
          for (const o of near) {
            if ((r - o[4]) ** 2 + (c - o[5]) ** 2 <= RPX * RPX && segmentFree(win, o[4], o[5], r, c)) {
              alone = 0;
              break;
            }
          }
          only += alone;
          cells.push(r, c, alone);
        }
      }
      const s = { sees: cells.length / 3, only: only, cells: cells, r: gr, c: gc };
      sightDone.set(i, s);
      return s;
    };
    const result = sightWindow(Math.max(gr - 2 * R, 0), Math.max(gc - 2 * R, 0),
      Math.min(gr + 2 * R, H - 1), Math.min(gc + 2 * R, W - 1)).then(count);
    sightCache.set(i, result);
    return result;
  }
  // the cells a guard sees painted over the map: seen by others too blue, by it alone purple
  let highlight = null;
  function showSight(i) {
    sight(i, () => hovered !== i).then((s) => {
      if (s === null || hovered !== i) return;
      const size = 2 * R + 1, img = new ImageData(size, size);
      for (let k = 0; k < s.cells.length; k += 3) {
        const p = 4 * ((s.cells[k] - s.r + R) * size + (s.cells[k + 1] - s.c + R));
        img.data.set(s.cells[k + 2] ? [150, 40, 200, 170] : [40, 90, 230, 110], p);
      }
      const c = document.createElement("canvas");
      c.width = c.height = size;
      c.getContext("2d").putImageData(img, 0, 0);
      highlight = { canvas: c, u: X0 + (s.c - R) * RES, v: -Y1 + (s.r - R) * RES, size: size * RES };
      request();
    });
  }
  let hovered = null;

  // ---- vector layers ----
  function el(name, attrs, parent) {
    const node = document.createElementNS(SVGNS, name);
    for (const k in attrs) node.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(node);
    return node;
  }
  const onFloor = (item) => !floors || item == null || item === floors[floor].name || item === floor;
  const fmt = (v, d) => Number(v).toFixed(d);
  const robotText = (r) => `robot ${r.robot}: ${fmt(r.length_m, 1)} m, ${r.stops} stops` +
    (r.time_s == null ? "" : `, ${fmt(r.time_s / 60, 1)} min`);

  const routeEls = data.robots.map((r, k) => {
    const d = r.path.map((p, i) => (i ? "L" : "M") + p[0] + " " + (-p[1])).join("");
    return el("path", { class: "route", d: d || "M0 0", stroke: r.colour, "data-robot": k + 1 }, $("routes"));
  });
  const guardEls = data.guards.map((g, i) => el("circle", {
    class: "guard", cx: g[0], cy: -g[1], "data-i": i,
    fill: g[2] ? data.robots[g[2] - 1].colour : "#fff" }, $("guards")));
  const STAR = Array.from({ length: 10 }, (_, i) => {
    const a = Math.PI / 2 + i * Math.PI / 5, r = i % 2 ? 3.6 : 9;
    return fmt(r * Math.cos(a), 2) + "," + fmt(-r * Math.sin(a), 2);
  }).join(" ");
  const docks = [];
  data.robots.forEach((r) => {
    if (!docks.some((d) => d[0] === r.dock[0] && d[1] === r.dock[1])) docks.push(r.dock);
  });
  const dockEls = docks.map((d) => el("polygon", { class: "dock", points: STAR, "data-x": d[0], "data-y": d[1] }, $("docks")));
  function applyVisibility() {
    routeEls.forEach((e, k) => e.classList.toggle("hidden", !robotShown[k] || !onFloor(data.robots[k].floor)));
    const gf = data.guard_floors;
    guardEls.forEach((e, i) => {
      const g = data.guards[i];
      const visible = shown.guards && (g[2] === 0 || robotShown[g[2] - 1]) && onFloor(gf ? gf[i] : null);
      e.classList.toggle("hidden", !visible);
    });
    request();
  }

  // ---- panel ----
  function checkbox(parent, label, checked, onChange, swatch) {
    const row = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.checked = checked;
    box.addEventListener("change", () => onChange(box.checked));
    row.appendChild(box);
    if (swatch) {
      const sw = document.createElement("span");
      sw.className = "swatch";
      sw.style.background = swatch;
      row.appendChild(sw);
    }
    row.appendChild(document.createTextNode(label));
    parent.appendChild(row);
    return box;
  }
  $("title").textContent = data.title;
  for (const line of data.warnings || []) {
    const row = $("summary").appendChild(document.createElement("div"));
    row.className = "warning";
    row.textContent = `warning: ${line}`;
  }
  for (const line of data.summary) $("summary").appendChild(document.createElement("div")).textContent = line;
  const layerBox = $("layers");
  const layerRows = RASTERS.map((name) => {
    const layer = data.layers[name];
    return [name, layer.label, layer.colour ? `rgb(${layer.colour.join(",")})` : null];
  });
  layerRows.push(["guards", `guards (${data.guards.length})`, "#fff"]);
  for (const [key, label, swatch] of layerRows) {
    checkbox(layerBox, label, true, (on) => { shown[key] = on; applyVisibility(); }, swatch).dataset.layer = key;
  }
  data.robots.forEach((r, k) => {
    checkbox($("robots"), robotText(r), true, (on) => { robotShown[k] = on; applyVisibility(); }, r.colour)
      .dataset.robot = k + 1;
  });
  if (floors) {
    const select = $("floor");
    floors.forEach((f, i) => {
      const option = document.createElement("option");
      option.value = i;
      option.textContent = f.name != null ? String(f.name) : `floor ${i + 1}`;
      select.appendChild(option);
    });
    select.hidden = false;
    select.addEventListener("change", () => { floor = Number(select.value); applyVisibility(); });
  }

  // ---- view ----
  function size() { return [viewEl.clientWidth, viewEl.clientHeight]; }
  function clampScale(s) {
    const [w, h] = size();
    const fit = Math.min(w / (X1 - X0), h / (Y1 - Y0));
    return Math.min(Math.max(s, fit / 8), MAX_PX_PER_CELL / RES);
  }
  function fit() {
    const [w, h] = size();
    const s = 0.98 * Math.min(w / (X1 - X0), h / (Y1 - Y0));
    state.scale = s;
    state.u = (X0 + X1) / 2 - w / (2 * s);
    state.v = -(Y0 + Y1) / 2 - h / (2 * s);
    request();
  }
  function zoomAt(px, py, factor) {
    const s = clampScale(state.scale * factor);
    const u = state.u + px / state.scale, v = state.v + py / state.scale;
    state.scale = s;
    state.u = u - px / s;
    state.v = v - py / s;
    requestMove();
  }
  const NICE = [1, 2, 5];
  function scaleBar() {
    const target = 120 / state.scale;  // metres in about 120 px
    const p = Math.pow(10, Math.floor(Math.log10(target)));
    let length = p;
    for (const n of NICE) if (n * p <= target) length = n * p;
    $("scalebar-bar").style.width = (length * state.scale) + "px";
    $("scalebar-label").textContent = (length >= 1 ? length : Number(length.toPrecision(1))) + " m";
  }

  // A full draw redraws the raster and sets the SVG's view box; between full draws a pan or
  // zoom only moves and scales the drawn layers (a compositor transform: 2000 SVG marks cost
  // ~90 ms a frame to paint in software), with a full draw at least every FULL_EVERY_MS and
  // SETTLE_MS after the last move.
  const FULL_EVERY_MS = 500, SETTLE_MS = 150;
  let rendered = null, lastDraw = 0, trailing = 0, needFull = false;
  function draw() {
    frame = 0;
    needFull = false;
    clearTimeout(trailing);
    stackEl.style.transform = "";
    const [w, h] = size();
    const dpr = window.devicePixelRatio || 1;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    drawRaster(w, h, dpr);
    const s = state.scale;
    svg.setAttribute("viewBox", `${state.u} ${state.v} ${w / s} ${h / s}`);
    svg.setAttribute("preserveAspectRatio", "none");
    if (s !== markScale) {  // marks of a constant size on screen (an attribute: CSS rounds lengths)
      markScale = s;
      $("guards").setAttribute("stroke-width", String(0.6 / s));
      const r = String(GUARD_PX / s);
      guardEls.forEach((e) => e.setAttribute("r", r));
    }
    dockEls.forEach((e) => e.setAttribute("transform",
      `translate(${e.dataset.x} ${-e.dataset.y}) scale(${1 / s})`));
    scaleBar();
    api.draws += 1;
    rendered = { u: state.u, v: state.v, scale: state.scale };
    lastDraw = performance.now();
  }
  function move() {
    const k = state.scale / rendered.scale;
    const tx = (rendered.u - state.u) * state.scale, ty = (rendered.v - state.v) * state.scale;
    stackEl.style.transform = `translate(${tx}px, ${ty}px) scale(${k})`;
    scaleBar();
    clearTimeout(trailing);
    trailing = setTimeout(draw, SETTLE_MS);
  }
  function tick() {
    frame = 0;
    if (needFull || rendered === null || performance.now() - lastDraw > FULL_EVERY_MS) draw(); else move();
  }
  function request() {  // a full draw on the next frame
    needFull = true;
    if (!frame) frame = requestAnimationFrame(tick);
  }
  function requestMove() {  // the view changed: moved layers on the next frame
    if (!frame) frame = requestAnimationFrame(tick);
  }

  // ---- pointer: pan, zoom, hover, tap ----
  function local(e) {
    const r = viewEl.getBoundingClientRect();
    return [e.clientX - r.left, e.clientY - r.top];
  }
  function showTip(e, html) {
    const [px, py] = local(e);
    tip.innerHTML = html;
    tip.hidden = false;
    const [w, h] = size();
    tip.style.left = Math.min(px + 14, w - tip.offsetWidth - 4) + "px";
    tip.style.top = Math.min(py + 14, h - tip.offsetHeight - 4) + "px";
  }
  function hideTip() {
    tip.hidden = true;
    $("range").setAttribute("visibility", "hidden");
    if (hovered !== null || highlight) {
      hovered = null;
      highlight = null;
      request();
    }
  }
  function describe(target) {
    if (target.classList.contains("guard")) {
      const i = Number(target.dataset.i), g = data.guards[i];
      const ring = $("range");
      ring.setAttribute("cx", g[0]);
      ring.setAttribute("cy", -g[1]);
      ring.setAttribute("r", data.range_m);
      ring.setAttribute("visibility", "visible");
      const who = g[2] ? `robot ${g[2]}, stop ${g[3]}` : "no robot";
      const counts = (s) => `sees ${s.sees} target cells exactly, ${s.only} of them no other guard`;
      if (hovered !== i) {
        hovered = i;
        showSight(i);
        sight(i, () => hovered !== i).then((s) => {
          const line = document.getElementById("tip-sight");
          if (s !== null && hovered === i && line) line.textContent = counts(s);
        });
      }
      const done = sightDone.get(i);
      return `<b>guard ${i}</b> &middot; ${who}<br>(${fmt(g[0], 2)}, ${fmt(g[1], 2)}) m<br>` +
        `<span id="tip-sight">${done ? counts(done) : "counting the cells it sees&hellip;"}</span>`;
    }
    if (target.classList.contains("route")) {
      const r = data.robots[Number(target.dataset.robot) - 1];
      return `<b>robot ${r.robot}</b><br>${fmt(r.length_m, 1)} m, ${r.stops} stops` +
        (r.time_s == null ? "" : `<br>${fmt(r.time_s / 60, 1)} min`);
    }
    return null;
  }
  let drag = null;
  viewEl.addEventListener("pointerdown", (e) => {
    if (e.button !== 0) return;
    drag = { x: e.clientX, y: e.clientY, u: state.u, v: state.v, moved: false, id: e.pointerId };
    viewEl.setPointerCapture(e.pointerId);
    viewEl.classList.add("dragging");
  });
  viewEl.addEventListener("pointermove", (e) => {
    const [px, py] = local(e);
    $("coords").textContent = `x ${fmt(state.u + px / state.scale, 2)} m, y ${fmt(-(state.v + py / state.scale), 2)} m`;
    if (drag && e.pointerId === drag.id) {
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
      if (drag.moved) {
        state.u = drag.u - dx / state.scale;
        state.v = drag.v - dy / state.scale;
        hideTip();
        requestMove();
        return;
      }
    }
    if (e.pointerType === "mouse" && !drag) {
      const hit = document.elementFromPoint(e.clientX, e.clientY);
      const html = hit && hit.closest && hit.closest("#vector") ? describe(hit) : null;
      if (html) showTip(e, html); else hideTip();
    }
  });
  function endDrag(e) {
    if (!drag || e.pointerId !== drag.id) return;
    const tapped = !drag.moved;
    drag = null;
    viewEl.classList.remove("dragging");
    if (tapped) {  // a tap or click: describe what lies under it
      const hit = document.elementFromPoint(e.clientX, e.clientY);
      const html = hit ? describe(hit) : null;
      if (html) showTip(e, html); else hideTip();
    }
  }
  viewEl.addEventListener("pointerup", endDrag);
  viewEl.addEventListener("pointercancel", endDrag);
  viewEl.addEventListener("pointerleave", (e) => { if (!drag) hideTip(); });
  viewEl.addEventListener("wheel", (e) => {
    e.preventDefault();
    const [px, py] = local(e);
    const dy = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaMode === 2 ? e.deltaY * 400 : e.deltaY;
    zoomAt(px, py, Math.exp(-dy * 0.002));
  }, { passive: false });
  $("fit").addEventListener("click", fit);
  window.addEventListener("resize", request);

  // ---- for tests and scripts ----
  api.fit = fit;
  api.zoomAt = zoomAt;
  api.panBy = (dx, dy) => {  // as a drag by (dx, dy) CSS pixels
    state.u -= dx / state.scale;
    state.v -= dy / state.scale;
    requestMove();
  };
  api.setView = (u, v, scale) => { state.u = u; state.v = v; state.scale = scale; draw(); };
  api.view = () => ({ left_x: state.u, top_y: -state.v, scale_px_per_m: state.scale });
  api.worldToScreen = (x, y) => [(x - state.u) * state.scale, (-y - state.v) * state.scale];
  api.draw = draw;
  api.sight = (i) => sight(i).then((s) => ({ sees: s.sees, only: s.only }));

  applyVisibility();
  fit();
  draw();
  api.builtMs = performance.now();
  const overviews = [];
  for (const name of RASTERS) {
    const layer = data.layers[name], tile = layer.levels[layer.levels.length - 1].tiles[0];
    if (tile !== undefined) {
      tileReady(tile, layer.colour);
      overviews.push(tile.loading);
    }
  }
  Promise.all(overviews).then(() => {
    draw();
    api.ready = true;
    api.readyMs = performance.now();
  });
})();
