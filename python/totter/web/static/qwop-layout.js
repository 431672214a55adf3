// Totter: our game drawn in the layout of the real HTML5 QWOP page, and run by the same
// kind of loop, so that the browser interface's `qwop` profile can be tested without the
// real game, in real time and exactly (under a paused browser clock). It copies what the
// players depend on in the real page (docs/browser.md lists it):
//   - The loop: every animation frame adds the time since the last one
//     (performance.now() / 1000, capped at 0.25 s) to an overflow; while the overflow is
//     at least 1/30 s it runs one game update and subtracts 1/30 s. Each update is one
//     request to the server (synchronous, so the frame drawn is that update's), with the
//     keys held then and whether the first click has come.
//   - A late canvas: the game's canvas is made only after ?canvas=MS of the page's own
//     time (200 by default), as the real page makes it only once its clock has run
//     (?canvas=-1: as the script runs).
//   - Input taken in as it comes: a key pressed between two frames is the next update's;
//     a click's change (the intro and its overlay going) is drawn at the next frame,
//     which is also the first world step's where that frame runs an update, else a
//     frame before it. With ?click=late a click is taken in only at the end of the next
//     frame, after its updates (one more frame between the click's change and the first
//     world step).
//   - The start: the page "loads its assets" (a session the server answers after
//     ?load=MS of real time, 2500 by default); clicks do nothing until then. The runner
//     appears at the first frame after loading, after that frame's updates, under an
//     intro panel (light grey, like a game-over panel) and a dark overlay, which the
//     click takes away at once, before the game's first world step. Updates between the
//     runner's appearance and the first click only add to the head's torque, as in the
//     game (the server counts them). Each update's picture shows the camera where it
//     stood after the update before (the server says so): it stays where it was before
//     the click for the first world step and jumps to the torso at the second.
//   - A help panel: a click on the "?" at the top left shows it (light grey too) and
//     pauses the game; a click anywhere takes it away.
//   - ?intro=stuck: the intro panel stays drawn after the click while the game runs (a
//     load of the real page once did that): no result may be read from such a page.
//   - The layout: the game is the first canvas inside #gameContent, 640 x 400; the
//     running distance "N.N metres" is in the box (0.36, 0.05, 0.63, 0.13); on a fall a
//     light grey panel, RGB 237, 237, 237, covers about a quarter of the canvas with
//     "<d> metres" in the box (0.325, 0.46, 0.666, 0.5475); on a finish the panel says
//     NATIONAL HERO and shows "<d> metres in <s> seconds" in white on a dark bar at 0.54-
//     0.63 of the height and 0.26-0.75 of the width (a long result stands out of it
//     over the panel), s being the game time rounded to a whole second, over ten.
//     Both end panels say "press space to restart". Space restarts without a page load.
//   - ?gl=1 shows the picture on a WebGL canvas, as the real page does (its picture is
//     drawn on a hidden canvas and shown as a texture, redrawn every frame): a copy of it
//     made once the browser has shown a frame is blank, unless the page's WebGL keeps
//     its picture (preserveDrawingBuffer). document.body.dataset.gl says "webgl", or
//     "none" where the browser has no WebGL (then the canvas is a plain one).
//   - ?loop=late starts the loop (its first clock reading) only at the first frame after
//     loading, as another build of a page might: exact play must find that out itself.
// Keep these in step with PageProfile.qwop in python/totter/browser/page.py.
// For tests only, document.body.dataset.updates is the game's update count, dataset.pre
// the updates before its first click and dataset.status the game's state, and
// window.qwopLayout.pin(frame) draws a made-up frame until pin(null); the players never
// read or call them.
"use strict";

