/* step2vrml author page: the original platform's editor (thesis ch. 5) on top of the local server's JSON API.

   The avatar is an X3DOM scene from /api/avatar (at rest) or /api/compile
   (a tested script). A new scene replaces the whole <x3d> element (the old
   runtime is shut down first) and x3dom.reload() builds it. Joints are the
   DEF'd Transforms (each has id = DEF); the scene is built with DOM calls from
   the XML, allow-listed (importScene), never with innerHTML; Apply sets a Transform's rotation
   attribute. A named direction's rotation is computed on the server
   (/api/direction, motion.kinematics.local_rotation_for_direction), so the
   page and the compiler agree exactly. Playback works like the gallery's:
   the clip's TimeSensor is disabled and this script posts its fraction
   every frame, so Stop holds the pose and Replay restarts from 0.
   window.step2vrmlAuthor exposes the state for tests. */
(function () {
  "use strict";
  var $ = function (id) { return document.getElementById(id); };
  var size = /^(\d+)x(\d+)$/.exec(new URLSearchParams(window.location.search).get("size") || "");
  // ?size=WxH; otherwise 460 x 560, narrowed to fit a phone's screen without scrolling sideways
  var fit = Math.max(200, Math.min(460, (window.innerWidth || 460) - 40));
  var tall = fit < 460 ? 1.0 : 560 / 460;  // a phone: a squarer stage leaves the script box nearer the top
  var SIZE = size ? { width: +size[1], height: +size[2] } : { width: fit, height: Math.round(fit * tall) };
  var state = {
    avatar: document.body.dataset.defaultAvatar, joints: [], rest: {}, viewpoint: null,
    sceneVersion: 0, ready: false, busy: false, tested: null, lastResult: null,
    player: { timer: null, duration: 0, phase: 0, playing: false, frames: 0 }
  };
  window.step2vrmlAuthor = state;

  // ------------------------------------------------------------ helpers

  function status(text, bad) {
    $("status").textContent = text;
    $("status").classList.toggle("bad", !!bad);
  }
  function getJSON(url) {
    return fetch(url).then(function (r) { return r.json(); });
  }
  function postJSON(url, payload) {
    return fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
                        body: JSON.stringify(payload) }).then(function (r) { return r.json(); });
  }
  function num(v) { return String(Number((+v).toFixed(4))); }
  function node(def) {
    var el = $(def);
    return el && el._x3domNode && el._x3domNode._nameSpace ? el._x3domNode : null;
  }
  function hasX3DOM() { return typeof window.x3dom !== "undefined"; }

  // ------------------------------------------------------------ the scene

  function shutdown(el) {
    if (!hasX3DOM()) return;
    x3dom.canvases = x3dom.canvases.filter(function (c) {
      if (c.x3dElem !== el) return true;
      try {
        if (c.doc) c.doc.shutdown(c.gl);
        var lose = c.gl && c.gl.ctx3d && c.gl.ctx3d.getExtension("WEBGL_lose_context");
        if (lose) lose.loseContext();
      } catch (e) { /* a half-built runtime has nothing more to free */ }
      c.doc = null;  // stops that canvas's main loop
      return false;
    });
  }

  function showScene(fragment, timer, duration) {
    var old = $("author-x3d");
    var fresh = document.createElement("x3d");
    fresh.id = "author-x3d";
    fresh.setAttribute("width", SIZE.width + "px");
    fresh.setAttribute("height", SIZE.height + "px");
    fresh.setAttribute("showLog", "false");
    fresh.setAttribute("showStat", "false");
    fresh.setAttribute("showProgress", "false");
    importScene(fresh, fragment);
    if (old) { shutdown(old); old.parentNode.replaceChild(fresh, old); } else { $("stage").appendChild(fresh); }
    state.ready = false;
    state.sceneVersion += 1;
    var p = state.player;
    p.timer = timer; p.duration = duration || 0; p.phase = 0; p.playing = false;
    $("replay").disabled = $("stop").disabled = !timer;
    $("clock").textContent = "";
    if (hasX3DOM()) x3dom.reload();
    whenBuilt(state.sceneVersion, function () {
      state.joints.forEach(function (j) {
        var el = $(j.def);
        state.rest[j.def] = el ? el.getAttribute("rotation") || "0 0 1 0" : "0 0 1 0";
      });
      if (state.viewpoint) bind(state.viewpoint);
      if (timer) { $(timer).setAttribute("enabled", "false"); p.playing = true; }
      state.ready = true;
    });
  }

  // The scene arrives as X3D XML text. It is parsed as XML (no HTML parser, so no
  // script), and only element and attribute names on the server's X3DOM
  // allow-list are copied into the page; text, comments and on* never are.
  var ALLOW = JSON.parse($("x3dom-allow-list").textContent);
  function importScene(parent, fragment) {
    var doc = new DOMParser().parseFromString(fragment, "application/xml");
    var root = doc.documentElement;
    if (!root || doc.getElementsByTagName("parsererror").length) return;
    (function copy(src, dest) {
      var names = Object.prototype.hasOwnProperty.call(ALLOW, src.localName) && !src.namespaceURI
        ? ALLOW[src.localName] : null;
      if (!names) return;
      var el = document.createElement(src.localName);
      for (var i = 0; i < src.attributes.length; i++) {
        var a = src.attributes[i];
        if (!a.namespaceURI && names.indexOf(a.name) >= 0 && !/^on/i.test(a.name)) el.setAttribute(a.name, a.value);
      }
      for (var c = src.firstElementChild; c; c = c.nextElementSibling) copy(c, el);
      dest.appendChild(el);
    })(root, parent);
  }

  function whenBuilt(version, then) {
    var first = state.joints.length ? state.joints[0].def : null;
    (function poll() {
      if (version !== state.sceneVersion) return;  // replaced before it was built
      var built = first ? node(first) : null;
      var timerOk = !state.player.timer || node(state.player.timer);
      if ((built && timerOk) || !hasX3DOM()) then();
      else window.requestAnimationFrame(poll);
    })();
  }

  function bind(def) {
    var vp = $(def);
    if (vp) { vp.setAttribute("set_bind", "true"); state.viewpoint = def; }
  }

  // ------------------------------------------------------------ playback (the page owns the clock)

  function repeatCount() { return Math.max(1, parseInt($("repeat").value, 10) || 1); }
  function fraction() {
    var p = state.player;
    if (!$("loop").checked && p.phase >= repeatCount()) return 1;
    return p.phase - Math.floor(p.phase);
  }
  var last = null;
  function tick(now) {
    var p = state.player;
    if (last !== null && p.playing && state.ready && p.duration > 0) {
      p.phase += (now - last) / 1000 / p.duration;
      if (!$("loop").checked && p.phase >= repeatCount()) {
        p.phase = repeatCount(); p.playing = false;
        status("Played the tested script (" + p.duration + " s): Replay plays it again");
      }
    }
    last = now;
    var timer = p.timer && state.ready ? node(p.timer) : null;
    if (timer && (p.playing || p.phase > 0)) {
      if (p.playing || p.posted !== p.phase) {
        timer.postMessage("fraction_changed", fraction());
        timer._nameSpace.doc.needRender = true;
        p.posted = p.phase;
      }
      $("clock").textContent = (fraction() * p.duration).toFixed(1) + " / " + p.duration.toFixed(1) + " s";
    }
    p.frames += 1;
    window.requestAnimationFrame(tick);
  }
  function stop() {
    var p = state.player;
    p.playing = false;
    if (p.timer) status("Stopped at " + (fraction() * p.duration).toFixed(1) + " s of " + p.duration + " s");
  }
  // A failed test: the old clip must not go on playing as if it were the script's.
  // Its pose at time 0 (the rest the clip starts from) is shown and the clip dropped.
  function dropClip() {
    var p = state.player, timer = p.timer && state.ready ? node(p.timer) : null;
    if (timer) { timer.postMessage("fraction_changed", 0); timer._nameSpace.doc.needRender = true; }
    p.timer = null; p.playing = false; p.phase = 0; p.duration = 0;
    $("replay").disabled = $("stop").disabled = true;
    $("clock").textContent = "";
  }
  function forgetTested() {
    state.tested = null;
    $("download-wrl").disabled = $("download-x3d").disabled = true;
  }
  function replay() {
    if (!state.player.timer) return;
    state.player.phase = 0;
    state.player.playing = true;
    status("Playing the tested script (" + state.player.duration + " s)");
  }

  // ------------------------------------------------------------ the avatar

  function fillJoints(joints) {
    var select = $("joint"), keep = select.value;
    select.textContent = "";
    [["body", "body joints"], ["finger", "finger joints"], ["other", "other joints"]].forEach(function (g) {
      var rows = joints.filter(function (j) { return j.menu === g[0]; });
      if (!rows.length) return;
      var group = document.createElement("optgroup");
      group.label = g[1];
      rows.forEach(function (j) {
        var o = document.createElement("option");
        o.value = j.name; o.textContent = j.name; o.dataset.def = j.def;
        group.appendChild(o);
      });
      select.appendChild(group);
    });
    var names = joints.map(function (j) { return j.name; });
    select.value = names.indexOf(keep) >= 0 ? keep : (names.indexOf("l_shoulder") >= 0 ? "l_shoulder" : names[0]);
  }

  function fillViewpoints(viewpoints) {
    var box = $("viewpoint-buttons");
    box.textContent = "";
    viewpoints.forEach(function (v) {
      var b = document.createElement("button");
      b.type = "button"; b.className = "viewpoint"; b.dataset.viewpoint = v.def;
      b.textContent = v.description.replace(/_/g, " ");
      b.addEventListener("click", function () { bind(v.def); });
      box.appendChild(b);
    });
  }

  function avatarFailed(r) {
    $("avatar-diagnostics").textContent = r.diagnostics.map(function (d) { return d.text; }).join("\n");
    $("avatar-diagnostics").hidden = false;
    $("avatar").value = state.avatarOption;  // the list names the avatar still shown
    status("The avatar could not be loaded (see the message under Avatar)", true);
  }
  function pickOption(key, label) {  // the Shipped list shows what is loaded, a file too
    var select = $("avatar");
    var known = Array.prototype.some.call(select.options, function (o) { return o.value === key; });
    if (!known) {
      var group = $("avatar-files");
      if (!group) {
        group = document.createElement("optgroup");
        group.id = "avatar-files"; group.label = "your files";
        select.appendChild(group);
      }
      var o = document.createElement("option");
      o.value = key; o.textContent = label;
      group.appendChild(o);
    }
    select.value = key;
    state.avatarOption = key;
  }
  function avatarLoaded(r, label) {
    if (!r.ok) { avatarFailed(r); return; }
    state.avatar = r.key;
    state.joints = r.joints;
    state.rest = {};
    state.viewpoint = null;
    forgetTested();
    pickOption(r.key, label || r.key);
    showDiagnostics([]);  // the old avatar's script errors are no longer about this one
    fillJoints(r.joints);
    fillViewpoints(r.viewpoints);
    showScene(r.fragment, null, 0);
    jointChanged();
    status("Avatar " + r.name + " (" + (label || r.key) + "), " + r.joints.length + " joints");
  }
  function startLoading(what) {
    status("Loading avatar " + what + "...");
    $("avatar-diagnostics").hidden = true;
  }
  function loadAvatar(key) {
    startLoading(key);
    return getJSON("/api/avatar?name=" + encodeURIComponent(key)).then(function (r) { avatarLoaded(r, key); })
      .catch(function (e) { status("The server did not answer: " + e, true); });
  }
  function uploadAvatar(file) {
    var max = +$("avatar-file").dataset.maxBytes;
    if (file.size > max) {
      avatarFailed({ diagnostics: [{ text: file.name + ": error: the file is " + file.size +
                                    " bytes; the page takes at most " + max }] });
      return Promise.resolve();
    }
    startLoading(file.name);
    return file.text().then(function (text) {
      return postJSON("/api/upload", { name: file.name, text: text });
    }).then(function (r) { avatarLoaded(r, file.name); })
      .catch(function (e) { status("The server did not answer: " + e, true); });
  }
  function urlAvatar(url) {
    startLoading(url);
    return postJSON("/api/avatar-url", { url: url }).then(function (r) { avatarLoaded(r, url); })
      .catch(function (e) { status("The server did not answer: " + e, true); });
  }

  function makeNotation() {
    var text = $("notation").value, box = $("notation-diagnostics");
    if (!text.trim()) return Promise.resolve();
    box.hidden = true;
    status("Reading the notation...");
    return postJSON("/api/notation", { text: text, avatar: state.avatar }).then(function (r) {
      if (!r.ok) {
        box.textContent = r.diagnostics.map(function (d) { return d.text; }).join("\n");
        box.hidden = false;
        status("The notation could not be read (see the message under Notation)", true);
        return;
      }
      $("script").value = r.script;
      showDiagnostics(r.problems.map(function (m) { return { severity: "warning", text: "notation: warning: " + m }; }),
                      "STEP made from the " + (r.kind === "sigml" ? "SiGML" : "HamNoSys") + ": Test Script plays it.");
      status("The notation's STEP is in the script box");
    }).catch(function (e) { status("The server did not answer: " + e, true); });
  }

  // ------------------------------------------------------------ turning joints

  function joint() {
    var name = $("joint").value;
    return state.joints.filter(function (j) { return j.name === name; })[0] || null;
  }
  function mode() { return $("mode-direction").checked ? "direction" : "rotation"; }
  function speed() {
    var s = $("speed").value;
    return s === "seconds" ? "time(" + num(Math.max(0.05, +$("seconds").value || 1)) + ", second)" : s;
  }
  function scriptName(name) { return /^[a-z][A-Za-z0-9_]*$/.test(name) ? name : "'" + name + "'"; }
  function axisAngle() {
    var x = +$("axis-x").value || 0, y = +$("axis-y").value || 0, z = +$("axis-z").value || 0;
    var r = +$("angle").value || 0, n = Math.sqrt(x * x + y * y + z * z);
    if (n < 1e-12 || r === 0) return { axis: [0, 0, 1], angle: 0, weights: [x, y, z], r: r };
    return { axis: [x / n, y / n, z / n], angle: r, weights: [x, y, z], r: r };
  }
  function line() {
    var j = joint();
    if (!j) return "";
    var what;
    if (mode() === "direction") what = $("direction").value;
    else { var a = axisAngle(); what = "rotation(" + a.weights.map(num).join(", ") + ", " + num(a.r) + ")"; }
    return "turn(h, " + scriptName(j.name) + ", " + what + ", " + speed() + ")";
  }
  function preview() { $("line-preview").textContent = line(); }

  function currentRotation(def) {
    var n = node(def);
    if (!n) return null;
    var aa = n._vf.rotation.toAxisAngle();
    return [aa[0].x, aa[0].y, aa[0].z, aa[1]];
  }
  function setRotation(def, r) {
    var el = $(def);
    if (el) el.setAttribute("rotation", r.map(num).join(" "));
  }

  function apply() {
    var j = joint();
    if (!j) return Promise.resolve();
    stop();
    if (mode() === "rotation") {
      var a = axisAngle();
      setRotation(j.def, a.axis.concat([a.angle]));
      status("Set " + j.name + " to " + line().replace(/, [^,]+\)$/, ")"));
      return Promise.resolve();
    }
    var cur = currentRotation(j.def);
    var url = "/api/direction?avatar=" + encodeURIComponent(state.avatar) + "&joint=" + encodeURIComponent(j.name) +
      "&direction=" + encodeURIComponent($("direction").value) + (cur ? "&current=" + cur.map(num).join(",") : "");
    return getJSON(url).then(function (r) {
      if (!r.ok) { status(r.diagnostics[0].text, true); return; }
      setRotation(j.def, r.rotation);
      status("Turned " + j.name + " " + $("direction").value);
    });
  }

  function jointChanged() {  // the fields show the chosen joint's present rotation, so +/- step from it
    var j = joint(), cur = j ? currentRotation(j.def) : null;
    if (cur && cur[3] !== 0) {
      $("axis-x").value = num(cur[0]); $("axis-y").value = num(cur[1]); $("axis-z").value = num(cur[2]);
      $("angle").value = num(cur[3]);
    } else { $("angle").value = "0"; }
    preview();
  }

  function stepAngle(delta) {
    $("mode-rotation").checked = true;
    $("angle").value = num((+$("angle").value || 0) + delta);
    apply();
    preview();
  }

  function resetGroup(group) {
    stop();
    state.joints.forEach(function (j) {
      if (j.reset === group && state.rest[j.def]) $(j.def).setAttribute("rotation", state.rest[j.def]);
    });
    jointChanged();
    status(group === "body" ? "Body joints back to rest (fingers kept)" : "Fingers back to rest");
  }

  // ------------------------------------------------------------ the script box

  function codeOf(text) {  // a line without its % comment (a % inside quotes is text)
    var quote = null;
    for (var i = 0; i < text.length; i++) {
      var c = text[i];
      if (quote) { if (c === quote) quote = null; } else if (c === "'" || c === '"') quote = c; else if (c === "%") return text.slice(0, i);
    }
    return text;
  }

  function addLine(newLine) {
    var box = $("script"), lines = box.value.split("\n"), lastCode = -1;
    for (var i = lines.length - 1; i >= 0; i--) if (codeOf(lines[i]).trim()) { lastCode = i; break; }
    if (lastCode < 0) { box.value = (box.value.trim() ? box.value.replace(/\s*$/, "\n") : "") + newLine + "."; return; }
    var code = codeOf(lines[lastCode]).replace(/\s+$/, "");
    var sentence = lastSentence(lines.slice(0, lastCode + 1).map(codeOf).join("\n"));
    var chain = code.endsWith(",") || (code.endsWith(".") && !/:-/.test(sentence) && !/^\s*object\s*\(/.test(sentence));
    if (code.endsWith(".") && chain) {
      lines[lastCode] = code.slice(0, -1) + "," + lines[lastCode].slice(code.length);
    }
    lines.splice(lastCode + 1, 0, newLine + ".");
    box.value = lines.join("\n");
    highlight([]);
  }
  function lastSentence(code) {  // the text after the sentence before the last one ended
    var body = code.replace(/\.\s*$/, "");
    var m = body.match(/\.(\s|$)(?![\s\S]*\.(\s|$))/);
    return m ? body.slice(m.index + 1) : body;
  }

  function highlight(diags) {
    var bad = {};
    diags.forEach(function (d) { if (d.in_script && d.line) bad[d.line] = bad[d.line] === "error" ? "error" : d.severity; });
    var box = $("backdrop");
    box.textContent = "";
    $("script").value.split("\n").forEach(function (l, i) {  // text nodes, never markup: the script is the user's
      var sev = bad[i + 1], text = document.createTextNode(l || " "), mark;
      if (i) box.appendChild(document.createTextNode("\n"));
      if (!sev) { box.appendChild(text); return; }
      mark = document.createElement("mark");
      mark.className = sev === "error" ? "err" : "warn";
      mark.appendChild(text);
      box.appendChild(mark);
    });
    box.appendChild(document.createTextNode("\n "));
    syncScroll();
  }
  function syncScroll() {
    $("backdrop").scrollTop = $("script").scrollTop;
    $("backdrop").scrollLeft = $("script").scrollLeft;
  }

  function showDiagnostics(diags, summary) {
    var box = $("diagnostics");
    box.textContent = "";
    if (summary) {
      var ok = document.createElement("span");
      ok.className = "diag ok"; ok.textContent = summary;
      box.appendChild(ok);
    }
    diags.forEach(function (d) {
      var item = document.createElement("span");
      item.className = "diag " + d.severity;
      item.textContent = d.text;
      if (d.in_script && d.line) item.addEventListener("click", function () { selectSpan(d); });
      box.appendChild(item);
    });
    box.hidden = !box.childNodes.length;
    highlight(diags);
  }
  function inView(el) {  // on a narrow screen the errors sit below the avatar: bring them up
    var box = el.getBoundingClientRect();
    if (box.top < 0 || box.top > window.innerHeight - 40) el.scrollIntoView({ block: "nearest" });
  }
  function selectSpan(d) {
    var lines = $("script").value.split("\n"), start = 0;
    for (var i = 0; i < d.line - 1 && i < lines.length; i++) start += lines[i].length + 1;
    var from = start + Math.max(0, d.column - 1);
    var to = d.end_line === d.line && d.end_column ? start + d.end_column : from + 1;
    $("script").focus();
    $("script").setSelectionRange(from, to);
  }

  function testScript() {
    var text = $("script").value;
    if (!text.trim()) { showDiagnostics([], "The script box is empty: add a line or load an example."); return Promise.resolve(); }
    status("Compiling...");
    $("test").disabled = true;
    return postJSON("/api/compile", { script: text, avatar: state.avatar, format: "x3dom" }).then(function (r) {
      state.lastResult = r;
      if (!r.ok) {
        dropClip();
        forgetTested();
        showDiagnostics(r.diagnostics);
        inView($("diagnostics"));
        status("The script has errors (listed under the script box)", true);
        return;
      }
      state.tested = { script: text, avatar: state.avatar };
      $("download-wrl").disabled = $("download-x3d").disabled = false;
      showDiagnostics(r.warnings, "Compiled in " + r.compile_ms + " ms: " + r.duration + " s of animation, " +
                      r.tracks + " joints driven.");
      showScene(r.fragment, r.timer, r.duration);
      status("Playing the tested script (" + r.duration + " s)");
    }).catch(function (e) {
      status("The server did not answer: " + e, true);
    }).then(function () { $("test").disabled = false; });
  }

  function download(fmt) {
    if (!state.tested) return;
    postJSON("/api/compile", { script: state.tested.script, avatar: state.tested.avatar, format: fmt }).then(function (r) {
      if (!r.ok) { showDiagnostics(r.diagnostics); return; }
      var url = URL.createObjectURL(new Blob([r.file], { type: fmt === "wrl" ? "model/vrml" : "model/x3d+xml" }));
      var a = document.createElement("a");
      a.href = url; a.download = r.filename;
      document.body.appendChild(a); a.click(); a.remove();
      setTimeout(function () { URL.revokeObjectURL(url); }, 1000);
    });
  }

  function loadExamples() {
    getJSON("/api/examples").then(function (r) {
      var select = $("examples"), groups = {};
      r.examples.forEach(function (e) {
        if (!groups[e.category]) {
          groups[e.category] = document.createElement("optgroup");
          groups[e.category].label = e.heading || e.category;
          select.appendChild(groups[e.category]);
        }
        var o = document.createElement("option");
        o.value = e.path; o.textContent = e.title;
        groups[e.category].appendChild(o);
      });
    });
  }
  function loadExample(path) {
    if (!path) return;
    getJSON("/api/example?path=" + encodeURIComponent(path)).then(function (r) {
      if (!r.ok) { showDiagnostics(r.diagnostics); return; }
      $("script").value = r.text;
      showDiagnostics([]);
      status("Loaded example " + r.title + ": Test Script plays it");
    });
  }

  // ------------------------------------------------------------ wiring

  function on(id, ev, fn) { $(id).addEventListener(ev, fn); }
  on("avatar", "change", function () { loadAvatar($("avatar").value); });
  on("avatar-file", "change", function () { var f = $("avatar-file").files[0]; if (f) uploadAvatar(f); });
  if ($("avatar-url")) {
    on("avatar-url-load", "click", function () { if ($("avatar-url").value.trim()) urlAvatar($("avatar-url").value.trim()); });
    on("avatar-url", "keydown", function (e) { if (e.key === "Enter") $("avatar-url-load").click(); });
  }
  on("notation-go", "click", makeNotation);
  on("joint", "change", jointChanged);
  on("speed", "change", function () { $("seconds").disabled = $("speed").value !== "seconds"; preview(); });
  on("seconds", "input", preview);
  ["axis-x", "axis-y", "axis-z", "angle"].forEach(function (id) {
    on(id, "input", function () { $("mode-rotation").checked = true; preview(); });
  });
  on("direction", "change", function () { $("mode-direction").checked = true; preview(); });
  on("mode-rotation", "change", preview);
  on("mode-direction", "change", preview);
  on("angle-minus", "click", function () { stepAngle(-0.2); });
  on("angle-plus", "click", function () { stepAngle(0.2); });
  on("apply", "click", apply);
  on("add", "click", function () { var l = line(); if (l) addLine(l); });
  on("test", "click", testScript);
  on("clear", "click", function () { $("script").value = ""; showDiagnostics([]); });
  on("pose-reset", "click", function () { resetGroup("body"); });
  on("finger-reset", "click", function () { resetGroup("finger"); });
  on("stop", "click", stop);
  on("replay", "click", replay);
  on("view-all", "click", function () { var x = $("author-x3d"); if (x && x.runtime) x.runtime.showAll(); });
  on("download-wrl", "click", function () { download("wrl"); });
  on("download-x3d", "click", function () { download("x3d"); });
  on("examples", "change", function () { loadExample($("examples").value); });
  on("script", "scroll", syncScroll);
  on("script", "input", function () { highlight([]); });
  state.apply = apply; state.testScript = testScript; state.addLine = addLine; state.loadAvatar = loadAvatar;
  state.avatarOption = state.avatar;

  loadExamples();
  loadAvatar(state.avatar);
  window.requestAnimationFrame(tick);
})();
