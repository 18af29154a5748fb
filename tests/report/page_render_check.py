#!/usr/bin/python3
"""The HTML report rendered by headless Chromium and checked as a reader would see it.

The page is loaded twice, in a 1400 px wide frame (a desktop window) and a 412 px one (a
phone), and a script injected into a copy of it measures the laid-out page. Checked:

  bytes           the size of the HTML file <= --max-bytes (545000: half of 1.09 MB, the old
                  one-figure-per-row page as first measured; its inline SVGs dominate it)
  height          document scrollHeight at 1400 px <= --max-height (7333 px: half of the old
                  page's 14 667 px, i.e. the redesign must halve the scrolling). Heights depend
                  on the installed fonts: with DejaVu Sans as system-ui the old page measures
                  17 272 px (and 1 307 967 bytes), so the limits are targets, not its halves
  overflow        at 1400 px every figure's <svg> lies inside its <figure> and the figure
                  inside its parent (0.5 px slack), and the page has no horizontal scroll
  figures         the page has >= --min-figures <figure>s (0: not checked; the baseline test
                  asks for its 24, so a page whose figures vanished cannot pass the rest)
  caption         every <figure> has a <figcaption> with text
  text            the smallest rendered text at 1400 px >= --min-text-px (11 px, the usual
                  floor for legible screen text): HTML text at its computed font-size, SVG
                  <text> at its font-size times the SVG's scale on screen (getScreenCTM,
                  i.e. rendered width / viewBox width for gnuplot's figures)
  grid            every container of >= 2 figures shows >= 2 side by side (same top within
                  2 px) in its first row at 1400 px
  phone_rows      at 412 px no two figures of a container share a row
  phone_overflow  at 412 px the same containment as `overflow`

The page is the measured one, not an assumed layout: containers are whatever elements hold
the figures. Chromium's new headless mode will not make a window narrower than 500 px, so
both widths are <iframe>s of a wrapper page, whose results come back by postMessage and are
written into <pre id="platalign-measure"> for --dump-dom.

Usage:
  page_render_check.py --html FILE [options]          check an existing page
  page_render_check.py --platalign EXE --report-json FILE --workdir DIR [options]
      copy FILE into a fresh folder under DIR, run `EXE report` there, check its index.html
Options: --max-height PX --max-bytes N --min-text-px PX --screenshot DIR
  --expect-fail a,b,...  exit 0 only if exactly these checks fail (to test the checker)
Chromium: $PLATALIGN_CHROMIUM, else `chromium` on PATH. Exit 0 pass, 1 fail, 2 usage, 77 skip.
"""
import argparse, html, json, os, re, shutil, signal, subprocess, sys, tempfile

CHECKS = ["bytes", "height", "figures", "overflow", "caption", "text", "grid", "phone_rows",
          "phone_overflow"]
WIDTHS = {"desktop": (1400, 1000), "phone": (412, 900)}

MEASURE_JS = r"""<script>/* injected by page_render_check.py */ (function () {
function box(el) { var b = el.getBoundingClientRect();
  return [b.left + scrollX, b.top + scrollY, b.right + scrollX, b.bottom + scrollY]; }
function where(el) { var f = el.closest('figure'), a = el.closest('[id]');
  return f ? 'figure#' + f.id : a ? '#' + a.id : el.tagName.toLowerCase(); }
function label(el) { var s = el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
  [].map.call(el.classList, function (c) { return '.' + c; }).join('');
  var a = el.parentElement && el.parentElement.closest('[id]'); return (a ? '#' + a.id + ' > ' : '') + s; }
function measure() {
  var de = document.documentElement, conts = [], texts = {}, n;
  var out = {width: innerWidth, scroll_width: de.scrollWidth, scroll_height: de.scrollHeight, figures: []};
  [].forEach.call(document.querySelectorAll('figure'), function (f, i) {
    var svg = f.querySelector('svg'), cap = f.querySelector(':scope > figcaption'), p = f.parentElement;
    if (conts.indexOf(p) < 0) conts.push(p);
    out.figures.push({id: f.id || 'figure ' + (i + 1), container: conts.indexOf(p), box: box(f),
      parent_box: box(p), svg_box: svg ? box(svg) : null, caption: cap ? cap.textContent.trim() : null});
  });
  out.containers = conts.map(label);
  out.wide = [];  // the outermost elements reaching past the viewport's right edge
  [].forEach.call(document.body.querySelectorAll('*'), function (el) {
    var r = el.getBoundingClientRect().right, p = el.parentElement.getBoundingClientRect().right;
    if (r > innerWidth + 0.5 && p <= innerWidth + 0.5 && out.wide.length < 5) out.wide.push(label(el) + ' to ' + Math.round(r) + ' px');
  });
  var walk = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT), seen = new Set();
  while ((n = walk.nextNode())) {
    var el = n.parentElement;
    if (!el || seen.has(el) || !/\S/.test(n.data)) continue;
    seen.add(el);
    if (el.closest('script, style, noscript, title, desc, #platalign-measure')) continue;
    var px = parseFloat(getComputedStyle(el).fontSize), kind = 'html';
    if (el instanceof SVGElement) {  // only <text> and its <tspan>s are drawn
      var t = el.closest('text'), m = el.getScreenCTM && el.getScreenCTM();
      if (!t || !m || t.getBoundingClientRect().width === 0) continue;
      px *= Math.sqrt(Math.abs(m.a * m.d - m.b * m.c)); kind = 'svg';
    } else if (!el.getClientRects().length || getComputedStyle(el).visibility !== 'visible') continue;
    var key = kind + px.toFixed(2) + where(el);
    (texts[key] = texts[key] || {px: +px.toFixed(2), kind: kind, where: where(el),
      tag: el.tagName.toLowerCase(), sample: n.data.trim().slice(0, 40), count: 0}).count++;
  }
  out.texts = Object.keys(texts).map(function (k) { return texts[k]; });
  return out;
}
addEventListener('load', function () {
  (document.fonts ? document.fonts.ready : Promise.resolve()).then(function () { setTimeout(function () {
    var r; try { r = measure(); } catch (e) { r = {error: String(e && e.stack || e)}; }
    r.frame = location.hash.slice(1); parent.postMessage({platalign: r}, '*');
  }, 0); });
});
})();</script>
"""

