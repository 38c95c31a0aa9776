// holorender's viewer: the camera and input code of holorender view's page and of the
// notebook widget (hr.show), one module for both. The page loads it from its server
// (/controls.js); the widget carries it in its _esm. It turns the mouse, the wheel, fingers
// and keys into requests (see holorender/view/session.py) handed to send(), and shows what
// comes back: the frames, the status line, the camera, the pickers, a film's slider.
//
//   const view = attach({frame, status, camera, pickers, error, views, film, keys}, send);
//   view.receive(message);      // each JSON message
//   view.picture(png);          // the PNG (Blob, ArrayBuffer or DataView) of the last frame

export const KEYS_HELP = [
  "drag: orbit · shift-drag or right-drag: pan",
  "wheel or pinch: zoom · double-click: center on that point · " +
    "shift + double-click: focus the lens there (aperture)",
  "arrow keys: orbit · shift + arrows: pan · + / −: zoom · R: reset",
];

// ui: the elements this view uses (any but frame may be left out):
//   frame    <img> the frames are shown in, and the mouse acts on
//   status   the line under it (spp, ms a frame, frames/s)
//   camera   <pre>-like box for the camera's numbers
//   pickers  box for the look / material / lighting / background selects
//   error    line for a request's error
//   views    box for the standard views (a select), film box for a film's slider
//   keys     the element whose keydown events move the camera (the page: document)
//   pickerId (key) => an id for a picker's select (the page's tests name them)
export function attach(ui, send) {
  const frame = ui.frame;
  let info = null, meta = null, shownUrl = null, frames = 0, recent = [];

  // ---------------------------------------------------------------- what comes back
  function showCamera(c) {
    if (!ui.camera) return;
    const v = (a) => "(" + a.map((x) => x.toFixed(3)).join(", ") + ")";
    ui.camera.textContent =
      "look_from " + v(c.look_from) + "\nlook_at   " + v(c.look_at) +
      "\ndistance  " + c.distance.toFixed(3) + "\nazimuth   " + c.azimuth.toFixed(1) +
      "°\nelevation " + c.elevation.toFixed(1) + "°\n" + (c.view_height === null ?
        "fov       " + c.fov.toFixed(1) + "°" : "height    " + c.view_height.toFixed(3)) +
      (c.aperture > 0 ? "\nfocus     " + (typeof c.focus === "number" ? c.focus.toFixed(3)
                                                                    : c.focus) : "");
  }

  function select(choices, current, onChange, label) {
    const box = document.createElement("select");
    box.setAttribute("aria-label", label);
    for (const choice of new Set([...choices, current])) {
      box.add(new Option(choice, choice, false, choice === current));
    }
    box.addEventListener("change", () => onChange(box.value));
    return box;
  }

  function showPickers(options) {
    if (!ui.pickers) return;
    ui.pickers.replaceChildren();
    for (const [key, [choices, current]] of Object.entries(options)) {
      const label = document.createElement("label");
      label.append(key);
      const box = select(choices, current, (value) => send({op: "set", key, value}), key);
      box.dataset.key = key;
      if (ui.pickerId) box.id = ui.pickerId(key);
      label.append(box);
      ui.pickers.append(label);
    }
  }

  function showViews(views) {
    if (!ui.views) return;
    const box = select(["view…", ...views], "view…", (name) => {
      if (name !== "view…") send({op: "view", name});
      box.value = "view…";
    }, "standard view");
    const reset = document.createElement("button");
    reset.textContent = "Reset";
    reset.title = "the scene's own camera (R)";
    reset.addEventListener("click", () => send({op: "reset"}));
    ui.views.replaceChildren(box, reset);
  }

  let slider = null, sliderLabel = null;
  function showFilm(count, index) {
    if (!ui.film) return;
    ui.film.hidden = count < 2;
    if (count < 2) return;
    if (!slider) {
      slider = document.createElement("input");
      slider.type = "range";
      slider.min = "0";
      slider.setAttribute("aria-label", "frame");
      sliderLabel = document.createElement("span");
      slider.addEventListener("input", () => {
        frameAsked = Number(slider.value);
        sliderLabel.textContent = `frame ${slider.value} / ${count - 1}`;
      });
      ui.film.replaceChildren(slider, sliderLabel);
    }
    slider.max = String(count - 1);
    if (frameAsked === null) slider.value = String(index);
    sliderLabel.textContent = `frame ${slider.value} / ${count - 1}`;
  }

  function receive(message) {
    if (message.type === "frame") { meta = message; showCamera(message.camera); }
    else if (message.type === "hello") {
      info = message;
      frame.width = message.width;  // the image's size, whatever the frame's (a quick
      frame.height = message.height;  // frame is half as wide and high, stretched 2x2)
      showPickers(message.options);
      showViews(message.views);
      showFilm(message.frames, message.frame);
      if (ui.status && !frames) ui.status.textContent = "building the first frame…";
    }
    else if (message.type === "options") {
      showPickers(message.options);
      // the frame asked for is in the scene (one shown already brings no frame to wait for)
      if (frameSent !== null && frameSent === frameAsked && message.frame === frameAsked) {
        frameAsked = frameSent = null;
      }
      if (info) showFilm(info.frames, message.frame);
    }
    else if (message.type === "error") { if (ui.error) ui.error.textContent = message.message; }
    else return false;  // the page's own (saved, rendering, ...)
    return true;
  }

  // the PNG of the frame just described: shown, and said to be shown once it is (the
  // kernel or server sends only a frame or two ahead of the screen)
  function picture(png) {
    const shownMeta = meta;
    const blob = png instanceof Blob ? png : new Blob([png], {type: "image/png"});
    const url = URL.createObjectURL(blob);
    const done = () => {
      if (shownUrl && shownUrl !== url) URL.revokeObjectURL(shownUrl);
      shownUrl = url;
      frame.style.imageRendering = shownMeta && shownMeta.moving ? "pixelated" : "";
      if (shownMeta && shownMeta.number) send({op: "shown", frame: shownMeta.number});
    };
    frame.onload = done;
    frame.onerror = done;
    frame.src = url;
    frame.dataset.frames = String(++frames);
    if (!shownMeta) return;
    const now = performance.now();  // frames per second over the last two seconds
    recent = [...recent.filter((t) => now - t < 2000), now];
    if (ui.status) {
      ui.status.textContent = (shownMeta.moving ? "moving · " : "") +
        `${shownMeta.spp} / ${shownMeta.cap} spp · this frame ` +
        `${(shownMeta.seconds * 1000).toFixed(0)} ms · ${(recent.length / 2).toFixed(1)} frames/s`;
      ui.status.dataset.spp = String(shownMeta.spp);
    }
    frame.dataset.spp = String(shownMeta.spp);
    if (frameAsked !== null && shownMeta.frame === frameAsked) frameAsked = frameSent = null;
  }

  // ---------------------------------------------------------------- the mouse
  let drag = null, pending = null, zoomBy = 1, frameAsked = null, frameSent = null;
  let running = true;
  function flush() {  // at most one camera message (and one film frame) per animation frame
    if (!running) return;
    if (pending) { send(pending); pending = null; }
    if (zoomBy !== 1) { send({op: "zoom", factor: zoomBy}); zoomBy = 1; }
    if (frameAsked !== null && frameAsked !== frameSent) {
      send({op: "frame", index: frameAsked});
      frameSent = frameAsked;
    }
    requestAnimationFrame(flush);
  }
  requestAnimationFrame(flush);

  function queue(op, a, b) {
    if (pending && pending.op === op.op) {
      for (const k of [a, b]) pending[k] += op[k];
    } else { if (pending) send(pending); pending = op; }
  }

  const pointers = new Map();  // the pointers down: two fingers pinch to zoom
  let pinch = null;
  function spread() {
    const [a, b] = [...pointers.values()];
    return Math.hypot(a.x - b.x, a.y - b.y);
  }

  const listeners = [];
  function on(target, type, handler, options) {
    target.addEventListener(type, handler, options);
    listeners.push([target, type, handler, options]);
  }

  on(frame, "contextmenu", (e) => e.preventDefault());
  on(frame, "pointerdown", (e) => {
    if (ui.keys && ui.keys.focus && ui.keys !== document) ui.keys.focus({preventScroll: true});
    pointers.set(e.pointerId, {x: e.clientX, y: e.clientY});
    try { frame.setPointerCapture(e.pointerId); } catch (error) { /* a synthetic pointer */ }
    if (pointers.size === 2) { drag = null; pinch = spread(); return; }
    drag = {x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2};
    frame.classList.add("dragging");
  });
  on(frame, "pointermove", (e) => {
    if (pointers.has(e.pointerId)) pointers.set(e.pointerId, {x: e.clientX, y: e.clientY});
    if (pinch !== null && pointers.size === 2) {  // fingers apart: closer to the target
      const now = spread();
      if (now > 0 && pinch > 0) zoomBy *= pinch / now;
      pinch = now;
      return;
    }
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const scale = 1 / frame.clientHeight;
      queue({op: "pan", right: -dx * scale, up: dy * scale}, "right", "up");
    } else {
      queue({op: "orbit", azimuth: -dx * 0.4, elevation: dy * 0.4}, "azimuth", "elevation");
    }
  });
  function endDrag(e) {
    pointers.delete(e.pointerId);
    if (pointers.size < 2) pinch = null;
    drag = null;
    frame.classList.remove("dragging");
  }
  on(frame, "pointerup", endDrag);
  on(frame, "pointercancel", endDrag);
  on(frame, "wheel", (e) => {
    e.preventDefault();
    zoomBy *= Math.exp(e.deltaY * 0.001);
  }, {passive: false});
  on(frame, "dblclick", (e) => {
    if (!info) return;
    const x = e.offsetX * info.width / frame.clientWidth;
    const y = e.offsetY * info.height / frame.clientHeight;
    send({op: e.shiftKey ? "focus" : "recenter", x, y});
  });

  // ---------------------------------------------------------------- keys
  // extra: {key: action} of the host's own keys (the page's S and P)
  function keydown(e, extra) {
    if (e.target.tagName === "INPUT" || e.target.tagName === "SELECT" || e.ctrlKey ||
        e.metaKey || e.altKey) return;
    const step = {ArrowLeft: [1, 0], ArrowRight: [-1, 0], ArrowUp: [0, -1],
                  ArrowDown: [0, 1]}[e.key];
    if (step && e.shiftKey) send({op: "pan", right: -step[0] * 0.05, up: -step[1] * 0.05});
    else if (step) send({op: "orbit", azimuth: step[0] * 5, elevation: -step[1] * 5});
    else if (e.key === "+" || e.key === "=") send({op: "zoom", factor: 0.9});
    else if (e.key === "-" || e.key === "_") send({op: "zoom", factor: 1 / 0.9});
    else if (e.key === "r" || e.key === "R") send({op: "reset"});
    else if (extra && extra[e.key.toLowerCase()]) extra[e.key.toLowerCase()]();
    else if (info && /^[1-9]$/.test(e.key) && info.views[e.key - 1])  // the standard views
      send({op: "view", name: info.views[e.key - 1]});
    else return;
    e.preventDefault();
    e.stopPropagation();  // (a notebook's own shortcuts: R, 1-7 are the cell's there)
  }
  if (ui.keys) on(ui.keys, "keydown", (e) => keydown(e, ui.extraKeys));

  // stops the loop and the listeners (a widget's view taken off the page)
  function detach() {
    running = false;
    for (const [target, type, handler, options] of listeners) {
      target.removeEventListener(type, handler, options);
    }
    if (shownUrl) URL.revokeObjectURL(shownUrl);
  }

  return {receive, picture, detach};
}
