"""The lessons' website in a real browser: every page of the built site opened in headless
Chromium (Debian's `chromium`, driven by Playwright), with, for each page,
  - no console error, no uncaught exception, no failed or refused request, nothing asked of a
    host other than the site's own;
  - every image loaded (naturalWidth > 0);
  - no raw TeX left in the text where mathematics should be rendered, and no MathJax error;
  - every internal link resolving to a page of the site, and to an element of that page when it
    names an anchor;
  - a page title.
It saves screenshots of a lesson page and an API page to site-screenshots/ (HRL_SITE_SCREENSHOTS
to put them elsewhere).

The site is the one in HRL_SITE_DIR when that is set (CI builds it once, then runs this file);
otherwise the test builds it with tools/build_site.py into build/site/ (fast mode, executed
notebooks cached there). Everything here skips when Chromium, Playwright or the docs extra is
missing, so `pip install -e ".[dev]" && pytest` passes without them. The last tests run the same
checks on a small hand-made site with one defect of each kind, and show each one caught.
"""

import functools
import http.server
import os
import re
import shutil
import sys
import threading
from pathlib import Path
from urllib.parse import unquote, urljoin, urlsplit

import pytest

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("HRL_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]

# TeX a reader should never see: a control word of the lessons' mathematics, or math delimiters
RAW_TEX = re.compile(
    r"\\(frac|sum|prod|mathrm|mathcal|mathbf|text|left|right|alpha|beta|gamma|sigma|theta|"
    r"epsilon|partial|odot|log|max|tanh|begin|end|langle|rangle|mid|cdot|leftarrow|nabla|"
    r"Delta|approx|qquad|quad|operatorname|sqrt|hat|tilde|infty|le|ge|in)(?![a-zA-Z])"
    r"|\\\(|\\\[|\$\$|(?<![\w$\\])\$(?=[^\s$])[^$\n]{1,200}?(?<=[^\s$\\])\$(?![\w$])")

# what the page tells about itself once its mathematics is typeset
PROBE = """async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  const imgs = Array.from(document.images);
  await Promise.all(imgs.map(img => {
    img.loading = 'eager';
    if (img.complete) return null;
    return new Promise(done => {
      img.addEventListener('load', done); img.addEventListener('error', done);
      setTimeout(done, 10000);
    });
  }));
  const skip = 'pre, code, script, style, textarea, mjx-container, .highlight, kbd, samp';
  const texts = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const el = n.parentElement;
    if (el && !el.closest(skip) && n.nodeValue.trim()) texts.push(n.nodeValue);
  }
  return {
    title: document.title.trim(),
    images: imgs.map(img => ({src: img.getAttribute('src'),
                              ok: img.complete && img.naturalWidth > 0})),
    links: Array.from(document.querySelectorAll('a[href]'), a => a.getAttribute('href')),
    ids: Array.from(document.querySelectorAll('[id]'), el => el.id).concat(
      Array.from(document.querySelectorAll('a[name]'), a => a.getAttribute('name'))),
    text: texts.join(' '),
    mathErrors: document.querySelectorAll('mjx-merror, [data-mjx-error]').length,
    mathRendered: document.querySelectorAll('mjx-container').length,
  };
}"""


def _need_browser():
    pytest.importorskip("playwright.sync_api", reason="the docs extra is not installed")
    if not Path(CHROMIUM).exists():
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium)")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def serve():
    """serve(folder) -> the http://127.0.0.1:PORT/ address of a local server of that folder."""
    servers = []

    def start(folder):
        handler = functools.partial(_Quiet, directory=str(folder))
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/"

    yield start
    for server in servers:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    _need_browser()
    from playwright.sync_api import sync_playwright
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        # a fresh profile folder: Playwright passes it to Chromium as --user-data-dir
        context = p.chromium.launch_persistent_context(
            str(profile), executable_path=CHROMIUM, args=CHROMIUM_FLAGS,
            viewport={"width": 1280, "height": 900})
        yield context
        context.close()


class Tab:
    """One browser tab that opens page after page, recording what goes wrong while each loads."""

    def __init__(self, browser, base):
        self.base, self.seen = base, []
        self.page = browser.new_page()
        self.page.on("console", lambda m: self.seen.append(f"console {m.type}: {m.text}")
                     if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.seen.append(f"uncaught exception: {e}"))
        # a request the browser cancels itself (the favicon still loading when the next page
        # is opened) is no defect; an image cancelled that way fails the image check instead
        self.page.on("requestfailed", lambda r: self.seen.append(f"request failed: {r.url}")
                     if r.failure != "net::ERR_ABORTED" else None)
        self.page.on("response", lambda r: self.seen.append(f"HTTP {r.status}: {r.url}")
                     if r.status >= 400 else None)
        self.page.on("request", self._request)

    def _request(self, r):
        if not r.url.startswith((self.base, "data:", "blob:", "about:")):
            self.seen.append(f"request outside the site: {r.url}")

    def open(self, url):
        """The probe's findings on url, and the problems seen while it loaded."""
        self.seen = []
        self.page.goto(url, wait_until="load")
        found = self.page.evaluate(PROBE)
        return found, list(self.seen)

    def close(self):
        self.page.close()