WRAPPER = """<!DOCTYPE html><html><head><meta charset="utf-8"/><title>measure</title></head>
<body style="margin:0"><pre id="platalign-measure"></pre>
%s<script>var got = {};
addEventListener('message', function (e) { if (!e.data || !e.data.platalign) return;
  got[e.data.platalign.frame] = e.data.platalign;
  if (Object.keys(got).length === %d) document.getElementById('platalign-measure').textContent = JSON.stringify(got); });
</script></body></html>"""


def find_chromium():
    env = os.environ.get("PLATALIGN_CHROMIUM")
    if env and shutil.which(env):
        return shutil.which(env)
    if env:
        print(f"note: $PLATALIGN_CHROMIUM={env} is not an executable; trying chromium on PATH")
    return shutil.which("chromium")


def run(cmd, timeout):
    """(returncode, stdout, stderr) of cmd in its own process group, killed whole on timeout."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         errors="replace", start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        return None, out, err
    return p.returncode, out, err


def chromium(exe, scratch, args, timeout=60):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           "--user-data-dir=" + os.path.join(scratch, "profile")] + args
    rc, out, err = run(cmd, timeout)
    if rc != 0:
        tail = "\n".join(err.strip().splitlines()[-15:])
        why = f"timed out after {timeout} s" if rc is None else f"exited {rc}"
        raise RuntimeError(f"chromium {why}: {' '.join(cmd)}\n{tail}")
    return out, err


def measure(exe, page, scratch):
    with open(page, encoding="utf-8", errors="replace") as f:
        text = f.read()
    # A Content-Security-Policy forbidding scripts would stop the injected one.
    text = re.sub(r"<meta[^>]+http-equiv=[\"']?content-security-policy[^>]*>", "", text, flags=re.I)
    end = text.lower().rfind("</body>")
    text = text[:end] + MEASURE_JS + text[end:] if end >= 0 else text + MEASURE_JS
    with open(os.path.join(scratch, "page.html"), "w", encoding="utf-8") as f:
        f.write(text)
    frames = "".join(f'<iframe src="page.html#{k}" width="{w}" height="{h}" style="border:0;display:block">'
                     "</iframe>\n" for k, (w, h) in WIDTHS.items())
    wrapper = os.path.join(scratch, "measure.html")
    with open(wrapper, "w", encoding="utf-8") as f:
        f.write(WRAPPER % (frames, len(WIDTHS)))
    out, err = chromium(exe, scratch, ["--window-size=1400,1000", "--virtual-time-budget=10000",
                                       "--dump-dom", "file://" + wrapper])
    m = re.search(r'<pre id="platalign-measure">(.*?)</pre>', out, re.S)
    if not m or not m.group(1).strip():
        raise RuntimeError("the measuring script reported nothing (page did not load?)\n" +
                           "\n".join(err.strip().splitlines()[-15:]))
    got = json.loads(html.unescape(m.group(1)))
    for k, r in got.items():
        if "error" in r:
            raise RuntimeError(f"the measuring script failed at {k}: {r['error']}")
    return got


def overflow(r, tol=0.5):
    """Figures whose SVG leaves the figure, or which leave their container; the page's scroll."""
    def past(inner, outer):  # how far inner sticks out of outer, px
        return max(outer[0] - inner[0], inner[2] - outer[2], outer[1] - inner[1], inner[3] - outer[3])
    bad = []
    for f in r["figures"]:
        if f["svg_box"] and past(f["svg_box"], f["box"]) > tol:
            w = f["svg_box"][2] - f["svg_box"][0]
            bad.append(f"{f['id']} (svg {w:.0f} px wide sticks out of its figure by {past(f['svg_box'], f['box']):.1f} px)")
        if past(f["box"], f["parent_box"]) > tol:
            bad.append(f"{f['id']} (figure sticks out of its container by {past(f['box'], f['parent_box']):.1f} px)")
    if r["scroll_width"] > r["width"]:
        bad.append(f"document ({r['scroll_width']} px wide in a {r['width']} px viewport; "
                   f"widest: {', '.join(r['wide']) or '?'})")
    return bad


