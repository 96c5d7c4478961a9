"""``navexplain bench``: the performance benchmarks (a table, or ``--json``)."""

from __future__ import annotations

import argparse

HELP = "the performance benchmarks: planning (and peers), simulation"


def _sizes(text: str) -> tuple[int, ...]:
    """``"10,50,200"`` as ``(10, 50, 200)``; every size at least 3."""
    try:
        sizes = tuple(int(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated map sizes such as 10,50,200, got '{text}'") from None
    if not sizes or min(sizes) < 3:
        raise argparse.ArgumentTypeError(f"map sizes must be at least 3, got '{text}'")
    return sizes


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--sizes N,N,...] [--peers/--no-peers] [--peer-max-size N] [--sections S,S]``."""
    from navexplain.sim.bench import DEFAULT_SIZES, SECTIONS, BenchOptions

    parser.add_argument("--sizes", type=_sizes, default=DEFAULT_SIZES,
                        help="map sizes N of the N x N planning maps (default: "
                             f"{','.join(map(str, DEFAULT_SIZES))})")
    parser.add_argument("--peers", action=argparse.BooleanOptionalAction, default=True,
                        help="also run the peers stormpy and pymdptoolbox if installed "
                             "(pip install 'navexplain[bench]'; default: --peers)")
    peer_max_size = BenchOptions.peer_max_size
    parser.add_argument("--peer-max-size", type=int, default=peer_max_size, metavar="N",
                        help=f"largest N a peer runs on (default: {peer_max_size}, so a "
                             "default run stays within two minutes; 500 for the issue's "
                             "Storm comparison, some 20 s a case)")
    parser.add_argument("--sections", default=",".join(SECTIONS),
                        help=f"which sections to run (default: {','.join(SECTIONS)})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random maps")
    parser.add_argument("--repeat", type=int, default=None,
                        help="runs per measurement, the fastest reported (default: by size)")
    parser.add_argument("--json", action="store_true",
                        help="print a machine-readable JSON document instead of the table")


def run(args: argparse.Namespace) -> int:
    """Run the sections."""
    import difflib

    from navexplain.planning.errors import NavexplainError
    from navexplain.sim.bench import SECTIONS, BenchOptions, run_sections

    names = tuple(name.strip() for name in args.sections.split(",") if name.strip())
    for name in names:
        if name not in SECTIONS:
            close = difflib.get_close_matches(name, SECTIONS, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise NavexplainError(f"unknown bench section '{name}'; expected one of "
                                  f"{', '.join(SECTIONS)}{hint}")
    if args.repeat is not None and args.repeat < 1:
        raise NavexplainError(f"--repeat must be at least 1, got {args.repeat}")
    options = BenchOptions(sizes=args.sizes, peers=args.peers,
                           peer_max_size=args.peer_max_size, seed=args.seed,
                           repeat=args.repeat)
    from navexplain.sim.cli.progress import StderrProgress

    run_sections(names, options, args.json, progress=StderrProgress() if args.json else None)
    return 0
