"""MkDocs hook: pages generated at build time from the code, so that they cannot drift.

* ``docs/cli.md`` holds the marker :data:`MARKER`; :func:`on_page_markdown` replaces it
  with :func:`cli_reference` of ``are_evo.cli.build_parser()``: every command and option
  the code has. The package is imported from this checkout (the directory above
  ``docs/``), the same sources mkdocstrings documents.
* ``docs/guide/howto.md`` holds :data:`EXAMPLES_MARKER`, replaced by
  :func:`examples_page`: each script of ``examples/`` with its docstring and its source.
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARKER = "<!-- cli-reference -->"
EXAMPLES_MARKER = "<!-- examples -->"
USAGE_WIDTH = 88


def subcommands(parser: argparse.ArgumentParser
                ) -> Iterator[tuple[argparse.ArgumentParser, str]]:
    """Every sub-command of ``parser``, depth first in the order they were added.

    Args:
        parser: an argument parser with (or without) sub-parsers.

    Returns:
        an iterator of (sub-parser, its one-line help) pairs; a sub-command's own
        sub-commands follow it.
    """
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help or "" for choice in action._choices_actions}
            for name, sub in action.choices.items():
                yield sub, helps.get(name, "")
                yield from subcommands(sub)


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = argparse.HelpFormatter(parser.prog, width=USAGE_WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def _help_text(action: argparse.Action, prog: str) -> str:
    """The action's help with ``%(default)s`` and the like filled in, as argparse does."""
    if not action.help:
        return ""
    params = {name: value for name, value in vars(action).items()
              if value is not argparse.SUPPRESS}
    if params.get("choices") is not None:
        params["choices"] = ", ".join(str(choice) for choice in params["choices"])
    params["prog"] = prog
    return action.help % params


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _option_rows(parser: argparse.ArgumentParser) -> list[str]:
    rows = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
            continue
        if action.help is argparse.SUPPRESS:
            continue
        if action.option_strings:
            name = ", ".join(action.option_strings)
            if action.nargs != 0:
                metavar = action.metavar or (
                    "{" + ",".join(map(str, action.choices)) + "}" if action.choices
                    else action.dest.upper())
                name += f" {metavar}"
            name = f"`{name}`"
        else:
            name = f"`{action.metavar or action.dest}`"
        if action.required and action.option_strings:
            name += " (required)"
        rows.append(f"| {name} | {_cell(_help_text(action, parser.prog))} |")
    return rows


def cli_reference(parser: argparse.ArgumentParser) -> str:
    """The Markdown reference of every sub-command of ``parser``.

    Args:
        parser: the top-level parser (``are_evo.cli.build_parser()``).

    Returns:
        one ``## <prog>`` section per sub-command: its one-line help, its description,
        its usage and a table of its arguments and options.
    """
    sections = []
    for sub, summary in subcommands(parser):
        lines = [f"## {sub.prog}", ""]
        if summary:
            lines += [f"*{summary.rstrip('.')}.*", ""]
        if sub.description:
            lines += [" ".join(sub.description.split()), ""]
        lines += ["```", _usage(sub), "```", ""]
        rows = _option_rows(sub)
        if rows:
            lines += ["| argument | meaning |", "|---|---|", *rows, ""]
        sections.append("\n".join(lines))
    return "\n".join(sections)


def are_parser() -> argparse.ArgumentParser:
    """The parser of ``are``, imported from this checkout.

    Returns:
        ``are_evo.cli.build_parser()``.
    """
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from are_evo.cli import build_parser

    return build_parser()


def examples_page(directory: Path = ROOT / "examples") -> str:
    """The Markdown of every example script: its docstring, then its source.

    Args:
        directory: the folder of the examples (``NN_name.py``, shown in name order).

    Returns:
        one ``## examples/NN_name.py`` section per script.

    Raises:
        ValueError: there is no example, or one has no module docstring.
    """
    scripts = sorted(directory.glob("[0-9]*.py"))
    if not scripts:
        raise ValueError(f"{directory}: no example scripts")
    sections = []
    for script in scripts:
        source = script.read_text(encoding="utf-8")
        doc = ast.get_docstring(ast.parse(source), clean=True)
        if not doc:
            raise ValueError(f"{script}: the example has no module docstring")
        title, _, body = doc.partition("\n")
        sections.append("\n".join([
            f"## {title.rstrip('.')}", "", f"`examples/{script.name}`", "", body.strip("\n"), "",
            "```python", source.rstrip(), "```", ""]))
    return "\n".join(sections)


def on_page_markdown(markdown: str, page, config, files) -> str:
    """MkDocs event: put the generated text into ``cli.md`` and ``guide/howto.md``.

    Raises:
        ValueError: a page lacks its marker (the generated text would silently vanish).
    """
    generated = {"cli.md": (MARKER, lambda: cli_reference(are_parser())),
                 "guide/howto.md": (EXAMPLES_MARKER, examples_page)}
    if page.file.src_uri not in generated:
        return markdown
    marker, render = generated[page.file.src_uri]
    if marker not in markdown:
        raise ValueError(f"docs/{page.file.src_uri}: the marker {marker} is missing")
    return markdown.replace(marker, render())
