#!/usr/bin/env bash
# The README demo's renders and their index.html (scripts/demo_renders.sh),
# opened in headless Chromium: every picture the page names loads, and none
# is blank (all its pixels alike). usage: demo_html.sh TOOLS_DIR DATA_DIR TMP
set -u
bin=$1 data=$2 tmp=$3/cli-demo.$$
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "$0")/lib.sh"
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] && ok || { fail "no chromium (scripts/setup.sh installs Debian's)"; finish demo_html; exit 1; }
expect 0 -- bash "$(dirname "$0")/../../scripts/demo_renders.sh" "$bin" "$data" "$tmp/demo"
has "$out" "index.html"
page=$tmp/demo/render
# a page beside index.html that opens it in a frame and reads every picture back through a canvas
cat > "$page/check.html" <<'HTML'
<!doctype html><html><body><pre id="r">pending</pre><iframe id="f" src="index.html"></iframe><script>
document.getElementById('f').onload = function () {
  const imgs = Array.from(this.contentDocument.images), bad = [];
  for (const img of imgs) {
    const src = img.getAttribute('src');
    if (!img.complete || img.naturalWidth === 0) { bad.push('not loaded: ' + src); continue; }
    const c = document.createElement('canvas');
    c.width = img.naturalWidth, c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const p = g.getImageData(0, 0, c.width, c.height).data;
    let differ = false;
    for (let i = 4; i < p.length && !differ; i += 4)
      differ = p[i] !== p[0] || p[i + 1] !== p[1] || p[i + 2] !== p[2] || p[i + 3] !== p[3];
    if (!differ) bad.push('blank: ' + src);
  }
  document.getElementById('r').textContent = 'images ' + imgs.length + ' bad ' + bad.length + ' ' + bad.join(', ');
};
</script></body></html>
HTML
dom=$(timeout 120 "$browser" --headless --no-sandbox --disable-gpu --allow-file-access-from-files \
        --virtual-time-budget=10000 --dump-dom "file://$page/check.html" 2>/dev/null)
pictures=$(grep -vc '^#' "$page/captions.txt")
has "$dom" "images $pictures bad 0 "
[ "$pictures" -ge 12 ] && ok || fail "only $pictures pictures"
finish demo_html
