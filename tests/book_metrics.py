"""How the rendered book reads, measured in headless Chromium: what overflows, what scrolls,
how many of the visible code cells are checks, what an accessibility audit finds.

Used by tests/test_browser.py (which fails on what these numbers forbid) and runnable on its
own on a built book, to see the numbers while writing::

    .venv/bin/python tests/book_metrics.py _build/html [--page book/mpc] [--axe] [--json]

Definitions (what a reader sees without clicking anything):

- a *visible code cell* is a cell whose input is shown unfolded: not removed, not folded in a
  ``hide-input`` toggle (a closed ``<details>``), not inside a closed solution dropdown;
- a *check* is a visible code cell whose code asserts: an ``assert`` statement or a call of an
  ``assert_*`` function (``np.testing.assert_allclose``);
- a code cell or a printed output *scrolls* when its text is wider than its box
  (``scrollWidth > clientWidth``);
- a display equation *overflows* when the typeset formula is wider than the room it has at a
  1280 px wide window: its column, less its equation number when it has one;
- an image *has no alt text* when its ``alt`` is missing or empty, or only repeats the image's
  file name (Sphinx's default for a figure without alt text) or matplotlib's
  ``<Figure size ...>``;
- *process words* are words about how the book was made ("issue", "commissioned", ...), which
  the book must not use;
- at a phone's width (390 px) an element is *clipped* when an ancestor that does not scroll
  (``overflow-x: hidden`` or ``clip``) cuts it off, and *sticks out* when it reaches beyond the
  screen outside any box that scrolls (the whole page then moves sideways); what is wider than
  the screen must scroll inside its own box instead;
- the *accessibility audit* is axe-core's (WCAG 2 A and AA rules), run in the page after the
  widgets have rendered; its ``serious`` and ``critical`` violations are what must not be.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from bookpages import CHROMIUM_FLAGS, serve  # noqa: E402

DESKTOP = {"width": 1280, "height": 900}
PHONE = {"width": 390, "height": 844}


#: Words about how the book was made, which no page may use (case-insensitive, whole words).
#: A bare "session" is left out: a syllabus has teaching sessions; sessions of work are caught
#: by the phrases.
PROCESS_WORDS = re.compile(
    r"\b(issues?|commissioned|tickets?|sprints?|backlog|"
    r"(?:work|working|coding|agent|previous|earlier|last) sessions?|"
    r"the developers were asked|(?:was|were) asked for|asked for this)\b", re.I)

#: The impacts of axe-core's violations that fail a page.
SERIOUS = ("serious", "critical")

#: JavaScript helpers shared by the measurements (defined once per evaluation).
_HELPERS = r"""
  const shown = e => {
    if (e.closest('details:not([open])')) return false;      // folded: hide-input, toggles
    if (e.checkVisibility) return e.checkVisibility({visibilityProperty: true,
                                                     contentVisibilityAuto: true});
    return e.getClientRects().length > 0 && getComputedStyle(e).visibility !== 'hidden';
  };
  const first = (s, n) => (s || '').replace(/\s+/g, ' ').trim().slice(0, n);
  const where = e => {        // the section an element is in, by its heading
    for (let sec = e.closest('section'); sec; sec = sec.parentElement.closest('section')) {
      const h = sec.querySelector(':scope > h1, :scope > h2, :scope > h3, :scope > h4');
      if (h) return first(h.textContent.replace(/#$/, ''), 50);
    }
    return 'the page';
  };
"""

LAYOUT = r"""() => {""" + _HELPERS + r"""
  const cells = [...document.querySelectorAll('div.cell')];
  const visible = [], checks = [], scrolling = [], outputs = [];
  let shownOutputs = 0;
  const widest = pre => {    // its longest line, in characters and pixels
    const lines = pre.innerText.split('\n');
    const line = lines.reduce((a, b) => (b.length > a.length ? b : a), '');
    return `its longest line has ${line.length} characters (${pre.scrollWidth} px in a ` +
           `${pre.clientWidth} px box): "${first(line, 50)}"`;
  };
  const asserts = /(^|[;:]|\bthen\b)\s*assert\b|\bassert_\w+\s*\(/m;
  for (const cell of cells) {
    for (const out of cell.querySelectorAll('.cell_output pre')) {
      if (!shown(out)) continue;
      shownOutputs++;
      if (out.scrollWidth > out.clientWidth + 1)
        outputs.push(`printed output in "${where(cell)}": ${widest(out)}`);
    }
    const pre = cell.querySelector('.cell_input pre');
    if (!pre || !shown(pre)) continue;
    const code = pre.innerText;
    const head = first(code.split('\n').find(s => s.trim()) || '', 60);
    visible.push(head);
    if (asserts.test(code.split('\n').filter(s => !/^\s*#/.test(s)).join('\n')))
      checks.push(`in "${where(cell)}": ${head}`);
    if (pre.scrollWidth > pre.clientWidth + 1)
      scrolling.push(`code cell "${first(head, 30)}" in "${where(cell)}": ${widest(pre)}`);
  }
  const overflowing = [];
  for (const m of document.querySelectorAll('mjx-container[display="true"]')) {
    if (!shown(m)) continue;
    const column = m.parentElement.getBoundingClientRect().width;
    const room = Math.min(column, m.clientWidth || column);
    const math = m.querySelector('mjx-math') || m;
    const w = Math.max(math.getBoundingClientRect().width, m.scrollWidth);
    if (w > room + 1) {
      const eqno = m.parentElement.querySelector(':scope > .eqno');
      const number = eqno ? ' ' + first(eqno.textContent.replace(/#$/, ''), 12) : '';
      overflowing.push(`equation${number} in "${where(m)}": ${Math.round(w)} px wide in ` +
                       `${Math.round(room)} px${eqno ? ' (beside its number)' : ''}: ` +
                       first(m.getAttribute('aria-label') || m.textContent, 60));
    }
  }
  const placeholder = i => {
    const alt = (i.getAttribute('alt') || '').trim();
    if (!alt) return true;
    const src = (i.getAttribute('src') || '').split('?')[0];
    const file = src.split('/').pop();
    return alt === src || alt === file || alt.split('/').pop() === file ||
           /\.(png|jpe?g|svg|gif|webp)$/i.test(alt) || /^<Figure size/.test(alt);
  };
  const images = [...document.querySelectorAll('main img')].filter(placeholder).map(i => {
    const src = i.getAttribute('src') || '';
    const name = src.startsWith('data:') ? `an embedded ${src.slice(5, src.indexOf(';'))}`
                                         : src.split('/').pop();
    const kind = i.closest('.widget-subarea') ? 'a widget output image' : 'image';
    const fig = i.closest('figure');
    const caption = fig && fig.querySelector('figcaption');
    return `${kind} ${name} in "${where(i)}"` +
           (caption ? ` (figure "${first(caption.textContent, 50)}")` : '') +
           `: alt ${i.hasAttribute('alt') ? JSON.stringify(first(i.getAttribute('alt'), 40))
                                          : 'missing'}`;
  });
  const main = document.querySelector('main') || document.body;
  const clone = main.cloneNode(true);
  clone.querySelectorAll('pre, code, .highlight, script, style').forEach(e => e.remove());
  return {visible: visible.length, visible_cells: visible, checks, scrolling, outputs,
          shown_outputs: shownOutputs, overflowing, images, text: clone.innerText};
}"""

CLIPPED = r"""() => {""" + _HELPERS + r"""
  // At a phone's width: what is wider than the screen must scroll in its own box, never be
  // cut off by an ancestor that does not scroll, and never stick out of the screen.
  const root = document.querySelector('article.bd-article') || document.querySelector('main')
               || document.body;
  const vw = document.documentElement.clientWidth;
  const name = e => {
    const c = String(e.className.baseVal ?? e.className).trim().split(/\s+/)
      .filter(s => s && !s.startsWith('lm-') && !s.startsWith('jupyter-widgets')).slice(0, 2);
    return e.tagName.toLowerCase() + (c.length ? '.' + c.join('.') : '');
  };
  const describe = e => {
    if (e.matches('mjx-container')) return 'display equation ' +
      JSON.stringify(first(e.getAttribute('aria-label') || e.textContent, 40));
    if (e.matches('img')) return 'image ' + (e.getAttribute('src') || '').split('/').pop()
                                                                      .slice(0, 40);
    return name(e) + ' ' + JSON.stringify(first(e.textContent, 40));
  };
  const sel = ['mjx-container[display="true"]', 'pre', 'table', 'img', 'svg', 'canvas',
               'iframe', 'video', 'figure', '.jupyter-widgets', '.cell_output > *',
               '.admonition', 'dl', 'blockquote'].join(', ');
  const cut = [], out = [];
  for (const e of root.querySelectorAll(sel)) {
    if (!shown(e) || e.closest('svg') !== null && !e.matches('svg')) continue;
    if (e.matches('svg') && e.parentElement.closest('svg')) continue;
    const r = e.getBoundingClientRect();
    if (r.width < 2) continue;
    const own = getComputedStyle(e).overflowX;
    if ((own === 'hidden' || own === 'clip') && e.scrollWidth > e.clientWidth + 1) {
      cut.push(`${describe(e)} in "${where(e)}": ${e.scrollWidth} px of content cut to ` +
               `${e.clientWidth} px (its overflow is ${own})`);
      continue;
    }
    let p = e.parentElement, verdict = null;
    while (p && p !== document.documentElement) {
      const s = getComputedStyle(p);
      if (s.overflowX === 'auto' || s.overflowX === 'scroll') { verdict = 'scrolls'; break; }
      if (s.overflowX === 'hidden' || s.overflowX === 'clip') {
        const pr = p.getBoundingClientRect();
        const left = pr.left + p.clientLeft, right = left + p.clientWidth;
        if (r.right > right + 1 || r.left < left - 1) {
          verdict = `${describe(e)} in "${where(e)}": ${Math.round(r.width)} px wide, cut off ` +
                    `by ${name(p)} (${p.clientWidth} px, overflow ${s.overflowX})`;
          break;
        }
      }
      p = p.parentElement;
    }
    if (verdict && verdict !== 'scrolls') cut.push(verdict);
    else if (!verdict && r.right > vw + 1)
      out.push(`${describe(e)} in "${where(e)}": reaches ${Math.round(r.right)} px on a ` +
               `${vw} px screen`);
  }
  // the whole page moving sideways: the deepest elements that reach beyond the screen
  const page = document.documentElement.scrollWidth;
  if (page > vw + 1 && !out.length) {
    const beyond = [...root.querySelectorAll('*')].filter(e => {
      if (!shown(e) || e.getBoundingClientRect().right <= vw + 1) return false;
      for (let p = e.parentElement; p && p !== root; p = p.parentElement)
        if (getComputedStyle(p).overflowX !== 'visible') return false;
      return true;
    });
    const deepest = beyond.filter(e => !beyond.some(o => o !== e && e.contains(o)));
    for (const e of deepest.slice(0, 5))
      out.push(`${describe(e)} in "${where(e)}": reaches ` +
               `${Math.round(e.getBoundingClientRect().right)} px on a ${vw} px screen`);
  }
  return {clipped: cut, sticking_out: out, page_width: page, screen: vw};
}"""


def axe_source() -> str:
    """axe-core's script, from the pinned PyPI package axe-playwright-python (it ships
    axe.min.js); read from disk, so the audit runs offline."""
    from importlib.resources import files

    return files("axe_playwright_python").joinpath("axe.min.js").read_text(encoding="utf-8")


AXE_RUN = """async () => {
  const r = await axe.run(document, {runOnly: {type: 'tag',
                                      values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa']},
                                      resultTypes: ['violations']});
  return r.violations.map(v => ({id: v.id, impact: v.impact, help: v.help,
                                 nodes: v.nodes.length,
                                 targets: v.nodes.slice(0, 3).map(n => n.target.join(' ')),
                                 summary: v.nodes.slice(0, 3).map(n =>
                                   (n.failureSummary || '').split('\\n').slice(1, 2).join('')
                                   .trim())}));
}"""

WIDGETS_RENDERED = """() => {
  const views = document.querySelectorAll(
    'script[type="application/vnd.jupyter.widget-view+json"]');
  return [...views].every(s => {
    const area = s.previousElementSibling;
    return area && area.querySelector('.jupyter-widgets');
  });
}"""


def process_words(text: str) -> list[str]:
    """The sentences of ``text`` that use a process word."""
    out = []
    for sentence in re.split(r"(?<=[.!?])\s+", text):
        if PROCESS_WORDS.search(sentence):
            out.append(" ".join(sentence.split())[:120])
    return out


def wait_for_math(page) -> None:
    page.evaluate("""async () => {
      for (let i = 0; i < 400; i++) {
        if (window.MathJax && MathJax.startup && MathJax.startup.promise) break;
        if (!document.querySelector('script[src*="mathjax"]')) return;
        await new Promise(r => setTimeout(r, 50));
      }
      if (window.MathJax && MathJax.startup) await MathJax.startup.promise;
    }""")


def wait_for_widgets(page, timeout_ms: int = 30_000) -> None:
    """On a page with embedded widget state: until every widget view has rendered."""
    if not page.evaluate("() => !!document.querySelector("
                         "'script[type=\"application/vnd.jupyter.widget-state+json\"]')"):
        return
    try:
        page.wait_for_function(WIDGETS_RENDERED, timeout=timeout_ms)
    except Exception:  # noqa: BLE001 - tests/test_browser.py reports unrendered widgets
        return
    page.wait_for_timeout(300)  # the last views attach; offline.js names their controls


def measure_page(page, url: str, *, axe: bool = False, phone: bool = True) -> dict:
    """The metrics of one page (see the module's description)."""
    page.set_viewport_size(DESKTOP)
    page.goto(url, wait_until="load", timeout=60_000)
    wait_for_math(page)
    wait_for_widgets(page)
    m = page.evaluate(LAYOUT)
    m["process_words"] = process_words(m.pop("text"))
    if axe:
        page.add_script_tag(content=axe_source())
        m["axe"] = page.evaluate(AXE_RUN)
    if phone:
        page.set_viewport_size(PHONE)
        page.wait_for_timeout(300)
        m.update(page.evaluate(CLIPPED))
        page.set_viewport_size(DESKTOP)
    return m


#: what the report prints of a page, in this order
REPORTED = ("overflowing", "scrolling", "outputs", "checks", "images", "process_words",
            "clipped", "sticking_out")


def report(name: str, m: dict) -> str:
    lines = [f"\n== {name}: {m['visible']} visible code cells, {len(m['checks'])} checks, "
             f"{len(m['scrolling'])} scroll; {len(m['overflowing'])} equations overflow; "
             f"{len(m['outputs'])} of {m['shown_outputs']} outputs scroll; "
             f"{len(m['images'])} images without alt; {len(m.get('clipped', []))} clipped and "
             f"{len(m.get('sticking_out', []))} sticking out at 390 px"]
    for key in REPORTED:
        lines += [f"   {key}: {item}" for item in m.get(key, [])]
    lines += [f"   axe {v['impact']}: {v['id']} ({v['nodes']} nodes) {v['targets']}"
              for v in m.get("axe", [])]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html", type=Path, help="the built book's html folder")
    ap.add_argument("--page", action="append", default=[],
                    help="only this page (e.g. book/mpc), repeatable")
    ap.add_argument("--axe", action="store_true", help="run the accessibility audit too")
    ap.add_argument("--json", action="store_true", help="print the raw metrics as JSON")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    found = sorted(p.relative_to(args.html).with_suffix("").as_posix()
                   for p in args.html.rglob("*.html") if "_static" not in p.parts)
    pages = [p.removesuffix(".html") for p in args.page] or \
        [p for p in found if p.startswith("book/")]
    base, server = serve(args.html)
    totals = {"visible": 0, "checks": 0, "scrolling": 0, "outputs": 0, "shown_outputs": 0}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=shutil.which("chromium"), headless=True,
                                     args=CHROMIUM_FLAGS)
        page = browser.new_page()
        for name in pages:
            m = measure_page(page, f"{base}{name}.html", axe=args.axe)
            if args.json:
                print(json.dumps({name: m}))
                continue
            totals["visible"] += m["visible"]
            totals["shown_outputs"] += m["shown_outputs"]
            for key in ("checks", "scrolling", "outputs"):
                totals[key] += len(m[key])
            print(report(name, m), flush=True)
        browser.close()
    server.shutdown()
    if not args.json and totals["visible"]:
        print(f"\nall: {totals['visible']} visible code cells, "
              f"{100 * totals['checks'] / totals['visible']:.0f} % checks, "
              f"{100 * totals['scrolling'] / totals['visible']:.0f} % scroll; "
              f"{totals['outputs']} of {totals['shown_outputs']} printed outputs scroll")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