(() => {
  const params = new URLSearchParams(location.search);
  const FRAME_TIME = 1 / 30;
  const MAX_FRAME_TIME = 0.25;
  const GREY = "rgb(237, 237, 237)";
  const BAR = "rgb(40, 40, 46)";
  const FONT = '"Liberation Sans", Arimo, Arial, Helvetica, sans-serif';
  const SKY = ["#3d6f9e", "#7ea7c9"];
  const KEYS = { KeyQ: 8, KeyW: 4, KeyO: 2, KeyP: 1 };
  const HELP_ICON = 32; // the "?" at the top left: this many pixels square
  const data = document.body.dataset;
  const canvasMs = Number(params.get("canvas") || "200") || 0; // below 0: at once
  const clickLate = params.get("click") === "late";
  const introStuck = params.get("intro") === "stuck";
  const useGl = params.get("gl") === "1";
  let gl = null; // ?gl=1: the WebGL context that shows the picture drawn on `ctx`
  const helpAt = Number(params.get("help") || "0") || 0;
  let helpShown = false;
  let canvas = null;
  let ctx = null;
  let W = 640, H = 400;
  let session = null;
  let world = null;
  let frame = null;
  let loaded = false;
  let runner = false;
  let clicked = false;
  let help = false;
  let mask = 0;
  let failed = "";
  // Clicks waiting for the end of the next frame (?click=late).
  const pending = [];

  const load = params.has("load") ? params.get("load") : "2500";
  fetch(`/api/layout?load=${encodeURIComponent(load)}`, { method: "POST" })
    .then((r) => (r.ok ? r.json() : Promise.reject(new Error(`HTTP ${r.status}`))))
    .then((reply) => {
      session = reply.session;
      world = reply.world;
      frame = reply.frame;
      loaded = true;
      data.loaded = "1";
    })
    .catch((e) => { failed = String(e); });

  function post(path, body) {
    // Synchronous, so that the update's frame is drawn in the same animation frame.
    const xhr = new XMLHttpRequest();
    xhr.open("POST", `/api/layout/${session}/${path}`, false);
    xhr.setRequestHeader("Content-Type", "application/json");
    xhr.send(JSON.stringify(body));
    if (xhr.status !== 200) throw new Error(`the server answered ${xhr.status}`);
    return JSON.parse(xhr.responseText);
  }

  let drawn = null; // the frame on the canvas: a frame without an update draws nothing new
  function show(next) {
    frame = next;
    data.updates = String(next.u);
    data.pre = String(next.pre);
    data.status = next.s;
  }

  /** One game update: the loop's fixed step (the help panel pauses the game). */
  function update() {
    if (!runner || failed || help) return;
    try {
      show(post("update", { mask, clicked }));
    } catch (e) {
      failed = String(e);
    }
    if (helpAt && !helpShown && frame.u >= helpAt) {
      help = helpShown = true;
      drawn = null;
    }
  }

  const ended = () => frame && (frame.s === "fallen" || frame.s === "finished");

  /** Take in one input event. */
  function takeIn(ev) {
    if (ev.kind === "down") mask |= ev.bit;
    else if (ev.kind === "up") mask &= ~ev.bit;
    else if (ev.kind === "blur") mask = 0;
    else if (ev.kind === "space" && ended()) {
      try { show(post("reset", {})); } catch (err) { failed = String(err); }
    } else if (ev.kind === "click") {
      if (!runner) return; // still loading: the click is lost, as in the game
      if (help) help = false;
      else if (ev.x < HELP_ICON && ev.y < HELP_ICON) help = true;
      else clicked = true;
      drawn = null;
    }
  }

  function takeInPending() {
    for (const ev of pending.splice(0)) takeIn(ev);
  }

  window.addEventListener("keydown", (e) => {
    if (KEYS[e.code] !== undefined) {
      e.preventDefault();
      takeIn({ kind: "down", bit: KEYS[e.code] });
    } else if (e.code === "Space") e.preventDefault();
  });
  window.addEventListener("keyup", (e) => {
    if (KEYS[e.code] !== undefined) {
      e.preventDefault();
      takeIn({ kind: "up", bit: KEYS[e.code] });
    } else if (e.code === "Space") {
      e.preventDefault();
      takeIn({ kind: "space" });
    }
  });
  window.addEventListener("blur", () => { takeIn({ kind: "blur" }); });

  function makeCanvas() {
    canvas = document.createElement("canvas");
    canvas.width = W;
    canvas.height = H;
    canvas.tabIndex = 0;
    canvas.setAttribute("aria-label", "QWOP game");
    const box = document.querySelector("#gameContent");
    box.prepend(canvas);
    const aux = document.createElement("canvas"); // a page may have more than one canvas
    aux.width = 64;
    aux.height = 40;
    aux.hidden = true;
    box.append(aux);
    if (useGl) gl = makeGl();
    if (!gl) ctx = canvas.getContext("2d");
    canvas.addEventListener("mousedown", (e) => {
      const r = canvas.getBoundingClientRect();
      canvas.focus();
      const ev = { kind: "click", x: e.clientX - r.left, y: e.clientY - r.top };
      if (clickLate) pending.push(ev);
      else takeIn(ev);
    });
  }
  function makeGl() {
    const context = canvas.getContext("webgl", { alpha: false, antialias: false });
    data.gl = context ? "webgl" : "none";
    if (!context) return null;
    const picture = document.createElement("canvas");
    picture.width = W;
    picture.height = H;
    ctx = picture.getContext("2d");
    const shader = (kind, source) => {
      const sh = context.createShader(kind);
      context.shaderSource(sh, source);
      context.compileShader(sh);
      return sh;
    };
    const program = context.createProgram();
    context.attachShader(program, shader(context.VERTEX_SHADER,
      "attribute vec2 p; varying vec2 t; void main() { t = p * 0.5 + 0.5; gl_Position = vec4(p, 0, 1); }"));
    context.attachShader(program, shader(context.FRAGMENT_SHADER,
      "precision mediump float; uniform sampler2D s; varying vec2 t; void main() { gl_FragColor = texture2D(s, t); }"));
    context.linkProgram(program);
    context.useProgram(program);
    context.bindBuffer(context.ARRAY_BUFFER, context.createBuffer());
    context.bufferData(context.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), context.STATIC_DRAW);
    const at = context.getAttribLocation(program, "p");
    context.enableVertexAttribArray(at);
    context.vertexAttribPointer(at, 2, context.FLOAT, false, 0, 0);
    context.bindTexture(context.TEXTURE_2D, context.createTexture());
    for (const [k, v] of [[context.TEXTURE_MIN_FILTER, context.NEAREST], [context.TEXTURE_MAG_FILTER, context.NEAREST],
      [context.TEXTURE_WRAP_S, context.CLAMP_TO_EDGE], [context.TEXTURE_WRAP_T, context.CLAMP_TO_EDGE]]) {
      context.texParameteri(context.TEXTURE_2D, k, v);
    }
    context.pixelStorei(context.UNPACK_FLIP_Y_WEBGL, true);
    context.viewport(0, 0, W, H);
    return context;
  }

  function present() { // ?gl=1: show the picture, every frame (as the real page draws)
    if (!gl) return;
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, ctx.canvas);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
  }

  if (canvasMs < 0) makeCanvas();
  else setTimeout(makeCanvas, canvasMs);

  function text(str, x, y, size, colour, maxWidth) {
    let px = size;
    ctx.font = `bold ${px}px ${FONT}`;
    while (maxWidth && px > 15 && ctx.measureText(str).width > maxWidth) {
      px -= 1;
      ctx.font = `bold ${px}px ${FONT}`;
    }
    ctx.fillStyle = colour;
    ctx.textAlign = "center";
    ctx.fillText(str, x, y);
  }

  function loading() {
    if (!ctx) return;
    ctx.fillStyle = "#000";
    ctx.fillRect(0, 0, W, H);
    text(failed ? `error: ${failed}` : "Loading", W / 2, H * 0.5, 22, "#ddd");
  }

  function panelBox(x0, y0, x1, y1) {
    ctx.fillStyle = GREY;
    ctx.fillRect(x0 * W, y0 * H, (x1 - x0) * W, (y1 - y0) * H);
    ctx.strokeStyle = "#8a8a8a";
    ctx.lineWidth = 2;
    ctx.strokeRect(x0 * W + 1, y0 * H + 1, (x1 - x0) * W - 2, (y1 - y0) * H - 2);
  }

  function overlay() {
    ctx.fillStyle = "rgba(0, 0, 0, 0.45)";
    ctx.fillRect(0, 0, W, H);
  }

  /** The intro: a light panel like a game-over one, with a distance in its text. */
  function introPanel() {
    overlay();
    panelBox(0.21, 0.26, 0.8, 0.77);
    text("QWOP", W / 2, 0.35 * H, 30, "#223");
    text("Run the 100 metres on the test track.", W / 2, 0.45 * H, 16, "#223");
    text("Q W move the thighs, O P the calves.", W / 2, 0.52 * H, 16, "#223");
    text("click to begin", W / 2, 0.72 * H, 20, "#4a6a8a");
  }

  /** The help: a light panel too, over a paused game. */
  function helpPanel() {
    panelBox(0.23, 0.17, 0.82, 0.82);
    text("need a hand?", W / 2, 0.26 * H, 26, "#223");
    text("Hold Q then W to swing the thighs.", W / 2, 0.38 * H, 15, "#223");
    text("Hold O then P to swing the calves.", W / 2, 0.45 * H, 15, "#223");
    text("A hurdle waits at 50 metres.", W / 2, 0.52 * H, 15, "#223");
    text("click to resume", W / 2, 0.75 * H, 20, "#4a6a8a");
  }

  /** The ground under the track: dirt that moves with the camera, a different pattern
   *  at every place (as the real page's), so how far the scene moved can be seen. */
  function ground(cam) {
    const top = Math.round(0.92 * H);
    ctx.fillStyle = "#3b2a1e";
    ctx.fillRect(0, top, W, H - top);
    const first = Math.floor(cam / 6) - 1;
    for (let k = first; k < first + W / 6 + 3; k++) {
      const h = Math.imul(k ^ 0x9e3779b9, 0x85ebca6b) >>> 0; // a fixed hash of the place
      const x = k * 6 - cam;
      const y = top + (h % (H - top - 3));
      const shade = 90 + ((h >>> 8) % 120);
      ctx.fillStyle = `rgb(${shade}, ${Math.round(shade * 0.75)}, ${Math.round(shade * 0.5)})`;
      ctx.fillRect(x, y, 2 + ((h >>> 16) % 4), 2 + ((h >>> 20) % 2));
    }
  }

  /** Draw one frame (the server's frame fields) in the real page's layout. */
  function draw(st) {
    TotterDraw.drawScene(ctx, world, st, { panel: false, intro: false, hud: false, sky: SKY });
    ground(st.cam);
    // The running distance, on a small light backing (about 3 % of the canvas).
    ctx.fillStyle = GREY;
    ctx.fillRect(0.34 * W, 0.035 * H, 0.31 * W, 0.11 * H);
    text(`${st.d.toFixed(1)} metres`, 0.495 * W, 0.11 * H, 24, "#222");
    text("?", 14, 22, 20, "#ddd");
    const end = st.end || { d: st.d, t: st.t };
    if (st.s === "finished") {
      panelBox(0.2, 0.3, 0.8, 0.7);
      text("NATIONAL HERO", W / 2, 0.39 * H, 28, "#333");
      text("You ran to the end of the track and jumped!", W / 2, 0.45 * H, 15, "#333");
      text("In the end, you went:", W / 2, 0.51 * H, 15, "#333");
      // The real page's bar (0.261-0.748 of the width) is narrower than a long result,
      // whose first and last letters then stand out over the light panel.
      ctx.fillStyle = BAR;
      ctx.fillRect(0.261 * W, 0.5425 * H, 0.487 * W, 0.085 * H);
      // The game shows its timer rounded to a whole second, over ten.
      const shown = Math.round(end.t) / 10;
      text(`${end.d} metres in ${shown} seconds`, W / 2, 0.605 * H, 23.4, "#fff");
      text("press space to restart", W / 2, 0.675 * H, 14, "#555");
    } else if (st.s === "fallen") {
      panelBox(0.2, 0.3, 0.8, 0.7);
      text("GAME OVER", W / 2, 0.4 * H, 28, "#333");
      text(`${end.d} metres`, 0.4955 * W, 0.528 * H, 24, "#111", 0.335 * W);
      text("press space to restart", W / 2, 0.64 * H, 14, "#555");
    }
    if (introStuck || (!clicked && st !== pinned)) introPanel(); // a test's frame has none
    if (help) helpPanel();
  }

  let pinned = null; // a test's frame, drawn instead of the game's
  window.qwopLayout = {
    pin(st) {
      pinned = st ? Object.assign({}, frame, st) : null;
      drawn = null;
      if (pinned && world && ctx) draw(pinned);
    },
  };

  // ?loop=late: the loop reads its clock first at the frame after loading is done (a page
  // may start its loop only then); by default it reads it as the script runs.
  const lateLoop = params.get("loop") === "late";
  let last = lateLoop ? null : performance.now() / 1000;
  let overflow = 0;
  function loop() {
    const now = performance.now() / 1000;
    if (last === null) {
      if (!loaded || failed || !ctx) {
        loading();
        present();
        requestAnimationFrame(loop);
        return;
      }
      last = now;
    }
    let delta = now - last;
    last = now;
    if (delta > MAX_FRAME_TIME) delta = MAX_FRAME_TIME;
    overflow += delta;
    while (overflow >= FRAME_TIME) {
      update();
      overflow -= FRAME_TIME;
    }
    if (loaded && ctx && !runner && !failed) {
      // The runner appears at this frame, after its updates.
      show(frame);
      runner = true;
    }
    takeInPending();
    if (!runner || failed) loading();
    else if (drawn !== (pinned || frame)) {
      drawn = pinned || frame;
      draw(drawn);
    }
    present();
    requestAnimationFrame(loop);
  }
  requestAnimationFrame(loop);
})();
