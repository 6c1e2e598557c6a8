"""Sphinx configuration: the Markdown pages of docs/ as the user guide (MyST) and the API
reference from the docstrings of the installed package (autodoc imports ``wheelflat_rs``, so the
compiled ``_core`` module's docstrings are read at run time).

Build: ``sphinx-build -W --keep-going -b html docs OUTDIR`` (as in scripts/test.sh).
"""

from __future__ import annotations

import wheelflat_rs

project = "wheelflat_rs"
author = "the wheelflat_rs authors"
copyright = "the wheelflat_rs authors"
release = wheelflat_rs.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "myst_parser",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]

myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_default_options = {"members": True, "show-inheritance": False}
napoleon_google_docstring = True
napoleon_numpy_docstring = True

html_theme = "alabaster"
html_title = f"wheelflat_rs {release}"


# -- the command line's help, rendered from the parser (``.. wheelflat-help::``) ----------------

from docutils import nodes  # noqa: E402
from sphinx.util.docutils import SphinxDirective  # noqa: E402


class WheelflatHelp(SphinxDirective):
    """The ``--help`` text of ``wheelflat`` and of each of its commands, as literal blocks, so
    that the page always shows the options (with their units) of the installed version."""

    def run(self) -> list[nodes.Node]:
        import argparse

        from wheelflat_rs.cli import build_parser

        top = build_parser()
        out: list[nodes.Node] = [nodes.literal_block(text=_help(top))]
        for action in top._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, parser in action.choices.items():
                    sec = nodes.section(ids=[f"wheelflat-{name}"])
                    sec += nodes.title(text=f"wheelflat {name}")
                    sec += nodes.literal_block(text=_help(parser))
                    out.append(sec)
        return out


def _help(parser) -> str:
    import os

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        return parser.format_help()
    finally:
        if old is None:
            os.environ.pop("COLUMNS")
        else:
            os.environ["COLUMNS"] = old


# -- links from the guide to Markdown files of the repository outside docs/ --------------------

from pathlib import Path  # noqa: E402

from sphinx import addnodes  # noqa: E402
from sphinx.transforms.post_transforms import SphinxPostTransform  # noqa: E402


class RepositoryLinks(SphinxPostTransform):
    """A link such as ``[README](../README.md)`` works on the repository's pages but names no
    page of this site: its text is kept, without the link, instead of a warning. A link to a
    Markdown file that exists nowhere still warns (it runs before MyST's resolver)."""

    default_priority = 8

    def run(self, **kwargs) -> None:
        src = Path(self.env.srcdir).resolve()
        for node in list(self.document.findall(addnodes.pending_xref)):
            if node.get("refdomain") != "doc" or node["reftarget"] in self.env.all_docs:
                continue
            target = Path(node["reftarget"] + ".md")
            if target.is_absolute() and target.is_file() and src not in target.resolve().parents:
                node.replace_self(node[0].deepcopy() if len(node) else nodes.Text(""))


def setup(app):
    app.add_directive("wheelflat-help", WheelflatHelp)
    app.add_post_transform(RepositoryLinks)