def rows(r):
    """Per container holding figures: (label, figures per row, top to bottom)."""
    res = []
    for k, name in enumerate(r["containers"]):
        counts, row_top = [], None
        for t in sorted(f["box"][1] for f in r["figures"] if f["container"] == k):
            if row_top is not None and t - row_top <= 2:  # within 2 px of the row's first top
                counts[-1] += 1
            else:
                counts.append(1)
                row_top = t
        res.append((f"{k}: {name}", counts))  # by index: two blocks can share a label
    return res


def check(page, d, p, a):
    """Prints one line per number; returns ({check: ok}, {check: why it failed}, summary)."""
    ok, s = {}, {"page": page}
    s["html_bytes"] = os.path.getsize(page)
    ok["bytes"] = s["html_bytes"] <= a.max_bytes
    print(f"html_bytes: {s['html_bytes']} (limit {a.max_bytes})")
    s["page_height_px"] = d["scroll_height"]
    ok["height"] = d["scroll_height"] <= a.max_height
    print(f"page_height_px at {d['width']} px: {d['scroll_height']} (limit {a.max_height}); "
          f"at {p['width']} px: {p['scroll_height']}")
    s["page_height_px_phone"] = p["scroll_height"]
    print(f"figures: {len(d['figures'])} in {len(d['containers'])} container(s) "
          f"(at least {a.min_figures})")
    s["figures"] = len(d["figures"])
    ok["figures"] = s["figures"] >= a.min_figures  # the other checks must have figures to check
    for key, r in (("overflow", d), ("phone_overflow", p)):
        s[key] = overflow(r)
        ok[key] = not s[key]
        print(f"{key} at {r['width']} px: scrollWidth {r['scroll_width']}, {len(s[key])} offender(s)"
              + "".join("\n  " + o for o in s[key]))
    s["caption_missing"] = [f["id"] for f in d["figures"] if not f["caption"]]
    ok["caption"] = not s["caption_missing"]
    print(f"figures without a caption: {len(s['caption_missing'])} {' '.join(s['caption_missing'])}")
    for key, r in (("text", d), ("text_phone", p)):
        t = sorted(r["texts"], key=lambda e: e["px"])
        s["min_" + key + "_px"] = t[0]["px"] if t else None
        s["smallest_" + key] = [f"{e['px']} px {e['kind']} <{e['tag']}> in {e['where']} x{e['count']} "
                                f"({e['sample']!r})" for e in t[:5]]
        small = sum(e["count"] for e in t if e["px"] < a.min_text_px)
        note = "" if key == "text" else " (reported, not checked)"
        print(f"min_text_px at {r['width']} px: {s['min_' + key + '_px']} (limit {a.min_text_px}){note}; "
              f"{small} text element(s) below the limit; smallest:"
              + "".join("\n  " + e for e in s["smallest_" + key]))
    ok["text"] = s["min_text_px"] is None or s["min_text_px"] >= a.min_text_px
    s["rows_1400"] = {n: c for n, c in rows(d)}
    s["rows_412"] = {n: c for n, c in rows(p)}
    ok["grid"] = all(c[0] >= 2 for c in s["rows_1400"].values() if sum(c) >= 2)
    ok["phone_rows"] = all(max(c) == 1 for c in s["rows_412"].values())
    for w, key in ((d["width"], "rows_1400"), (p["width"], "rows_412")):
        for n, c in s[key].items():
            print(f"figures per row at {w} px in {n}: {c} (first row {c[0]})")
    why = {"bytes": f"{s['html_bytes']} bytes > {a.max_bytes}",
           "figures": f"{s['figures']} figures < {a.min_figures}",
           "height": f"{s['page_height_px']} px > {a.max_height} px at {d['width']} px",
           "overflow": "; ".join(s["overflow"]), "phone_overflow": "; ".join(s["phone_overflow"]),
           "caption": "no caption: " + ", ".join(s["caption_missing"]),
           "text": f"smallest text {s['min_text_px']} px < {a.min_text_px} px: " +
                   "; ".join(s["smallest_text"][:3]),
           "grid": "first rows at 1400 px: " + ", ".join(f"{n} {c[0]} of {sum(c)}"
                                                          for n, c in s["rows_1400"].items() if sum(c) >= 2),
           "phone_rows": "rows at 412 px: " + ", ".join(f"{n} {c}" for n, c in s["rows_412"].items()
                                                         if max(c) > 1)}
    return ok, why, s


