"""``navexplain study``: run the paper's user study, simulate participants, export, analyse.

Subcommands::

    navexplain study serve [PROTOCOL] [--db FILE] [--host 127.0.0.1] [--port 8000] [--no-gif]
    navexplain study simulate --url URL --participants N [--concurrency C] [--seed S]
                              [--protocol P] [--profile FILE]
    navexplain study export --db FILE --csv OUT [--json]
    navexplain study analyze CSV [--json] [--plots DIR]

They need the ``study`` extra (``pip install 'navexplain[study]'``); each imports it only
when it runs, so the rest of the command line starts without it.
"""

from __future__ import annotations

import argparse
import json
import secrets
import socket
import sys
from pathlib import Path

from navexplain.planning import NavexplainError
from navexplain.sim.cli.arguments import positive_integer, seed

HELP = "the user study: serve it, simulate participants, export the data, analyse it"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The four subcommands and their arguments."""
    commands = parser.add_subparsers(dest="study_command", metavar="SUBCOMMAND", required=True,
                                     parser_class=type(parser))
    serve = commands.add_parser("serve", help="serve the study on a local web server")
    serve.add_argument("protocol", nargs="?", default="paper-study", metavar="PROTOCOL",
                       help="a protocol TOML file or a bundled protocol's name "
                            "(default: paper-study)")
    serve.add_argument("--db", default="study.sqlite", metavar="FILE",
                       help="the SQLite file of the answers (created when missing; "
                            "default: study.sqlite)")
    serve.add_argument("--host", default="127.0.0.1",
                       help="the address to listen on (default: 127.0.0.1, this machine "
                            "only; 0.0.0.0 serves the network)")
    serve.add_argument("--port", type=int, default=8000,
                       help="the port (default: 8000; 0 takes any free port)")
    serve.add_argument("--no-gif", action="store_true",
                       help="do not show the robot executing the final plan (no PyBullet)")
    serve.add_argument("--runs", metavar="DIR", default=None,
                       help="the folder of the final runs' GIFs (default: FILE's name "
                            "with -runs)")
    serve.set_defaults(study_handler=_serve)

    simulate = commands.add_parser("simulate", help="bot participants over HTTP (load test, "
                                                    "synthetic data)")
    simulate.add_argument("--url", required=True, help="the running server, e.g. "
                                                       "http://127.0.0.1:8000")
    simulate.add_argument("--participants", type=positive_integer, required=True, metavar="N")
    simulate.add_argument("--concurrency", type=positive_integer, default=4, metavar="C",
                          help="bots running at once (default: 4)")
    simulate.add_argument("--seed", type=seed, default=0, metavar="S",
                          help="the bots' seed (default: 0); bot i uses S and i")
    simulate.add_argument("--profile", metavar="FILE", default=None,
                          help="a TOML file overriding the bots' distributions (see "
                               "navexplain.sim.study.bots.BotProfile)")
    simulate.add_argument("--protocol", default="paper-study", metavar="PROTOCOL",
                          help="the server's protocol, which the bots know as the researcher "
                               "does (default: paper-study)")
    simulate.add_argument("--prefix", default="bot",
                          help="participant ids are PREFIX-S-i (default: bot)")
    simulate.add_argument("--json", action="store_true", help="print the result as JSON")
    simulate.set_defaults(study_handler=_simulate)

    export = commands.add_parser("export", help="the answers as CSV, and Table I")
    export.add_argument("--db", required=True, metavar="FILE", help="the study's SQLite file")
    export.add_argument("--csv", required=True, metavar="OUT", help="the CSV file to write")
    export.add_argument("--json", action="store_true", help="print Table I as JSON")
    export.set_defaults(study_handler=_export)

    analyze = commands.add_parser("analyze", help="the paper's statistics on an exported CSV")
    analyze.add_argument("csv", metavar="CSV", help="a file written by 'study export'")
    analyze.add_argument("--json", action="store_true", help="print the results as JSON")
    analyze.add_argument("--plots", metavar="DIR", default=None,
                         help="write the paper's two figures as PNG files into DIR")
    analyze.set_defaults(study_handler=_analyze)


def run(args: argparse.Namespace) -> int:
    """Run the chosen subcommand."""
    try:
        return args.study_handler(args)
    except ImportError as error:
        raise NavexplainError(f"the study needs its extra ({error.name} is missing): "
                              "pip install 'navexplain[study]'") from None


def _serve(args: argparse.Namespace) -> int:
    import uvicorn
    from navexplain.sim.study.app import StudyServer
    from navexplain.sim.study.database import StudyDatabase
    from navexplain.sim.study.gif_jobs import GifRenderer
    from navexplain.sim.study.protocol import load_protocol

    if not 0 <= args.port < 65536:
        raise NavexplainError(f"--port must be from 0 (any free port) to 65535, got {args.port}")
    protocol = load_protocol(args.protocol)
    listening = _listen(args.host, args.port)
    db_path = Path(args.db)
    if db_path.exists() and not db_path.is_file():
        raise NavexplainError(f"--db {db_path} is not a file")
    database = StudyDatabase(db_path, protocol.name, protocol.digest)
    if database.digest_on_creation != protocol.digest:
        print(f"navexplain study: warning: the protocol file has changed since {db_path} was "
              "made; earlier answers were given under the earlier version", file=sys.stderr)
    runs = Path(args.runs) if args.runs else db_path.with_name(db_path.stem + "-runs")
    renderer = None if args.no_gif or not protocol.gif else GifRenderer(args.protocol, runs)
    token = secrets.token_urlsafe(18)
    server = StudyServer(protocol, database, token, renderer)
    base = f"http://{args.host}:{listening.getsockname()[1]}"
    print(f"navexplain study: serving '{protocol.name}' ({len(protocol.instances)} instances) "
          f"from {db_path}", flush=True)
    print(f"participants: {base}/?participant=ID (or ?PROLIFIC_PID=ID)", flush=True)
    print(f"researcher: {base}/researcher?token={token}", flush=True)
    config = uvicorn.Config(server.app(), log_level="warning", access_log=False,
                            timeout_graceful_shutdown=5)
    try:
        uvicorn.Server(config).run(sockets=[listening])
    finally:
        if renderer is not None:
            renderer.close()
        database.close()
    return 0


def _listen(host: str, port: int) -> socket.socket:
    """A socket listening on ``host:port`` (before anything is printed or created).

    Raises:
        NavexplainError: when the address cannot be had (in use, or not this machine's).
    """
    try:
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        listening = socket.socket(family, socket.SOCK_STREAM)
        listening.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listening.bind((host, port))
        listening.listen(2048)
    except OSError as error:
        raise NavexplainError(f"cannot listen on {host}:{port}: {error.strerror}; pick another "
                              "--port (0 takes any free one) or --host") from None
    return listening


def _simulate(args: argparse.Namespace) -> int:
    from navexplain.sim.study.bots import BotProfile, simulate
    from navexplain.sim.study.protocol import load_protocol

    profile = BotProfile.load(args.profile) if args.profile else BotProfile()
    result = simulate(args.url, args.participants, args.concurrency, args.seed, profile,
                      args.prefix, load_protocol(args.protocol))
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{result['participants']} participants ({result['completed']} completed), "
              f"{result['requests']} requests, {result['acknowledged']} answers acknowledged, "
              f"{result['errors']} errors in {result['seconds']:.2f} s: "
              f"{result['pages_per_second']:.1f} pages/s, latency p50 "
              f"{1000 * result['latency_p50']:.1f} ms, p95 {1000 * result['latency_p95']:.1f} ms")
    return 0 if result["errors"] == 0 else 1


def _export(args: argparse.Namespace) -> int:
    from navexplain.sim.study.export import export_csv_text, table_one

    text = export_csv_text(args.db)
    out = Path(args.csv)
    partial = out.with_name(out.name + ".partial")
    try:
        partial.write_text(text, encoding="utf-8")
        partial.replace(out)
    except OSError as error:
        partial.unlink(missing_ok=True)
        raise NavexplainError(f"cannot write {out}: {error.strerror}") from None
    counts = table_one(args.db)
    rows = text.count("\n") - 1
    if args.json:
        print(json.dumps({"csv": str(out), "rows": rows, "table_one": counts}, indent=2))
        return 0
    print(f"wrote {rows} rows to {out}")
    print("initial preference choices (Table I):")
    for element, values in counts.items():
        listed = ", ".join(f"{value} {count}" for value, count in values.items()) or "none"
        print(f"  {element}: {listed}")
    return 0


def _analyze(args: argparse.Namespace) -> int:
    from navexplain.sim.study.analysis import analyze_csv, report_text, write_plots

    result = analyze_csv(args.csv)
    if args.plots:
        result["plots"] = [str(path) for path in write_plots(result, Path(args.plots))]
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        sys.stdout.write(report_text(result))
    return 0
