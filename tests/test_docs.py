"""The documentation site builds with no warnings and covers the code.

One build of ``docs/`` exactly as the README says (``sphinx-build -W -b html``) into a
temporary directory: warnings are errors, the gallery and the code of every guide page run,
so a broken page, a stale example or a docstring Sphinx cannot render fails here like any
other test. Then the pages are held against the code: every name in ``lmicons.__all__`` has
its page with its example, every subcommand of the parser is in the CLI reference, every
gallery script produced its page and figures.
"""

from __future__ import annotations

import argparse
import html
import re
import subprocess
import sys
from pathlib import Path

import pytest

import lmicons
from lmicons.cli.commands import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SMART_QUOTES = str.maketrans({"\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"'})


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("html")
    doctrees = tmp_path_factory.mktemp("doctrees")
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(doctrees), str(DOCS), str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=1500)
    assert proc.returncode == 0, f"sphinx-build failed:\n{proc.stderr[-6000:]}"
    assert "WARNING" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr[-6000:]
    return out


def _text(path: Path) -> str:
    assert path.is_file(), f"missing page {path}"
    return path.read_text(encoding="utf-8")


def test_every_public_name_has_a_page_with_its_example(site: Path) -> None:
    index = _text(site / "api" / "index.html")
    for name in lmicons.__all__:
        page = _text(site / "api" / "generated" / f"lmicons.{name}.html")
        assert f'id="lmicons.{name}"' in page, name             # the object is documented
        assert f"generated/lmicons.{name}.html" in index, name  # and listed in the index
        doc = getattr(lmicons, name).__doc__ or ""
        text = " ".join(html.unescape(re.sub(r"<[^>]+>", " ", page)).split())
        text = text.translate(SMART_QUOTES)
        lead = re.split(r"[`:]", doc.strip().splitlines()[0])[0]  # the summary, up to markup
        words = " ".join(lead.split()[:6])
        assert words and words in text, f"{name}: docstring summary {words!r} not rendered"
        if "Examples" in doc:
            assert ">Examples<" in page and "&gt;&gt;&gt;" in page, f"{name}: example not rendered"


def test_cli_reference_has_every_subcommand_and_option(site: Path) -> None:
    page = _text(site / "cli.html")
    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert subparsers.choices, "the parser has no subcommands"
    seen: set[int] = set()
    for command, sub in subparsers.choices.items():
        if id(sub) in seen:         # an alias (the API's name): documented with its command
            assert command in page, command
            continue
        seen.add(id(sub))
        # a command with aliases is titled "max-h (max-certified-h)": the id starts the same
        assert f'id="lmicons-{command}' in page, command
        for action in sub._actions:
            for flag in action.option_strings:
                if flag.startswith("--") and flag not in ("--help", "--version"):
                    assert flag in page, f"{command} {flag} missing from the CLI reference"


def test_every_gallery_script_ran_and_drew(site: Path) -> None:
    scripts = sorted((DOCS / "examples").glob("plot_*.py"))
    assert len(scripts) >= 5
    gallery = _text(site / "auto_examples" / "index.html")
    for script in scripts:
        page = _text(site / "auto_examples" / f"{script.stem}.html")
        assert f"{script.stem}.html" in gallery, script.name
        assert "sphx-glr-script-out" in page, f"{script.name}: no output captured"
        assert (site / "_images" / f"sphx_glr_{script.stem}_001.png").is_file(), script.name


def test_guide_pages_are_in_the_site_and_executed(site: Path) -> None:
    guide = _text(site / "guide" / "index.html")
    pages = sorted((DOCS / "guide").glob("*.md"))
    assert len(pages) >= 10
    for md in pages:
        if md.stem == "index":
            continue
        assert f"{md.stem}.html" in guide, f"guide/{md.name} is not in the guide's toctree"
        page = _text(site / "guide" / f"{md.stem}.html")
        assert "{eval}" not in page and "lmicons-run" not in page, md.name
        source = md.read_text(encoding="utf-8")
        shown = source.count("```{lmicons-cli}") + source.count(":output: markdown")
        assert page.count("lmicons-output") + page.count("lmicons-generated") >= shown, md.name


#: what makes a browser fetch something while it renders a page: a src= / srcset= /
#: poster= / data= attribute, a <link href=> (stylesheets, fonts, icons), a CSS @import or
#: url(...); a plain <a href> to another site is a link to follow, not a load
_LOADS = re.compile(
    r"""<(?!a\b)[a-z][^>]*?\b(?:src|srcset|poster|data)\s*=\s*["']?\s*((?:https?:)?//[^"'\s>]+)"""
    r"""|<link\b[^>]*?\bhref\s*=\s*["']?\s*((?:https?:)?//[^"'\s>]+)"""
    r"""|@import\s+(?:url\(\s*)?["']?\s*((?:https?:)?//[^"')\s;]+)"""
    r"""|url\(\s*["']?\s*((?:https?:)?//[^"')\s]+)""",
    re.IGNORECASE)


def remote_loads(text: str) -> list[str]:
    """Every address of the network that a page or stylesheet would load."""
    return [next(g for g in m.groups() if g) for m in _LOADS.finditer(text)]


def test_the_remote_load_finder_finds_loads_and_not_links() -> None:
    page = ("<a href='https://example.org/x'>x</a> <img alt='' src=\"https://e.org/i.png\">"
            "<link rel=stylesheet href=//cdn.example.org/s.css><script src='_static/a.js'>"
            "<style>@import url('https://f.org/f.css'); b {background: url(http://e.org/b.png)}"
            "</style><script src = \"http://e.org/j.js\"></script>")
    assert remote_loads(page) == ["https://e.org/i.png", "//cdn.example.org/s.css",
                                  "https://f.org/f.css", "http://e.org/b.png",
                                  "http://e.org/j.js"]
    assert remote_loads("<a href='https://example.org'>x</a> <img src='../_images/x.png'>") == []


def test_the_site_loads_nothing_from_the_network(site: Path) -> None:
    """Offline, behind a firewall: every script, stylesheet, font and image of every page is
    in the built site (formulas included: MathJax is bundled, not loaded from a CDN)."""
    pages = sorted(site.rglob("*.html"))
    sheets = sorted(site.rglob("*.css"))
    assert len(pages) > 50 and sheets
    remote = {f"{p.relative_to(site)}: {url}" for p in pages + sheets
              for url in remote_loads(p.read_text(encoding="utf-8", errors="replace"))}
    assert not remote, "loaded from the network:\n" + "\n".join(sorted(remote)[:20])
    theory = _text(site / "guide" / "theory.html")      # a page with formulas
    script = re.search(r'<script[^>]+src="([^"]*mathjax[^"]*)"', theory)
    assert script, "no MathJax script on a page with formulas"
    assert (site / "guide" / script.group(1)).resolve().is_file(), script.group(1)


def test_design_chapter(site: Path) -> None:
    design = _text(site / "DESIGN.html")
    assert "Sector-bounded couplings" in design and "degree ladder" in design
    assert "Studies over many graph sets" in design


def test_readme_is_a_front_page_whose_links_and_quick_start_hold() -> None:
    """The README stays a front page (under ~10 KB), every relative link and image in it
    exists, and its test command is the one CI runs."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.encode()) < 11_000
    links = re.findall(r"\]\(([^)#\s]+)[^)]*\)", readme)
    assert len(links) > 10
    for target in links:
        if "://" not in target:
            assert (ROOT / target).exists(), f"README links to a missing {target}"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    command = "pip install -e '.[test]' && python -m pytest -q"
    assert command in readme and command in ci
    assert "pip install . && lmicons max-h directed-switching-pair" in readme
    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name in re.findall(r"(?:^|`|\$ |&& )lmicons ([a-z][a-z-]*)", readme, re.M):
        assert name in subparsers.choices, f"README runs an unknown command: lmicons {name}"