def screenshots(exe, page, out_dir, scratch):
    os.makedirs(out_dir, exist_ok=True)
    for name, (w, h) in (("report_1400_top.png", (1400, 1100)), ("report_412_top.png", (412, 900))):
        path = os.path.abspath(os.path.join(out_dir, name))
        chromium(exe, scratch, [f"--window-size={w},{h}", "--screenshot=" + path,
                                "file://" + os.path.abspath(page)])
        print(f"screenshot: {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--html", help="check this existing page")
    ap.add_argument("--platalign", help="the platalign executable, to write the page first")
    ap.add_argument("--report-json", help="the report.json to write the page of (with --platalign)")
    ap.add_argument("--workdir", help="folder for the fresh page folder (with --platalign)")
    ap.add_argument("--max-height", type=int, default=7333)
    ap.add_argument("--max-bytes", type=int, default=545000)
    ap.add_argument("--min-text-px", type=float, default=11.0)
    ap.add_argument("--min-figures", type=int, default=0,
                    help="fail with fewer figures (a page of <img> would pass the rest unchecked)")
    ap.add_argument("--screenshot", metavar="DIR")
    ap.add_argument("--expect-fail", metavar="CHECKS")
    a = ap.parse_args()
    expected = None if a.expect_fail is None else {c for c in a.expect_fail.split(",") if c}
    if expected and expected - set(CHECKS):
        ap.error(f"--expect-fail: unknown check(s) {sorted(expected - set(CHECKS))}; known: {CHECKS}")
    if bool(a.html) == bool(a.platalign) or (a.platalign and not (a.report_json and a.workdir)):
        ap.error("give --html FILE, or --platalign EXE --report-json FILE --workdir DIR")
    exe = find_chromium()
    if not exe:
        print("skipped: headless Chromium not found (apt-get install chromium; scripts/setup installs it)")
        return 77
    page = a.html
    if a.platalign:
        os.makedirs(a.workdir, exist_ok=True)
        folder = tempfile.mkdtemp(prefix="report-", dir=a.workdir)
        shutil.copy(a.report_json, os.path.join(folder, "report.json"))
        rc, out, err = run([a.platalign, "report", folder], 300)
        print(f"platalign report {folder}: exit {rc}")
        if rc != 0:
            print((out + err)[-3000:])
            return 1
        page = os.path.join(folder, "index.html")
    if not os.path.isfile(page):
        print(f"no such page: {page}")
        return 2 if a.html else 1
    print(f"page: {page}\nchromium: {exe}")
    with tempfile.TemporaryDirectory(prefix="platalign-render-") as scratch:
        try:
            got = measure(exe, page, scratch)
            ok, why, summary = check(page, got["desktop"], got["phone"], a)
            if a.screenshot:
                screenshots(exe, page, a.screenshot, scratch)
        except RuntimeError as e:
            print(f"FAIL: {e}" + (f"\nthe page is kept in {os.path.dirname(page)}" if a.platalign else ""))
            return 1
    failed = [c for c in CHECKS if not ok[c]]
    for c in CHECKS:
        print(f"check {c}: ok" if ok[c] else f"check {c}: FAIL ({why[c]})")
    summary.update(checks=ok, failed=failed)
    print("summary: " + json.dumps(summary, sort_keys=True))
    if expected is None:
        rc = 0 if not failed else 1
        print("PASS" if not failed else f"FAIL: {', '.join(failed)}")
    elif set(failed) == expected:
        rc = 0
        print(f"PASS: exactly the expected checks failed ({', '.join(sorted(expected)) or 'none'})")
    else:
        rc = 1
        print(f"FAIL: expected to fail {sorted(expected)}, failed {failed}")
    if a.platalign and rc == 0:
        shutil.rmtree(os.path.dirname(page))  # kept for a look when it fails
    elif a.platalign:
        print(f"the page is kept in {os.path.dirname(page)}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
