(function () {
  var root = document.getElementById("%(uid)s");
  var data = JSON.parse(root.querySelector("script[type='application/json']").textContent);
  var svg = root.querySelector("svg"), links = svg.querySelector(".links"),
      trail = svg.querySelector(".trail"), head = svg.querySelector(".head"),
      dots = svg.querySelector(".centres"), slider = root.querySelector("input"),
      button = root.querySelector("button"), label = root.querySelector(".label");
  var n = data.ends[0].length / 2, circles = [];
  for (var i = 0; i < n - 1; i++) {
    var c = document.createElementNS("http://www.w3.org/2000/svg", "circle");
    c.setAttribute("r", data.dot); dots.appendChild(c); circles.push(c);
  }
  var frame = 0, timer = null;
  function pts(a) { var s = []; for (var i = 0; i < a.length; i += 2) s.push(a[i] + "," + a[i + 1]); return s.join(" "); }
  function draw(k) {
    var e = data.ends[k];
    links.setAttribute("points", pts(e));
    for (var i = 0; i < n - 1; i++) {
      circles[i].setAttribute("cx", (e[2 * i] + e[2 * i + 2]) / 2);
      circles[i].setAttribute("cy", (e[2 * i + 1] + e[2 * i + 3]) / 2);
    }
    head.setAttribute("cx", (e[2 * n - 4] + e[2 * n - 2]) / 2);
    head.setAttribute("cy", (e[2 * n - 3] + e[2 * n - 1]) / 2);
    trail.setAttribute("points", pts(data.head.slice(0, 2 * data.index[k] + 2)));
    label.textContent = "t = " + data.t[k].toFixed(1) + " s   mean |e_p| = " + data.err[k].toFixed(3) + " m";
    slider.value = k; frame = k;
  }
  function stop() { if (timer) { clearInterval(timer); timer = null; } button.textContent = "\u25B6 play"; }
  function play() {
    if (frame >= data.t.length - 1) frame = 0;
    button.textContent = "\u275A\u275A pause";
    timer = setInterval(function () { if (frame >= data.t.length - 1) { stop(); return; } draw(frame + 1); }, data.ms);
  }
  button.addEventListener("click", function () { if (timer) stop(); else play(); });
  slider.addEventListener("input", function () { stop(); draw(parseInt(slider.value, 10)); });
  draw(0);
})();
