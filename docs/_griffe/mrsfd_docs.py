"""A griffe extension for the mrsfd API reference (used by mkdocstrings, see mkdocs.yml).

It changes nothing in the package; it only shapes what the reference pages show:

* ``#:`` comments above a class attribute or dataclass field (the package's way of documenting
  fields) become that attribute's docstring, so the fields are described in the reference;
* docstrings cite these pages by path and section ("docs/theory/film.md §4"); each citation
  becomes a link to that page or section;
* prose after a numpy-style parameter list gets its own Notes section, Sphinx roles become code,
  and reStructuredText's ``::`` marker is dropped (the indented block is code in Markdown too).
"""

from __future__ import annotations

import functools
import re
from pathlib import Path
from typing import Any

import griffe
from markdown.extensions.toc import slugify

# The pages, docs/ of the repository.
_DOCS = Path(__file__).resolve().parents[1]

# A citation of these pages in a docstring: "docs/theory/film.md §4", "docs/validation.md".
_CITATION = re.compile(r"(?<![\w/.-])docs/(?P<page>[\w/-]+\.md)(?:\s*§\s*(?P<section>\d+))?")
# A heading of a page: its text, and its explicit id if it has one ("## 5. Nelder–Mead {#id}").
_HEADING = re.compile(r"^#{1,6}\s+(?P<title>.*?)\s*(?:\{#(?P<id>[\w-]+)\})?\s*$")


@functools.cache
def _anchors(page: str) -> dict[str | None, str]:
    """Section number (None: the page title) -> heading anchor of ``docs/<page>``."""
    anchors: dict[str | None, str] = {}
    try:
        lines = (_DOCS / page).read_text(encoding="utf-8").splitlines()
    except OSError:
        return anchors
    in_fence = False
    for line in lines:
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
        match = None if in_fence else _HEADING.match(line)
        if match is None:
            continue
        title = match.group("title")
        anchor = match.group("id") or slugify(title, "-")
        number = re.match(r"(\d+)\.\s", title)
        anchors.setdefault(number.group(1) if number else None, anchor)
    return anchors


def _link(match: re.Match[str]) -> str:
    """The citation as a link to its page or section (autorefs resolves the heading anchor).

    A page or section that does not exist is left as it is written (a test keeps them right).
    """
    anchor = _anchors(match.group("page")).get(match.group("section"))
    return f"[{match.group(0)}][{anchor}]" if anchor else match.group(0)


# A Sphinx role such as :class:`mrsfd.Interrupted`: shown as code (Markdown has no roles).
_ROLE = re.compile(r":(?:class|func|meth|attr|mod|exc|data|obj):`~?([^`]+)`")
# A numpy-style section header ("Parameters" over a line of dashes).
_SECTION_RULE = re.compile(r"^\s*-{3,}\s*$")
# The first line of a parameter entry: "name", "name : type", "a, b, c", "*args".
_PARAMETER = re.compile(r"^\*{0,2}[A-Za-z_]\w*(\s*,\s*\*{0,2}[A-Za-z_]\w*)*\s*(:.*)?$")


def _close_parameter_lists(lines: list[str]) -> list[str]:
    """Prose after the entries of a Parameters-like section gets its own Notes section.

    numpy style has no way back from a parameter list to prose; a paragraph there would be read
    as a parameter named after its first word.
    """
    out: list[str] = []
    in_list = False
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if _SECTION_RULE.match(nxt) and line.strip():
            in_list = line.strip() in ("Parameters", "Other Parameters", "Attributes")
        elif (
            in_list
            and line.strip()
            and not line.startswith((" ", "\t"))
            and not _SECTION_RULE.match(line)
            and not _PARAMETER.match(line.strip())
            and i > 0
            and not lines[i - 1].strip()
        ):
            out += ["Notes", "-----"]
            in_list = False
        out.append(line)
    return out


def cite_docs(text: str) -> str:
    """The docstring as Markdown, with its citations of these pages as links (not in code)."""
    out = []
    in_fence = False
    for line in _close_parameter_lists(text.splitlines()):
        stripped = line.strip()
        if stripped.startswith("```"):
            in_fence = not in_fence
        if stripped == "::" and not in_fence:
            continue  # reStructuredText's literal-block marker: the indented block follows
        code = in_fence or stripped.startswith((">>>", "..."))
        line = _ROLE.sub(r"`\1`", line)
        out.append(line if code else _CITATION.sub(_link, line))
    return "\n".join(out)


class MrsfdDocs(griffe.Extension):
    """Field comments as docstrings; citations of these pages as links."""

    def __init__(self) -> None:
        super().__init__()
        self._lines: dict[Path, list[str]] = {}

    def _source_lines(self, path: Path) -> list[str]:
        if path not in self._lines:
            try:
                self._lines[path] = path.read_text(encoding="utf-8").splitlines()
            except OSError:
                self._lines[path] = []
        return self._lines[path]

    def on_attribute_instance(self, *, attr: griffe.Attribute, **kwargs: Any) -> None:
        if attr.docstring is not None or attr.lineno is None:
            return
        filepath = attr.filepath
        if isinstance(filepath, list) or filepath is None:
            return
        lines = self._source_lines(Path(filepath))
        comment: list[str] = []
        index = attr.lineno - 2  # the line above the attribute, 0-based
        while 0 <= index < len(lines) and lines[index].strip().startswith("#:"):
            comment.insert(0, lines[index].strip()[2:].strip())
            index -= 1
        if comment:
            attr.docstring = griffe.Docstring(
                "\n".join(comment), lineno=index + 2, endlineno=attr.lineno - 1, parent=attr
            )

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        seen: set[int] = set()

        def visit(obj: griffe.Object) -> None:
            if id(obj) in seen:
                return
            seen.add(id(obj))
            if obj.docstring is not None:
                obj.docstring.value = cite_docs(obj.docstring.value)
            for member in obj.members.values():
                if not member.is_alias:
                    visit(member)  # type: ignore[arg-type]

        visit(pkg)
