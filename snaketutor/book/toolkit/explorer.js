(function () {
  // A precomputed explorer (snaketutor.figures.static_explorer): the controls pick one case of
  // the grid, and its images, their alt texts and the note below them are shown.
  var root = document.getElementById("%(uid)s");
  if (!root || root.getAttribute("data-ready")) return;
  root.setAttribute("data-ready", "1");
  var data = JSON.parse(root.querySelector("script[type='application/json']").textContent);
  var inputs = root.querySelectorAll("[data-control]");
  var images = root.querySelectorAll("img[data-slot]");
  var note = root.querySelector(".ste-note"), missing = root.querySelector(".ste-missing");
  function source(slot, i) {
    var s = data.slots[slot];
    if (s.type === "png") return "data:image/png;base64," + s.mid[i];
    return "data:image/svg+xml;charset=utf-8," + encodeURIComponent(s.pre + s.mid[i] + s.post);
  }
  function show() {
    var key = [];
    for (var c = 0; c < inputs.length; c++) {
      var j = parseInt(inputs[c].value, 10), text = data.labels[c][j];
      key.push(j);
      var out = root.querySelector("output[for='" + inputs[c].id + "']");
      if (out) out.textContent = text;
      if (inputs[c].type === "range") inputs[c].setAttribute("aria-valuetext", text);
    }
    var i = data.cases[key.join(",")];
    if (i === undefined) { missing.hidden = false; return; }
    missing.hidden = true;
    if (String(i) === root.getAttribute("data-case")) return;
    for (var s = 0; s < images.length; s++) {
      images[s].src = source(s, i);
      images[s].alt = data.slots[s].alt[i];
    }
    note.textContent = data.notes[i];
    root.setAttribute("data-case", String(i));
  }
  for (var c = 0; c < inputs.length; c++) {
    inputs[c].addEventListener("input", show);
    inputs[c].addEventListener("change", show);
  }
  show();
})();
