"""``tlem inspect FILE [--json]``: what a gait file holds and what the plates say."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
import argparse
import json
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "inspect",
        help="summarise a gait file (markers, plates, stance phases, gaps)",
        description="Read a gait file (.c3d, .trc [+ _grf.mot], .mot/.sto, ExternalLoads "
        ".xml, .csv) and print its markers, rates, duration, force plates with "
        "their peak vertical force, stance phases and cycles per side, and gaps.",
    )
    p.add_argument("file", help="the gait file")
    p.add_argument(
        "--grf",
        help="ground-reaction .mot for a .trc (default: <stem>_grf.mot if present; refused for another kind of "
        "file, which carries its own or is one)",
    )
    p.add_argument(
        "--loads",
        help="ExternalLoads .xml mapping the .mot columns to feet (default: same stem); for a .trc, .mot or .sto",
    )
    p.add_argument("--vertical", help="the lab's up axis, e.g. z or +y (default: from the plates)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import warnings

    from tlem.io import prepare, read_trial
    from tlem.io.summary import describe
    from tlem.pipeline.settings import RunSettings

    run_defaults = RunSettings()  # the filters `tlem run` applies, so that both see the same stances and events
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        raw = read_trial(args.file, grf=args.grf, loads=args.loads)
        prepared = prepare(
            raw,
            vertical=args.vertical,
            cutoff={"markers": run_defaults.marker_cutoff_hz, "forces": run_defaults.force_cutoff_hz},
        )
    summary = describe(raw, prepared)
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    _print(summary)
    return 0


def _fmt(x) -> str:
    return "–" if x is None else f"{x:.3f}"


def _print(s: dict) -> None:
    w = sys.stdout.write
    w(f"files: {', '.join(s['files'])}\nduration: {s['duration_s']:.3f} s\n")
    m = s["markers"]
    if m:
        w(
            f"markers: {m['count']} at {m['rate_Hz']:g} Hz, {m['frames']} frames ({m['start_s']:.3f}–{m['end_s']:.3f} s), "
            f"{100 * m['missing_fraction']:.1f} % of samples missing\n  {' '.join(m['names'])}\n"
        )
    else:
        w("markers: none\n")
    if s["analog"]:
        w(f"analog: {s['analog']['channels']} channels at {s['analog']['rate_Hz']:g} Hz\n")
    w(f"plates: {len(s['plates'])}\n")
    for p in s["plates"]:
        kind = f"type {p['type']}, " if "type" in p else ""
        w(
            f"  {p['name']}: {kind}{p['rate_Hz']:g} Hz, peak vertical force {p['peak_vertical_force_N']:.1f} N"
            f"{', ' + p['side'] + ' foot (source)' if p['side'] else ''}\n"
        )
    w("stance phases:\n" if s["stances"] else "stance phases: none\n")
    for st in s["stances"]:
        a = ("" if st["start_observed"] else "≤") + _fmt(st["start_s"])
        b = ("" if st["end_observed"] else "≥") + _fmt(st["end_s"])
        w(f"  {st['side'] or 'unknown':>7} on {st['plate']}: {a}–{b} s, peak {st['peak_vertical_force_N']:.1f} N\n")
    for side in ("right", "left"):
        cyc = s["cycles"][side]
        if cyc:
            text = "; ".join(
                f"{c['start_s']:.3f}–{c['end_s']:.3f} s (foot off {_fmt(c['foot_off_s'])}, {c['source']})" for c in cyc
            )
        else:
            why = s["settings"].get("cycles", {}).get("none_because", {}).get(side)
            text = "none complete (needs two foot strikes of this foot" + (f"; {why})" if why else ")")
        w(f"cycles {side}: {text}\n")
    filled = [g for g in s["gaps"] if g["filled"]]
    open_ = [g for g in s["gaps"] if not g["filled"]]
    w(f"gaps: {len(filled)} filled by spline, {len(open_)} left missing\n")
    for g in open_:
        w(
            f"  {g['marker']}: {g['start_s']:.3f}–{g['end_s']:.3f} s ({g['frames']} frames{', at the edge' if g['at_edge'] else ''})\n"
        )
    if s["rotation_lab_to_model"]:
        w(
            f"lab → model rotation (rows): {s['rotation_lab_to_model']}  (vertical from "
            f"{s['settings'].get('vertical', {}).get('source', '?')})\n"
        )
    for msg in s["warnings"]:
        w(f"warning: {msg}\n")
