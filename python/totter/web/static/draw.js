// Totter: draws one state of our QWOP simulation on a 640x400 canvas, the way the
// game looks. World units are 20 px; +y points down; angles turn clockwise on screen.
"use strict";

const TotterDraw = (() => {
  // The game-over panel's colour. The browser interface (totter.browser) detects the
  // game-over screen by sampling this colour, so keep the two in step.
  const PANEL_RGB = [28, 52, 104];
  const PANEL = `rgb(${PANEL_RGB.join(",")})`;
  const Y_OFFSET = 170; // screen y of world y = 0
  const SKIN = "#e8b48e";
  const SKIN_BACK = "#c99270";
  const STYLE = {
    torso: { fill: "#f3f3f0", stroke: "#7a7a7a" },
    head: { fill: SKIN, stroke: "#8a5a3c", hair: "#3b2a1e" },
    rightArm: { fill: SKIN, stroke: "#8a5a3c" },
    rightForearm: { fill: SKIN, stroke: "#8a5a3c" },
    leftArm: { fill: SKIN_BACK, stroke: "#7a4a2c" },
    leftForearm: { fill: SKIN_BACK, stroke: "#7a4a2c" },
    rightThigh: { fill: "#2f4f8a", stroke: "#1c2f55" },
    leftThigh: { fill: "#26406f", stroke: "#172744" },
    rightCalf: { fill: SKIN, stroke: "#8a5a3c" },
    leftCalf: { fill: SKIN_BACK, stroke: "#7a4a2c" },
    rightFoot: { fill: "#d8d8d8", stroke: "#444" },
    leftFoot: { fill: "#b5b5b5", stroke: "#333" },
  };
  // Back limbs first, then the torso and head, then the front limbs.
  const ORDER = [
    "leftArm", "leftForearm", "leftThigh", "leftCalf", "leftFoot",
    "torso", "head",
    "rightThigh", "rightCalf", "rightFoot", "rightArm", "rightForearm",
  ];

  function box(ctx, sx, sy, angle, hw, hh, fill, stroke) {
    ctx.save();
    ctx.translate(sx, sy);
    ctx.rotate(angle);
    ctx.fillStyle = fill;
    ctx.fillRect(-hw, -hh, 2 * hw, 2 * hh);
    if (stroke) {
      ctx.strokeStyle = stroke;
      ctx.lineWidth = 1.5;
      ctx.strokeRect(-hw, -hh, 2 * hw, 2 * hh);
    }
    ctx.restore();
  }

  function background(ctx, world, cam, W, H, colours) {
    const sky = ctx.createLinearGradient(0, 0, 0, H);
    sky.addColorStop(0, colours ? colours[0] : "#9fd3f0");
    sky.addColorStop(1, colours ? colours[1] : "#e4f3fb");
    ctx.fillStyle = sky;
    ctx.fillRect(0, 0, W, H);
    // Stands, scrolling slower than the track.
    const par = cam * 0.5;
    ctx.fillStyle = "#a9b7c2";
    const standTop = Y_OFFSET + world.ground_top * world.scale - 120;
    for (let i = -1; i < 8; i++) {
      const x = Math.floor(par / 120) * 120 + i * 120 - par;
      ctx.fillRect(x, standTop + ((i + Math.floor(par / 120)) % 2 ? 10 : 0), 116, 120);
    }
  }

  function track(ctx, world, cam, W, H) {
    const s = world.scale;
    const top = Y_OFFSET + world.ground_top * s;
    const x0 = Math.max(-cam - 5000, world.wall.x * s - cam);
    const x1 = Math.min(world.track_end_x * s - cam, W + 10);
    ctx.fillStyle = "#b4533d";
    ctx.fillRect(x0, top, x1 - x0, H - top);
    ctx.fillStyle = "#d9d2c5";
    ctx.fillRect(x0, top, x1 - x0, 3);
    ctx.fillRect(x0, top + 28, x1 - x0, 2);
    // Sand pit from just before the finish to the end of the ground.
    const sand0 = world.finish_x * s - 84 - cam;
    if (sand0 < W && x1 > sand0) {
      ctx.fillStyle = "#e8d29a";
      ctx.fillRect(sand0, top, x1 - sand0, H - top);
    }
    // Metre marks every 10 m.
    ctx.font = "bold 12px sans-serif";
    ctx.textAlign = "center";
    const step = 10 * world.units_per_metre * s;
    const first = Math.floor(cam / step) - 1;
    for (let k = first; k <= first + Math.ceil(W / step) + 2; k++) {
      if (k < 0 || k > 11) continue;
      const sx = k * step - cam;
      ctx.fillStyle = "#f6efe2";
      ctx.fillRect(sx - 1, top + 3, 2, 25);
      ctx.fillText(`${k * 10}m`, sx + 16, top + 46);
    }
    // Start and finish lines.
    const start = world.start_x * s - cam;
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(start - 3, top, 6, H - top);
    const fin = world.finish_x * s - cam;
    if (fin > -20 && fin < W + 20) {
      for (let i = 0; i < 8; i++) {
        ctx.fillStyle = i % 2 ? "#111" : "#fff";
        ctx.fillRect(fin - 4, top + i * 6, 8, 6);
      }
      ctx.fillStyle = "#111";
      ctx.fillText("FINISH", fin, top - 120);
      ctx.fillRect(fin - 1, top - 114, 2, 114);
    }
    // The back wall.
    const w = world.wall;
    box(ctx, w.x * s - cam, Y_OFFSET + w.y * s, 0, w.hw * s, w.hh * s, "#8c8c8c", "#555");
  }

  function hurdle(ctx, world, cam, h) {
    if (!h) return;
    const s = world.scale;
    const [base, top] = h;
    const hb = world.hurdle[0];
    const ht = world.hurdle[1];
    box(ctx, base[0] * s - cam, Y_OFFSET + base[1] * s, base[2], hb.hw * s, hb.hh * s, "#eeeeee", "#555");
    box(ctx, top[0] * s - cam, Y_OFFSET + top[1] * s, top[2], ht.hw * s, ht.hh * s, "#e23b3b", "#7a1010");
    // White stripes on the bar.
    ctx.save();
    ctx.translate(top[0] * s - cam, Y_OFFSET + top[1] * s);
    ctx.rotate(top[2]);
    ctx.fillStyle = "#ffffff";
    for (let i = -3; i <= 3; i += 2) ctx.fillRect(-ht.hw * s, i * 9, 2 * ht.hw * s, 8);
    ctx.restore();
  }

  function runner(ctx, world, cam, bodies) {
    const s = world.scale;
    const index = {};
    world.parts.forEach((p, i) => { index[p.name] = i; });
    for (const name of ORDER) {
      const i = index[name];
      if (i === undefined || !bodies[i]) continue;
      const [x, y, a] = bodies[i];
      if (!Number.isFinite(x)) continue;
      const p = world.parts[i];
      const st = STYLE[name] || { fill: SKIN, stroke: "#333" };
      const sx = x * s - cam;
      const sy = Y_OFFSET + y * s;
      box(ctx, sx, sy, a, p.hw * s, p.hh * s, st.fill, st.stroke);
      if (name === "head") {
        ctx.save();
        ctx.translate(sx, sy);
        ctx.rotate(a);
        ctx.fillStyle = st.hair;
        ctx.fillRect(-p.hw * s, -p.hh * s, 2 * p.hw * s, p.hh * s * 0.55);
        ctx.fillStyle = "#222";
        ctx.fillRect(p.hw * s * 0.35, -p.hh * s * 0.15, 3, 3);
        ctx.restore();
      }
      if (name === "torso") {
        ctx.save();
        ctx.translate(sx, sy);
        ctx.rotate(a);
        ctx.fillStyle = "#d23c3c";
        ctx.fillRect(-p.hw * s * 0.1, -p.hh * s, p.hw * s * 0.35, 2 * p.hh * s);
        ctx.restore();
      }
    }
  }

  function hud(ctx, st) {
    // Top left, on a light backing so it stays legible over the runner.
    ctx.fillStyle = "rgba(255, 255, 255, 0.7)";
    ctx.fillRect(6, 6, 176, 58);
    ctx.textAlign = "left";
    ctx.fillStyle = "#1e1e1e";
    ctx.font = "bold 26px sans-serif";
    ctx.fillText(`${st.d.toFixed(1)} metres`, 14, 34);
    ctx.font = "16px sans-serif";
    ctx.fillText(`time ${st.t.toFixed(1)} seconds`, 14, 56);
  }

  function panel(ctx, st, W, H, hint) {
    const x = 60, y = 70, w = W - 120, h = H - 140;
    ctx.fillStyle = PANEL;
    ctx.fillRect(x, y, w, h);
    ctx.strokeStyle = "#ffffff";
    ctx.lineWidth = 4;
    ctx.strokeRect(x + 6, y + 6, w - 12, h - 12);
    ctx.fillStyle = "#ffffff";
    ctx.textAlign = "center";
    ctx.font = "bold 26px sans-serif";
    const finished = st.s === "finished";
    // The panel shows the score at the end (the runner may slide on after a fall).
    const d = st.end ? st.end.d : st.d;
    const t = st.end ? st.end.t : st.t;
    ctx.fillText(finished ? "FINISHED!" : "YOU FELL", W / 2, y + 52);
    ctx.font = "bold 56px sans-serif";
    ctx.fillText(`${d.toFixed(1)} metres`, W / 2, y + 130);
    ctx.font = "bold 30px sans-serif";
    if (finished) ctx.fillText(`in ${t.toFixed(1)} seconds`, W / 2, y + 180);
    if (hint) {
      ctx.font = "16px sans-serif";
      ctx.fillText("press R or space to try again", W / 2, y + h - 22);
    }
  }

  function intro(ctx, W, H) {
    ctx.fillStyle = "rgba(255, 255, 255, 0.75)";
    ctx.fillRect(0, H / 2 - 40, W, 80);
    ctx.fillStyle = "#1e1e1e";
    ctx.textAlign = "center";
    ctx.font = "bold 26px sans-serif";
    ctx.fillText("Click to start", W / 2, H / 2 - 5);
    ctx.font = "16px sans-serif";
    ctx.fillText("Q W: thighs   O P: calves   R: restart", W / 2, H / 2 + 22);
  }

  /**
   * Draw one state.
   * @param {CanvasRenderingContext2D} ctx
   * @param {object} world  the server's /api/world description
   * @param {object} st  {b: 12 x [x, y, angle], h: hurdle [[x, y, a], [x, y, a]],
   *   cam: camera x in px, d: metres, t: game seconds, s: status, started: bool,
   *   end: {d, t} at the game's end or null}
   * @param {object} opts  {panel: draw the game-over panel when ended (default true),
   *   intro: draw "click to start" before the start (default true),
   *   hint: show how to restart on the panel (default true),
   *   hud: draw the distance and timer at the top left (default true),
   *   sky: [top, bottom] CSS colours of the sky gradient (default light blue)}
   */
  function drawScene(ctx, world, st, opts = {}) {
    const W = ctx.canvas.width, H = ctx.canvas.height;
    const cam = st.cam;
    ctx.save();
    background(ctx, world, cam, W, H, opts.sky);
    track(ctx, world, cam, W, H);
    hurdle(ctx, world, cam, st.h);
    runner(ctx, world, cam, st.b);
    if (opts.hud !== false) hud(ctx, st);
    const ended = st.s === "fallen" || st.s === "finished";
    if (ended && opts.panel !== false) panel(ctx, st, W, H, opts.hint !== false);
    if (!st.started && opts.intro !== false) intro(ctx, W, H);
    ctx.restore();
  }

  return { drawScene, PANEL_RGB };
})();