def visit(browser, url, base):
    """Open url in a new tab: (the tab, the probe's findings, the problems seen loading it)."""
    tab = Tab(browser, base)
    found, seen = tab.open(url)
    return tab, found, seen


def page_problems(found, problems):
    """Everything wrong with one page that can be told from the page alone."""
    out = list(problems)
    if not found["title"]:
        out.append("no page title")
    out += [f"image not loaded: {img['src']}" for img in found["images"] if not img["ok"]]
    raw = RAW_TEX.search(found["text"])
    if raw:
        at = raw.start()
        out.append(f"raw TeX in the text: ...{found['text'][max(0, at - 40):at + 40]!r}...")
    if found["mathErrors"]:
        out.append(f"{found['mathErrors']} MathJax error(s)")
    return out


def link_problems(site, pages, base):
    """Internal links that lead nowhere; pages maps each page's path in the site to its probe."""
    out = []
    for path, found in pages.items():
        url = urljoin(base, path)
        for href in found["links"]:
            target = urljoin(url, href)
            if not target.startswith(base):
                continue                      # a link off the site: not followed offline
            parts = urlsplit(target)
            rel = unquote(parts.path[len(urlsplit(base).path):])
            if rel == "" or rel.endswith("/"):
                rel += "index.html"
            if not (site / rel).is_file():
                out.append(f"{path}: link {href!r} -> {rel} does not exist")
                continue
            if parts.fragment and rel.endswith(".html"):
                ids = pages.get(rel, {}).get("ids")
                if ids is None:
                    out.append(f"{path}: link {href!r} -> {rel} was not checked")
                elif unquote(parts.fragment) not in ids:
                    out.append(f"{path}: link {href!r}: {rel} has no anchor #{parts.fragment}")
    return out


def check_site(browser, site, base, screenshots=None):
    """Every page of the site checked; returns (problems, probes by page)."""
    pages, problems = {}, []
    tab = Tab(browser, base)
    for html in sorted(site.rglob("*.html")):
        rel = html.relative_to(site).as_posix()
        found, seen = tab.open(urljoin(base, rel))
        pages[rel] = found
        problems += [f"{rel}: {p}" for p in page_problems(found, seen)]
        if screenshots and rel in screenshots:
            _screenshot(tab.page, screenshots[rel])
    tab.close()
    return problems + link_problems(site, pages, base), pages


def _screenshot(page, spec):
    path, selector = spec
    path.parent.mkdir(parents=True, exist_ok=True)
    if selector:
        page.locator(selector).first.scroll_into_view_if_needed()
        page.evaluate(f"document.querySelector({selector!r}).scrollIntoView({{block: 'start'}})")
    page.screenshot(path=str(path))


# ------------------------------------------------------------------------------ the real site

@pytest.fixture(scope="module")
def site():
    _need_browser()
    pytest.importorskip("sphinx", reason="the docs extra is not installed")
    pytest.importorskip("myst_nb", reason="the docs extra is not installed")
    pytest.importorskip("mathjax", reason="the docs extra is not installed")
    if os.environ.get("HRL_SITE_DIR"):
        folder = Path(os.environ["HRL_SITE_DIR"])
        assert (folder / "index.html").is_file(), f"HRL_SITE_DIR={folder} holds no index.html"
        return folder
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import build_site
    finally:
        sys.path.pop(0)
    assert build_site.main([]) == 0, "tools/build_site.py failed"
    return ROOT / "build" / "site" / "html"


def test_every_page_passes_the_browser_checks(site, browser, serve):
    shots = Path(os.environ.get("HRL_SITE_SCREENSHOTS", ROOT / "site-screenshots"))
    screenshots = {"notebooks/06_actor_critic_taxi.html": (shots / "lesson.png", "img"),
                   "api/rnn.html": (shots / "api.png",
                                    'dt[id="hrl_from_scratch.rnn.m3lstm_step.cell_update"]')}
    problems, pages = check_site(browser, site, serve(site), screenshots)
    assert not problems, f"{len(problems)} problem(s):\n" + "\n".join(problems[:80])
    lessons = [p for p in pages if p.startswith("notebooks/")]
    assert len(lessons) == 8, lessons
    for lesson in lessons:
        assert pages[lesson]["images"], f"{lesson} shows no figure"
    for shot, _ in screenshots.values():
        assert shot.is_file() and shot.stat().st_size > 10_000, shot


