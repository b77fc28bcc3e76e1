#!/usr/bin/env python3
"""Assembles the documentation site's pages from the repository, so the site says what the
README, docs/model.md and the code say and nothing else (tools/build-docs runs it, then
mkdocs):

  python3 tools/docs.py EMSOPT_BIN OUT_DIR      # OUT_DIR/mkdocs.yml and OUT_DIR/docs/*.md

- the README, cut at its `## ` headings into pages (Getting started is its opening and
  "Set up and run"); a link to a section of another page is rewritten to that page;
- docs/model.md (the model and the strategies), ARCHITECTURE.md, CHANGELOG.md;
- the scenario reference: every key with its default, as `emsopt scenario show` prints it
  for the bundled default scenario;
- the Python API from the package's docstrings and stubs (mkdocstrings, statically);
- the Rust API: a page linking the rustdoc that tools/build-docs builds beside the site.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# README section heading → (page file, title in the navigation).
PAGES = {
    "Commands": ("commands.md", "Commands"),
    "Cycle files": ("cycles.md", "Cycle files"),
    "Data files": ("data-files.md", "Data files"),
    "The scenario file": ("scenario.md", "The scenario file"),
    "Outputs": ("outputs.md", "Outputs"),
    "Figures and the report": ("figures.md", "Figures and the report"),
    "Sweeps": ("sweeps.md", "Sweeps"),
    "From Python": ("python.md", "Python"),
    "The controller on its own: C API": ("c-api.md", "C API"),
    "The controller as an FMU": ("fmu.md", "FMU"),
    "Speed and memory": ("speed.md", "Speed and memory"),
    "Limits": ("limits.md", "Limits"),
    "Robustness": ("robustness.md", "Robustness"),
    "Versions and packaging": ("packaging.md", "Versions and packaging"),
    "More": ("more.md", "More"),
}


def slug(title):
    """GitHub's anchor of a heading (what the README's own links use)."""
    s = title.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def split_readme(text):
    """(opening, [(title, body)]) at the `## ` headings outside code blocks."""
    parts, title, buf, fence = [], None, [], False
    opening = None
    for line in text.splitlines(keepends=True):
        if line.startswith("```"):
            fence = not fence
        if not fence and line.startswith("## "):
            if title is None:
                opening = "".join(buf)
            else:
                parts.append((title, "".join(buf)))
            title, buf = line[3:].strip(), []
            continue
        buf.append(line)
    parts.append((title, "".join(buf)))
    return opening, parts


def main():
    exe, top = sys.argv[1], sys.argv[2]
    out = os.path.join(top, "docs")
    os.makedirs(out, exist_ok=True)
    readme = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    opening, sections = split_readme(readme)
    titles = [t for t, _ in sections]
    unknown = [t for t in titles if t not in PAGES and t != "Set up and run"]
    if unknown:
        sys.exit(f"README sections without a page in tools/docs.py PAGES: {unknown}")
    # Where each README anchor lives now.
    anchor_page = {}
    for t, body in sections:
        page = "index.md" if t == "Set up and run" else PAGES[t][0]
        anchor_page[slug(t)] = page
        for h in re.findall(r"^#{3,6} (.+)$", body, flags=re.M):
            anchor_page[slug(h)] = page

    def links(md, here):
        def fix(m):
            label, target = m.group(1), m.group(2)
            if target.startswith("#"):
                page = anchor_page.get(target[1:])
                if page and page != here:
                    return f"[{label}]({page}{target})"
                return m.group(0)
            if re.match(r"^[a-z]+://", target):
                return m.group(0)
            path = target.split("#")[0]
            if path == "docs/model.md":
                return f"[{label}](model.md{target[len(path):]})"
            if path in ("ARCHITECTURE.md", "CHANGELOG.md"):
                return f"[{label}]({path.lower()}{target[len(path):]})"
            # A file of the repository: named, not linked (the site has no copy of it).
            return f"{label} (`{path}`)"
        return re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", fix, md)

    def write(name, text):
        with open(os.path.join(out, name), "w", encoding="utf-8") as f:
            f.write(text)

    setup = dict(sections)["Set up and run"]
    write("index.md", links(opening + "\n## Getting started\n" + setup, "index.md"))
    for t, body in sections:
        if t in PAGES:
            name, title = PAGES[t]
            write(name, links(f"# {t}\n{body}", name))
    model = open(os.path.join(ROOT, "docs", "model.md"), encoding="utf-8").read()
    write("model.md", links(model.replace("](../", "]("), "model.md"))
    for src in ("ARCHITECTURE.md", "CHANGELOG.md"):
        write(src.lower(), links(open(os.path.join(ROOT, src), encoding="utf-8").read(), src.lower()))
    shown = subprocess.run([exe, "scenario", "show"], capture_output=True, text=True, check=True).stdout
    write("scenario-reference.md",
          "# Scenario reference\n\nEvery key of a scenario file with its default: what "
          "`emsopt scenario show` prints for the bundled default scenario (a scenario file "
          "gives only the keys it changes; see [The scenario file](scenario.md)). Generated "
          "by `tools/docs.py` from the program, so it cannot differ from it.\n\n"
          f"```toml\n{shown}```\n")
    write("python-api.md",
          "# Python API\n\nFrom the package's docstrings (`crates/emsopt-py/python/emsopt`); "
          "see [Python](python.md) for a tour.\n\n"
          "::: emsopt\n    options:\n      members_order: source\n      show_submodules: false\n\n"
          "::: emsopt._native.Scenario\n")
    # Raw HTML: the rustdoc sits beside the site (tools/build-docs copies it), not among
    # the pages mkdocs checks.
    crates = [("emsopt_controller", "the <code>no_std</code> controller (plants at one step, "
               "Hamiltonians, searches, the λ-control laws)"),
              ("emsopt_core", "the model and methods (tables, vehicle, power net, shooting, DP, "
               "simulation)"),
              ("emsopt_io", "scenarios, data files, studies, sweeps, outputs"),
              ("emsopt_ffi", "the C ABI")]
    items = "\n".join(f'<li><a href="rustdoc/{c}/index.html"><code>{c}</code></a>: {what}</li>'
                      for c, what in crates)
    write("rust-api.md",
          "# Rust API\n\nThe crates' rustdoc, built with the site (`cargo doc --no-deps`, "
          f"warnings refused):\n\n<ul>\n{items}\n</ul>\n\n"
          "[ARCHITECTURE](architecture.md) is the map of the code.\n")
    nav = ["  - Getting started: index.md"]
    for t, (name, title) in PAGES.items():
        if t in titles:
            nav.append(f"  - {title}: {name}")
            if name == "scenario.md":
                nav.append("  - Scenario reference: scenario-reference.md")
            if name == "python.md":
                nav.append("  - Python API: python-api.md")
    nav += ["  - The model and strategies: model.md", "  - Rust API: rust-api.md",
            "  - Architecture: architecture.md", "  - Changelog: changelog.md"]
    python_src = os.path.join(ROOT, "crates", "emsopt-py", "python")
    with open(os.path.join(top, "mkdocs.yml"), "w", encoding="utf-8") as f:
        f.write(f"""site_name: emsopt
site_description: Optimal energy management of a car's 14 V power net
docs_dir: docs
use_directory_urls: false
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions: [tables, admonition, toc, pymdownx.superfences, pymdownx.highlight]
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [{python_src}]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
validation:
  links:
    not_found: warn
    anchors: warn
nav:
""" + "\n".join(nav) + "\n")


if __name__ == "__main__":
    main()
