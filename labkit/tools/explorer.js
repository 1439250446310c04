// The static explorer (labkit.tools.explorer): swap the frame that the sliders point at.
// Every frame's figure layer and readouts are in the gzipped JSON beside this script, unpacked once
// when the page loads; nothing is fetched. Until then (and without JavaScript) the page shows the
// lab's own choice, as it was built.
(function () {
  var root = document.currentScript.closest(".labkit-explorer");
  var packed = atob(root.querySelector("script.labkit-explorer-data").textContent);
  var bytes = new Uint8Array(packed.length);
  for (var i = 0; i < packed.length; i++) bytes[i] = packed.charCodeAt(i);
  var unzip = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  new Response(unzip).json().then(function (data) {
    var live = root.querySelector(".labkit-explorer-live");
    var layer = live.querySelector(".labkit-explorer-layer");
    var sliders = Array.prototype.slice.call(root.querySelectorAll("input.labkit-explorer-slider"));
    var shown = root.querySelectorAll(".labkit-explorer-controls .labkit-explorer-value");
    var readouts = data.keys.map(function (key) { return live.querySelector('[data-readout="' + key + '"]'); });
    function show() {
      var index = 0;
      for (var i = sliders.length - 1; i >= 0; i--) index = index * data.sizes[i] + Number(sliders[i].value);
      var frame = data.frames[index];
      sliders.forEach(function (s, i) { shown[i].textContent = data.labels[i][Number(s.value)]; });
      layer.innerHTML = frame[0];
      frame[1].forEach(function (text, i) { readouts[i].textContent = text; readouts[i].hidden = !text; });
      root.setAttribute("data-frame", String(index));
    }
    sliders.forEach(function (s) { s.addEventListener("input", show); });
    show();  // the sliders as the page has them (a browser may restore other values on reload)
    root.setAttribute("data-ready", "");
  });
})();