FOLDS = """() => Array.from(document.querySelectorAll('details'), d => ({
  summary: d.querySelector('summary') ? d.querySelector('summary').innerText : '',
  open: d.open,
  codeVisible: Array.from(d.querySelectorAll('pre'), p => p.checkVisibility()).some(Boolean),
}))"""


def test_every_solution_is_folded(site, browser, serve):
    import json

    base = serve(site)
    tab = Tab(browser, base)
    for path in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        calls = sum("".join(c["source"]).count("show_solution(")
                    for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code")
        tab.open(urljoin(base, f"notebooks/{path.stem}.html"))
        folds = [f for f in tab.page.evaluate(FOLDS) if f["summary"].startswith("Solution")]
        assert len(folds) == calls, (path.name, folds)
        assert not any(f["open"] or f["codeVisible"] for f in folds), (path.name, folds)
    tab.close()


def test_every_equation_is_rendered_and_links_to_its_code(site, browser, serve):
    from hrl_from_scratch.core.equations import ALGORITHM_1, EQUATIONS
    base = serve(site)
    tab, found, seen = visit(browser, urljoin(base, "equations.html"), base)
    tab.close()
    assert not page_problems(found, seen)
    assert found["mathRendered"] >= len(EQUATIONS) + len(ALGORITHM_1)
    for anchor in [f"eq-{e.number}" for e in EQUATIONS] + \
                  [f"algorithm-1-line-{a.line}" for a in ALGORITHM_1]:
        assert anchor in found["ids"], anchor
    sources = [h for h in found["links"] if h.startswith("_modules/")]
    functions = [h for h in found["links"] if h.startswith("api/") and "#hrl_from_scratch." in h]
    # one link of each kind per implementing function (Algorithm 1 line 19 lives in two)
    n_targets = sum(1 for e in EQUATIONS if e.target) + sum(len(a.targets) for a in ALGORITHM_1)
    assert len(sources) == n_targets
    assert len(functions) == n_targets


# ------------------------------------------------------------------------------ the checks fail

GOOD = """<!doctype html><html><head><title>Good</title><link rel="icon" href="data:,">
<script>window.MathJax = {tex: {inlineMath: [['\\\\(', '\\\\)']]}};</script>
<script src="tex-svg-full.js"></script></head>
<body><p id="top">The energy \\(E(v, h) = -v^\\top W h\\)</p><img src="dot.png">
<a href="bad.html">bad</a><a href="good.html#top">top</a><pre>$ pip install x</pre></body></html>"""

BAD = """<!doctype html><html><head><link rel="icon" href="data:,"></head><body>
<p>The energy $E(v, h) = -v W h$ left as typed, and \\frac{a}{b}.</p>
<img src="missing.png"><a href="nowhere.html">gone</a><a href="good.html#bottom">no anchor</a>
<script>console.error("broken");</script></body></html>"""

PNG_1x1 = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                        "1f15c4890000000d49444154789c6360f8cf000003010100c9fe92ef"
                        "0000000049454e44ae426082")


@pytest.fixture(scope="module")
def toy_site(tmp_path_factory):
    mathjax = pytest.importorskip("mathjax", reason="the docs extra is not installed")
    folder = tmp_path_factory.mktemp("toy_site")
    (folder / "good.html").write_text(GOOD)
    (folder / "bad.html").write_text(BAD)
    (folder / "dot.png").write_bytes(PNG_1x1)
    es5 = Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"
    shutil.copy2(es5 / "tex-svg-full.js", folder / "tex-svg-full.js")
    return folder


def test_a_good_page_passes(browser, toy_site, serve):
    base = serve(toy_site)
    tab, found, seen = visit(browser, urljoin(base, "good.html"), base)
    tab.close()
    assert page_problems(found, seen) == []
    assert found["mathRendered"] == 1


def test_each_defect_is_caught(browser, toy_site, serve):
    problems, _ = check_site(browser, toy_site, serve(toy_site))
    text = "\n".join(problems)
    assert all(p.startswith("bad.html") for p in problems), text
    for defect in ["console error: broken", "no page title", "image not loaded: missing.png",
                   "raw TeX in the text", "HTTP 404", "link 'nowhere.html'",
                   "has no anchor #bottom"]:
        assert defect in text, f"{defect!r} not caught:\n{text}"


def test_raw_tex_pattern():
    assert RAW_TEX.search(r"where \frac{1}{2} stays")
    assert RAW_TEX.search("the cost $x + y$ as typed")
    assert RAW_TEX.search(r"delimiters \( x \) left")
    assert not RAW_TEX.search("costs $5 and $6 each")
    assert not RAW_TEX.search("a plain sentence with a backslash \\ alone")
