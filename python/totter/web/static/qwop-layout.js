// Totter: our game drawn in the layout of the real HTML5 QWOP page, so the browser
// interface's `qwop` profile can be tested without the real game. The physics runs on
// the server, as on the play page; only the drawing differs:
//   - the game is the first canvas inside #gameContent, 640 x 400;
//   - it "loads its assets" for LOAD_MS (clicks do nothing), then a click starts it;
//   - the running distance "N.N metres" is in the box (0.36, 0.05, 0.63, 0.13);
//   - on a fall or a finish a light grey panel, RGB 237, 237, 237, covers about a quarter
//     of the canvas, with "N.N metres" (a finish: "... in N.N seconds") in the box
//     (0.325, 0.46, 0.666, 0.5475); space restarts without a page load.
// Keep these in step with PageProfile.qwop in python/totter/browser/interface.py.
"use strict";

(() => {
  // ?load=MS shortens (or lengthens) the loading time, for quicker tests.
  const asked = Number(new URLSearchParams(location.search).get("load"));
  const LOAD_MS = Number.isFinite(asked) && asked >= 0 && asked <= 60000 && location.search.includes("load=") ? asked : 2500;
  const GREY = "rgb(237, 237, 237)";
  const FONT = '"Liberation Sans", Arimo, Arial, Helvetica, sans-serif';
  const SKY = ["#3d6f9e", "#7ea7c9"];
  const canvas = document.querySelector("#gameContent canvas");
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height;
  const KEYS = { KeyQ: 8, KeyW: 4, KeyO: 2, KeyP: 1 };
  let world = null;
  let frame = null;
  let loaded = false;
  let mask = 0;
  let sentMask = -1;
  let dirty = true;
  const t0 = performance.now();

  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${scheme}://${location.host}/ws/play`);
  const send = (obj) => { if (ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(obj)); };
  function sendKeys() {
    if (mask !== sentMask) { send({ type: "keys", mask }); sentMask = mask; }
  }
  ws.addEventListener("message", (ev) => {
    let msg;
    try { msg = JSON.parse(ev.data); } catch (e) { return; }
    if (msg.type === "hello") {
      world = msg.world;
      document.body.dataset.session = msg.session;
      sendKeys();
    } else if (msg.type === "frame") {
      frame = msg;
      dirty = true;
    }
  });
  setTimeout(() => { loaded = true; dirty = true; document.body.dataset.loaded = "1"; }, LOAD_MS);

  const ended = () => frame && (frame.s === "fallen" || frame.s === "finished");
  window.addEventListener("keydown", (e) => {
    if (KEYS[e.code] !== undefined) {
      e.preventDefault();
      mask |= KEYS[e.code];
      sendKeys();
    } else if (e.code === "Space") e.preventDefault();
  });
  window.addEventListener("keyup", (e) => {
    if (KEYS[e.code] !== undefined) {
      e.preventDefault();
      mask &= ~KEYS[e.code];
      sendKeys();
    } else if (e.code === "Space" && ended()) {
      e.preventDefault();
      send({ type: "reset" });
    }
  });
  window.addEventListener("blur", () => { mask = 0; sendKeys(); });
  canvas.addEventListener("mousedown", () => {
    if (!loaded || !world) return; // still loading: the click is lost, as in the game
    canvas.focus();
    send({ type: "start" });
  });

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
    ctx.fillStyle = "#000";
    ctx.fillRect(0, 0, W, H);
    const share = Math.min(1, (performance.now() - t0) / LOAD_MS);
    ctx.fillStyle = "#555";
    ctx.fillRect(W * 0.3, H * 0.6, W * 0.4, 8);
    ctx.fillStyle = "#ddd";
    ctx.fillRect(W * 0.3, H * 0.6, W * 0.4 * share, 8);
    text("Loading", W / 2, H * 0.5, 22, "#ddd");
  }

  /** Draw one frame (the server's frame fields) in the real page's layout. */
  function draw(st) {
    TotterDraw.drawScene(ctx, world, st, { panel: false, intro: false, hud: false, sky: SKY });
    // The running distance, on a small light backing (about 3 % of the canvas).
    ctx.fillStyle = GREY;
    ctx.fillRect(0.34 * W, 0.035 * H, 0.31 * W, 0.11 * H);
    text(`${st.d.toFixed(1)} metres`, 0.495 * W, 0.11 * H, 24, "#222");
    if (st.s === "fallen" || st.s === "finished") {
      const end = st.end || { d: st.d, t: st.t };
      ctx.fillStyle = GREY;
      ctx.fillRect(0.2 * W, 0.3 * H, 0.6 * W, 0.4 * H);
      ctx.strokeStyle = "#8a8a8a";
      ctx.lineWidth = 2;
      ctx.strokeRect(0.2 * W + 1, 0.3 * H + 1, 0.6 * W - 2, 0.4 * H - 2);
      const finished = st.s === "finished";
      text(finished ? "FINISHED" : "GAME OVER", W / 2, 0.4 * H, 28, "#333");
      const result = finished
        ? `${end.d.toFixed(1)} metres in ${end.t.toFixed(1)} seconds`
        : `${end.d.toFixed(1)} metres`;
      text(result, 0.4955 * W, 0.528 * H, 24, "#111", 0.335 * W);
      text("press space to restart", W / 2, 0.64 * H, 14, "#555");
    } else if (!st.started) {
      text("click to begin", W / 2, 0.6 * H, 18, "#fff");
    }
  }

  function loop() {
    if (!loaded) loading();
    else if (world && frame && dirty) {
      draw(frame);
      dirty = false;
      document.body.dataset.drawn = String(frame.u);
    }
    requestAnimationFrame(loop);
  }
  requestAnimationFrame(loop);
  window.qwopLayout = { draw, get frame() { return frame; }, get world() { return world; } };
})();
