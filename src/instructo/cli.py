"""The ``instructo`` command: ``instructo graph QUERY`` now; demo and serve join it later.

Only instructo's own errors are caught, and printed plainly with exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from instructo.errors import InstructoError


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 2
    try:
        return int(args.run(args) or 0)
    except InstructoError as exc:
        print(f"instructo: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="instructo", description="Program robot manipulators by instructions.")
    commands = parser.add_subparsers(metavar="COMMAND")

    graph = commands.add_parser(
        "graph",
        help="run a Cypher query on the knowledge graph and print the rows",
        description="Run a Cypher query on the knowledge graph (read-only unless --write).",
    )
    graph.add_argument("query", help='e.g. "MATCH (t:Tasked) RETURN t.seq, t.signature, t.status"')
    graph.add_argument("--param", action="append", default=[], metavar="NAME=JSON", help="a query parameter")
    graph.add_argument("--write", action="store_true", help="allow the query to change the graph")
    graph.add_argument("--json", action="store_true", help="print rows as JSON lines")
    _graph_location_arguments(graph)
    graph.set_defaults(run=_run_graph)
    return parser


def _graph_location_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data-dir", help="data folder of the embedded graph (default ./.instructo)")
    parser.add_argument("--graph", help="external graph URL, e.g. falkordb://host:6379/instructo")


def _run_graph(args: argparse.Namespace) -> int:
    from instructo.kg import open_store

    params = {}
    for item in args.param:
        name, sep, value = item.partition("=")
        if not sep:
            raise _usage(f"--param takes NAME=JSON, got {item!r}")
        try:
            params[name] = json.loads(value)
        except json.JSONDecodeError:
            params[name] = value  # a bare string
    with open_store(args.graph, data_dir=args.data_dir) as store:
        result = store.cypher(args.query, params, write=args.write)
    if args.json:
        for row in result.rows:
            print(json.dumps(dict(zip(result.columns, row, strict=False)), default=str))
    else:
        print(format_table(result.columns, result.rows))
    return 0


def format_table(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Rows as an aligned text table."""
    cells = [list(columns)] + [[_cell(v) for v in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    lines.append(f"({len(rows)} row{'s' if len(rows) != 1 else ''})")
    return "\n".join(lines)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict | list):
        return json.dumps(value, default=str)
    return str(value)


def _usage(message: str) -> InstructoError:
    from instructo.errors import ValidationError

    return ValidationError(message)


if __name__ == "__main__":
    sys.exit(main())
