/* step2vrml gallery player controls: play/pause, restart, loop, speed, viewpoints, space key.

   How playback is driven: the page owns the clock. Once X3DOM has built the
   scene, the clip's TimeSensor is disabled (enabled=false) and, every
   animation frame, this script posts the clip fraction to the TimeSensor's
   fraction_changed output; X3DOM's ROUTEs carry it to the interpolators and
   the joints exactly as if the sensor had ticked. `phase` counts cycles
   played (0.5 = half way through the first), so a speed change only scales
   how fast the phase grows from now on: the pose stays continuous, which a
   new cycleInterval on a running TimeSensor would not give (X3DOM ignores
   cycleInterval and startTime changes while a sensor is active).
   window.step2vrmlPlayer exposes the state for tests and for thumbnails
   (?still=PHASE holds the pose at that phase, ?size=WxH sets the canvas size).

   For learners: frame steps (1/30 s of the clip, the arrow keys), an A-B
   repeat of part of the clip, a mirrored view (the canvas flipped left to
   right, for left-handed learners), and the speed, view and mirror carried
   to the other avatar's page in its URL (?speed=&view=&mirror=1), so
   switching avatar keeps them; [ and ] step the speed by 0.25. */
(function () {
  "use strict";
  var x3d = document.getElementById("step2vrml-player");
  if (!x3d) return;
  var gl = document.createElement("canvas");
  if (!(window.WebGLRenderingContext && (gl.getContext("webgl") || gl.getContext("experimental-webgl")))) {
    document.getElementById("no-webgl").hidden = false;
    x3d.hidden = true;
    document.getElementById("controls").hidden = true;
    document.getElementById("viewpoints").hidden = true;
    return;
  }
  var params = new URLSearchParams(window.location.search);
  var size = /^(\d+)x(\d+)$/.exec(params.get("size") || "");
  if (size) {  // before X3DOM sets up its canvas (it does so on window load)
    x3d.setAttribute("width", size[1] + "px");
    x3d.setAttribute("height", size[2] + "px");
    x3d.style.width = size[1] + "px";
    x3d.style.height = size[2] + "px";
    document.documentElement.classList.add("still");
  }
  var FRAME = 1 / 30;  // seconds of clip per frame step
  var player = {
    duration: parseFloat(x3d.dataset.duration), repeat: parseInt(x3d.dataset.repeat, 10) || 1,
    phase: 0, speed: 1, playing: true, loop: true, ready: false, frames: 0, a: null, b: null,
    view: null, mirrored: false,
    fraction: function () {
      if (this.loop) return this.phase - Math.floor(this.phase);
      return this.phase >= this.repeat ? 1 : this.phase - Math.floor(this.phase);
    }
  };
  window.step2vrmlPlayer = player;
  var ui = {
    play: document.getElementById("play"), restart: document.getElementById("restart"),
    loop: document.getElementById("loop"), speed: document.getElementById("speed"),
    speedValue: document.getElementById("speed-value"), clock: document.getElementById("clock"),
    controls: document.getElementById("controls"), abState: document.getElementById("ab-state"),
    mirror: document.getElementById("mirror")
  };

  // captions (speak/say) as text under the player: readable, and announced by screen readers
  var captionBox = document.getElementById("captions");
  var captions = captionBox ? JSON.parse(captionBox.dataset.captions || "[]") : [];
  function showCaption(seconds) {
    if (!captionBox) return;
    var text = "";
    for (var i = 0; i < captions.length; i++) {
      if (captions[i].start <= seconds && seconds < captions[i].end) text = captions[i].text;
    }
    if (captionBox.textContent !== text) captionBox.textContent = text;
  }

  function timer() {
    var el = document.getElementById(x3d.dataset.timer);
    return el && el._x3domNode && el._x3domNode._nameSpace ? el._x3domNode : null;
  }
  function post() {
    var node = timer();
    if (!node) return;
    node.postMessage("fraction_changed", player.fraction());
    node._nameSpace.doc.needRender = true;
    ui.clock.textContent = (player.fraction() * player.duration).toFixed(1) + " / " + player.duration.toFixed(1) + " s";
    showCaption(player.fraction() * player.duration);
  }
  function setPlaying(on) {
    if (on && !player.loop && player.phase >= player.repeat) player.phase = 0;
    player.playing = on;
    ui.play.textContent = on ? ui.controls.dataset.pause : ui.controls.dataset.play;
    ui.play.setAttribute("aria-pressed", on ? "true" : "false");
  }
  player.play = function () { setPlaying(true); };
  player.pause = function () { setPlaying(false); post(); };
  player.toggle = function () { setPlaying(!player.playing); };
  player.restart = function () { player.phase = 0; setPlaying(true); post(); };
  player.seek = function (phase) { player.phase = phase; post(); };
  player.setSpeed = function (speed) {
    player.speed = Math.min(2, Math.max(0.25, speed));
    ui.speed.value = String(player.speed);
    ui.speedValue.textContent = player.speed + "x";
    carry();
  };
  player.bind = function (def) {
    var vp = document.getElementById(def);
    if (vp) { vp.setAttribute("set_bind", "true"); player.view = def; carry(); }
  };
  // one frame (1/30 s of clip) forward or back, paused, within the cycle being shown
  player.step = function (frames) {
    setPlaying(false);
    var cycle = Math.floor(player.phase);
    var seconds = (player.phase - cycle) * player.duration + frames * FRAME;
    seconds = Math.min(player.duration, Math.max(0, seconds));
    player.phase = cycle + seconds / player.duration;
    post();
  };
  function seconds() { return player.fraction() * player.duration; }
  function showAB() {
    if (player.a === null || player.b === null) { ui.abState.textContent = ui.controls.dataset.abOff; return; }
    ui.abState.textContent = ui.controls.dataset.abOn.replace("{a}", player.a.toFixed(2)).replace("{b}", player.b.toFixed(2));
  }
  player.setA = function (s) { player.a = s === undefined ? seconds() : s; if (player.b !== null && player.b <= player.a) player.b = null; showAB(); };
  player.setB = function (s) {
    var t = s === undefined ? seconds() : s;
    if (player.a !== null && t > player.a) { player.b = t; player.phase = Math.floor(player.phase) + player.a / player.duration; }
    showAB();
  };
  player.clearAB = function () { player.a = player.b = null; showAB(); };
  player.setMirror = function (on) {
    player.mirrored = !!on;
    ui.mirror.checked = player.mirrored;
    x3d.classList.toggle("mirrored", player.mirrored);
    carry();
  };
  // the speed, view and mirror ride along on the links to the other avatars' pages
  function carry() {
    Array.prototype.forEach.call(document.querySelectorAll("#avatars a"), function (a) {
      var q = new URLSearchParams();
      if (player.speed !== 1) q.set("speed", String(player.speed));
      if (player.view) q.set("view", player.view);
      if (player.mirrored) q.set("mirror", "1");
      a.search = q.toString() ? "?" + q : "";
    });
  }

  var last = null;
  function tick(now) {
    if (last !== null && player.playing) {
      player.phase += (now - last) / 1000 * player.speed / player.duration;
      if (player.a !== null && player.b !== null) {  // A-B repeat: wrap inside [A, B] of this cycle
        var cycle = Math.floor(player.phase), at = (player.phase - cycle) * player.duration;
        if (at >= player.b || at < player.a) player.phase = cycle + player.a / player.duration;
      } else if (!player.loop && player.phase >= player.repeat) { player.phase = player.repeat; setPlaying(false); }
    }
    last = now;
    post();
    player.frames += 1;
    window.requestAnimationFrame(tick);
  }
  function start() {
    var node = timer();
    if (!node) { window.requestAnimationFrame(start); return; }
    // the sensor no longer drives the clip: this script does (see the comment at the top)
    document.getElementById(x3d.dataset.timer).setAttribute("enabled", "false");
    // the page shows captions as text (#captions); X3DOM's 3D Text is hard to read, so hide it
    Array.prototype.forEach.call(x3d.querySelectorAll("[id]"), function (el) {
      if (/_Caption\d+$/.test(el.id)) el.setAttribute("render", "false");
    });
    var still = params.get("still");
    if (still !== null) { player.phase = parseFloat(still) || 0; setPlaying(false); }
    if (params.get("view")) player.bind(params.get("view"));
    player.ready = true;
    window.requestAnimationFrame(tick);
  }

  ui.play.addEventListener("click", player.toggle);
  ui.restart.addEventListener("click", player.restart);
  ui.loop.addEventListener("change", function () {
    player.loop = ui.loop.checked;
    if (!player.loop) player.phase = Math.min(player.phase, player.repeat);
  });
  ui.speed.addEventListener("input", function () { player.setSpeed(parseFloat(ui.speed.value)); });
  document.getElementById("frame-back").addEventListener("click", function () { player.step(-1); });
  document.getElementById("frame-forward").addEventListener("click", function () { player.step(1); });
  document.getElementById("set-a").addEventListener("click", function () { player.setA(); });
  document.getElementById("set-b").addEventListener("click", function () { player.setB(); });
  document.getElementById("clear-ab").addEventListener("click", player.clearAB);
  ui.mirror.addEventListener("change", function () { player.setMirror(ui.mirror.checked); });
  if (params.get("speed")) player.setSpeed(parseFloat(params.get("speed")) || 1);
  if (params.get("mirror") === "1") player.setMirror(true);
  Array.prototype.forEach.call(document.querySelectorAll("button.viewpoint"), function (b) {
    b.addEventListener("click", function () { player.bind(b.dataset.viewpoint); });
  });
  document.addEventListener("keydown", function (e) {
    var tag = e.target && e.target.tagName;
    if (tag === "INPUT" || tag === "TEXTAREA" || tag === "SELECT" || tag === "BUTTON") return;
    if (e.altKey || e.ctrlKey || e.metaKey) return;
    var keys = {" ": player.toggle, "ArrowLeft": function () { player.step(-1); },
                "ArrowRight": function () { player.step(1); },
                "[": function () { player.setSpeed(player.speed - 0.25); },
                "]": function () { player.setSpeed(player.speed + 0.25); }};
    var act = keys[e.key] || (e.code === "Space" ? player.toggle : null);
    if (!act) return;
    e.preventDefault();
    act();
  });
  start();
})();
