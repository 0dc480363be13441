"""The ``faultgen`` command.

Exit codes (README.md, "A tour"): 0 success; 2 bad input (one line on stderr, no
traceback, nothing written); 1 anything else, with the error and where it
happened. ``--json`` prints one JSON document on stdout and nothing else there.
"""
from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

from .errors import InputError

#: The paper's Table 2, natural frequencies, Hz.
PAPER_TABLE2_HZ = (0.0, 89.0, 99.5, 171.0, 180.0, 386.0, 563.0, 720.0, 1290.0)


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as InputError (exit 2, one line)."""

    def error(self, message):
        raise InputError(f"{self.prog}: {message}")


def _print_json(doc) -> None:
    from .storage import dumps

    sys.stdout.write(dumps(doc, indent=2) + "\n")


def _load(args):
    from .recipe import load_recipe

    return load_recipe(args.recipe, getattr(args, "set", None) or None)


def _add_recipe(p, with_set=True):
    p.add_argument("recipe", help="recipe TOML file")
    if with_set:
        p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", default=[],
                       help="override a recipe value (TOML syntax; repeatable)")


# --------------------------------------------------------------------------- modes
def cmd_modes(args) -> int:
    from .model.system import build_system, natural_modes

    if args.count < 1:
        raise InputError(f"--count {args.count}: allowed an integer >= 1")
    recipe = _load(args)
    system = build_system(recipe)
    modes = natural_modes(system)
    count = min(args.count, len(modes.frequencies_hz))
    rows = [{"index": i + 1, "frequency_hz": float(modes.frequencies_hz[i]),
             "mesh_energy_fraction": float(modes.mesh_energy_fraction[i]),
             "description": modes.descriptions[i]} for i in range(count)]
    # the paper's Table 2 is shown beside the paper's machine only (its 26/157 pair)
    meshes = recipe.section("meshes")
    table2 = list(PAPER_TABLE2_HZ) if any(tuple(m["teeth"]) == (26, 157) for m in meshes.values()) else []
    if args.json:
        _print_json({"modes": rows, "paper_table2_hz": table2})
        return 0
    print(f"Natural frequencies of {recipe.source} (bearings linearised at the static equilibrium)")
    print(f"{'mode':>4}  {'f [Hz]':>9}  {'paper [Hz]' if table2 else '':>10}  {'mesh energy':>11}  description")
    for row in rows:
        i = row["index"]
        paper = f"{table2[i - 1]:10.1f}" if i <= len(table2) else " " * 10
        print(f"{i:4d}  {row['frequency_hz']:9.1f}  {paper}  {100 * row['mesh_energy_fraction']:10.2f}%  "
              f"{row['description']}")
    return 0


# --------------------------------------------------------------------------- frequencies
def cmd_frequencies(args) -> int:
    from .model.kinematics import fault_lines, machine_frequencies

    recipe = _load(args)
    doc = machine_frequencies(recipe)
    doc["fault_lines"] = fault_lines(recipe)
    if args.json:
        _print_json(doc)
        return 0
    print("shafts: " + ", ".join(f"{n} {abs(f):.4f} Hz" for n, f in doc["shafts_hz"].items()))
    if doc["mesh_hz"]:
        print(f"mesh Feng {doc['mesh_hz']:.2f} Hz (teeth {doc['teeth'][0]}/{doc['teeth'][1]})")
    print(f"{'bearing':>8}  {'designation':>11}  {'Z':>2}  {'shaft':>8}  {'FTF':>8}  {'BSF':>8}  {'BPFO':>8}  "
          f"{'BPFI':>8}  [Hz]")
    for name, b in doc["bearings"].items():
        print(f"{name:>8}  {b['designation'] or '-':>11}  {b['ball_count']:2d}  {b['shaft_hz']:8.4f}  "
              f"{b['cage_hz']:8.4f}  {b['ball_spin_hz']:8.4f}  {b['ball_pass_outer_hz']:8.4f}  "
              f"{b['ball_pass_inner_hz']:8.4f}")
    print("FTF = cage fc, BSF = ball spin fb (a ball defect strikes at 2 BSF), BPFO = Z fc, BPFI = Z (fi - fc)")
    fl = doc["fault_lines"]
    if fl["type"] != "none":
        print(f"fault {fl['type']} l={fl['order']} on {fl['bearing']}: radial fd {fl['defect_hz']['radial']}, "
              f"axial fd {fl['defect_hz']['axial']}, Feng +- fd {fl['mesh_sidebands_hz']}")
    e = recipe["operating.speed_reading_error_fraction"]
    if e:
        print(f"at the simulated speed; the features read them at the speed read for the run, "
              f"x (1 + {e:g}) (operating.speed_reading_error_fraction)")
    return 0


# --------------------------------------------------------------------------- simulate
def cmd_simulate(args) -> int:
    from .simulation import simulate

    recipe = _load(args)
    out = Path(args.out)
    if out.suffix != ".parquet":
        raise InputError(f"--out {args.out}: allowed a path ending in .parquet")
    if out.exists() and out.is_dir():
        raise InputError(f"--out {args.out}: is a directory; allowed a .parquet file path")
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=100, unit="%", desc="simulate", leave=False)

    def progress(frac):
        if bar is not None:
            bar.n = int(100 * frac)
            bar.refresh()

    signals = simulate(recipe, progress=progress)
    if bar is not None:
        bar.close()
    signals.to_parquet(out)
    info = signals.metadata["solver"]
    figures = []
    if args.plot:
        from .plots import run_figures

        figures = [str(p) for p in run_figures(signals, args.plot)]
    if args.json:
        _print_json({"out": str(out), "figures": figures, "n_samples": int(signals.n_samples),
                     "fs_hz": float(signals.fs_hz), "duration_s": signals.n_samples / signals.fs_hz,
                     "channels": list(signals.channels),
                     "real_time_factor": float(info["real_time_factor"]),
                     "newton_iterations_per_step": float(info["newton_iterations_per_step"])})
        return 0
    print(f"wrote {out} ({signals.n_samples} samples x {len(signals.channels)} channels at "
          f"{signals.fs_hz:g} Hz; real-time factor {info['real_time_factor']:.1f}, "
          f"{info['newton_iterations_per_step']:.2f} Newton iterations per step)")
    for path in figures:
        print(f"wrote {path}")
    return 0


# --------------------------------------------------------------------------- features
def cmd_features(args) -> int:
    from .features import extract_features, features_report
    from .signals import Signals

    path = Path(args.run)
    if not path.is_file():
        raise InputError(f"features: {args.run}: no such file")
    try:
        signals = Signals.from_parquet(path)
    except Exception as exc:  # pyarrow raises several types for a non-Parquet file
        raise InputError(f"features: {args.run}: not a faultgen run Parquet file ({exc.__class__.__name__})")
    feats = extract_features(signals)
    if args.json:
        _print_json(feats)
    else:
        print(features_report(feats, machine=signals.machine))
    return 0


# --------------------------------------------------------------------------- calibrate
def cmd_calibrate(args) -> int:
    from .calibrate import calibrate

    recipe = _load(args)
    try:
        targets = [float(x) for x in args.target_hz.split(",") if x.strip()]
    except ValueError:
        raise InputError(f"--target-hz {args.target_hz}: allowed comma-separated numbers in Hz")
    free = [k.strip() for k in args.free.split(",") if k.strip()]
    result = calibrate(recipe, targets, free, first_mode=args.first_mode, max_evaluations=args.max_evaluations)
    if args.json:
        _print_json(result)
    else:
        print(result["report"])
    return 0


# --------------------------------------------------------------------------- dataset, ml, reproduce
def cmd_generate(args) -> int:
    from .dataset import generate

    recipe = _load(args)
    summary = generate(recipe, args.out, jobs=args.jobs, backend=args.backend, scheduler=args.scheduler,
                       resume=args.resume, quiet=args.quiet)
    if args.json:
        _print_json({k: v for k, v in summary.items() if k != "report"})
        return 0
    print(summary["report"])
    return 0


def cmd_inspect(args) -> int:
    from .dataset import inspect_dataset

    info = inspect_dataset(args.dir)
    if args.json:
        _print_json({k: v for k, v in info.items() if k != "report"})
    else:
        print(info["report"])
    return 0


def cmd_train(args) -> int:
    from .ml import train

    result = train(args.dir, target=args.target, split=args.split, out=args.out, model=args.model,
                   channels=args.channel or None, importance=not args.no_importance,
                   feature_set=args.feature_set)
    if args.json:
        _print_json({k: v for k, v in result.items() if k != "report"})
    else:
        print(result["report"])
    return 0


def _parquet_out(value: str) -> Path:
    """``--out FILE.parquet`` checked before anything is computed."""
    out = Path(value)
    if out.suffix != ".parquet":
        raise InputError(f"--out {value}: allowed a path ending in .parquet")
    if out.exists() and out.is_dir():
        raise InputError(f"--out {value}: is a directory; allowed a .parquet file path")
    return out


def cmd_predict(args) -> int:
    from .ml import predict
    from .ml.prediction import predictions_table
    from .storage import write_parquet_atomic

    out = _parquet_out(args.out) if args.out else None
    result = predict(args.model_dir, args.input, fs_hz=args.fs_hz, speed_hz=args.input_speed_hz,
                     channels=args.channel, unit=args.unit, aggregate=args.aggregate)
    if out is not None:
        write_parquet_atomic(predictions_table(result), out)
        result["out"] = str(out)
    if args.json:
        _print_json({k: v for k, v in result.items() if k != "report"})
        return 0
    print(result["report"])
    if result["input_kind"] == "recordings" and result.get("accuracy") is not None:
        for name, m in [("all scored records", result), *result.get("subsets", {}).items()]:
            n = m.get("n", m.get("scored"))
            recall = ", ".join(f"{c} {r:.2f}" for c, r in m["per_class_recall"].items())
            print(f"{name} ({n}): accuracy {m['accuracy']:.3f}, macro-F1 {m['macro_f1']:.3f}; recall {recall}")
    if out is not None:
        print(f"wrote {out}")
    return 0


def cmd_recordings(args) -> int:
    from .recordings import import_cwru, import_mfpt
    from .storage import write_parquet_atomic

    out = _parquet_out(args.out)
    if args.action == "import-cwru":
        table, notes = import_cwru(args.dir, labels=args.labels, fs_hz=args.fs_hz)
    else:
        table, notes = import_mfpt(args.dir)
    write_parquet_atomic(table, out)
    if args.json:
        _print_json({"out": str(out), "records": table.num_rows, "notes": notes})
        return 0
    for note in notes:
        print(f"note: {note}")
    print(f"wrote {out} ({table.num_rows} recordings)")
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    if args.what != "paper":
        raise InputError(f"reproduce {args.what}: allowed 'paper'")
    result = reproduce(args.out, quick=args.quick, jobs=args.jobs, quiet=args.quiet)
    if args.json:
        statements = result["statements"]
        _print_json({"out": str(result["out"]), "readme": str(result["readme"]),
                     "statements_json": str(result["statements_json"]),
                     "figures": [str(p) for p in result["figures"]], "wall_time_s": result["wall_time_s"],
                     "statements": len(statements), "reproduced": sum(s.agrees for s in statements),
                     "not_reproduced": [s.id for s in statements if not s.agrees]})
        return 0
    print(result["report"])
    return 0


class _DeprecatedAlias(argparse.Action):
    """An old option name: stores into the new one's ``dest`` and warns on stderr."""

    def __init__(self, *args, new_name: str = "", **kwargs):
        self.new_name = new_name
        super().__init__(*args, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        sys.stderr.write(f"warning: {option_string} is deprecated; use {self.new_name}\n")
        setattr(namespace, self.dest, values)


# --------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="faultgen", description="Labelled vibration datasets from a finite-element "
                                                  "gear–bearing model with bearing waviness faults.")
    parser.add_argument("--version", action="version", version=f"faultgen {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("modes", help="natural frequencies, with the paper's Table 2 beside them")
    _add_recipe(p)
    p.add_argument("--count", type=int, default=12, help="number of modes (default 12)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("frequencies", help="characteristic frequencies of shafts, mesh and bearings "
                                                "(at the simulated speed)")
    _add_recipe(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_frequencies)

    p = sub.add_parser("simulate", help="simulate one run and write its signals")
    _add_recipe(p)
    p.add_argument("--out", required=True, metavar="RUN.parquet",
                   help="output FILE ending in .parquet (for simulate --out is a file; for generate, train "
                        "and reproduce it is a directory)")
    p.add_argument("--plot", metavar="DIR", help="also write figures into the directory DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary (file written, figures, samples, rate, solver statistics) and "
                        "nothing else on stdout")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("features", help="features of one run (spectral lines, envelope, sidebands, statistics)")
    p.add_argument("run", help="RUN.parquet written by faultgen simulate")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_features)

    p = sub.add_parser("calibrate", help="fit unstated parameters to target natural frequencies")
    _add_recipe(p)
    p.add_argument("--target-hz", required=True, help="comma-separated target frequencies, Hz")
    p.add_argument("--free", required=True, help="comma-separated recipe keys to fit")
    p.add_argument("--first-mode", type=int, default=2, help="mode index of the first target (default 2)")
    p.add_argument("--max-evaluations", type=int, default=400)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("generate", help="generate a labelled dataset")
    _add_recipe(p)
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output dataset DIRECTORY (created; for simulate --out is a file)")
    p.add_argument("--jobs", type=int, default=None, help="parallel workers (default: all cores)")
    p.add_argument("--backend", choices=["loky", "dask"], default="loky")
    p.add_argument("--scheduler", default=None, help="dask scheduler address (default: a LocalCluster)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary (directory, scenarios ok/failed, timings) and nothing else on stdout")
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("inspect", help="summary of a dataset")
    p.add_argument("dir")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_inspect)

    p = sub.add_parser("train", help="train and evaluate a baseline fault classifier (or a defect-size regressor)")
    p.add_argument("dir", help="dataset directory")
    p.add_argument("--target", default="fault_type",
                   choices=["fault_type", "fault_order", "fault_bearing", "fault_size_m"],
                   help="the class to predict (default fault_type), or fault_size_m: a regressor of the defect size, "
                        "m, trained on the faulty rows only (--model rf or hgb)")
    p.add_argument("--split", default="speed", metavar="SPLIT",
                   help="held-out rows: speed (interleaved speeds, default), group (operating groups), random, "
                        "extrapolate (the top third of the speed range), or domain:KEY (the top and the bottom "
                        "third of a sampled recipe key's draws, e.g. domain:sensors.DE.resonance_scale)")
    p.add_argument("--model", default="rf", choices=["rf", "hgb", "logreg", "envelope-rule"],
                   help="rf (default: the best held-out-speed learning curve, README \"Classifiers\"), hgb, logreg, "
                        "envelope-rule (the training-free expert rule, saved like a model)")
    p.add_argument("--features", default="diagnostic", choices=["diagnostic", "all"], dest="feature_set",
                   help="diagnostic: the dimensionless line-over-floor and statistics columns (default); all")
    p.add_argument("--out", default=None, metavar="MODEL_DIR",
                   help="model DIRECTORY (default DIR/models/<target>-<model>; for simulate --out is a file)")
    p.add_argument("--channel", action="append", default=[], metavar="CHANNEL",
                   help="train on the features of this channel only (repeatable), e.g. b1_ax_m_s2 for one "
                        "accelerometer")
    p.add_argument("--no-importance", action="store_true", help="skip the permutation importance")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("predict", help="predict faults with a trained model")
    p.add_argument("model_dir")
    p.add_argument("input", help="a run Parquet, a dataset directory, or a CSV/NumPy/Parquet file of samples")
    p.add_argument("--fs-hz", type=float, default=None, help="sampling rate of external samples, Hz")
    p.add_argument("--input-speed-hz", type=float, default=None, dest="input_speed_hz",
                   help="input shaft speed of external samples, Hz (the recipe's operating.input_speed_hz)")
    p.add_argument("--speed-hz", type=float, dest="input_speed_hz", action=_DeprecatedAlias,
                   new_name="--input-speed-hz", help=argparse.SUPPRESS)
    p.add_argument("--channel", action="append", default=[], metavar="COLUMN=CHANNEL",
                   help="map an input column to a faultgen channel, e.g. acc1=b1_ax_m_s2 (recordings map onto a "
                        "model's one acceleration channel by themselves)")
    p.add_argument("--aggregate", default="features", choices=["features", "vote"],
                   help="how a classifier combines the segments of a record: the class of their mean "
                        "features (default), or the majority vote of their classes")
    p.add_argument("--unit", default=None, choices=["g", "m_s2"],
                   help="unit of recordings in a CSV/NumPy file (default m_s2)")
    p.add_argument("--out", default=None, metavar="PRED.parquet",
                   help="also write the predictions, one row per record/scenario, to this Parquet FILE")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_predict)

    p = sub.add_parser("recordings", help="convert public real-recording downloads (.mat) to a recordings table")
    rsub = p.add_subparsers(dest="action", parser_class=_Parser, metavar="ACTION")
    rsub.required = True
    for action, what in (("import-cwru", "a directory of CWRU drive-end .mat files"),
                         ("import-mfpt", "a directory of MFPT .mat files (struct bearing)")):
        q = rsub.add_parser(action, help=f"read {what}")
        q.add_argument("dir", help="directory of .mat files (not searched recursively)")
        q.add_argument("--out", required=True, metavar="FILE.parquet", help="the recordings table to write")
        if action == "import-cwru":
            q.add_argument("--labels", default=None, metavar="CSV",
                           help="labels: file,fault_type,fault_size_m,fault_position,load (the .mat files hold "
                                "none; without it they stay empty)")
            q.add_argument("--fs-hz", type=float, default=12000.0,
                           help="sampling rate of the folder, Hz (default 12000; the files do not state it)")
        q.add_argument("--json", action="store_true")
        q.set_defaults(func=cmd_recordings)

    p = sub.add_parser("reproduce", help="reproduce the seed paper's results in a report")
    p.add_argument("what", help="'paper'")
    p.add_argument("--out", default="reports/paper", metavar="DIR",
                   help="report DIRECTORY: README.md, statements.json, figures (created; default reports/paper; "
                        "for simulate --out is a file)")
    p.add_argument("--quick", action="store_true", help="short runs (for tests)")
    p.add_argument("--jobs", type=int, default=None, help="parallel workers (default: all cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary (files written, statement counts, the ids not reproduced) and "
                        "nothing else on stdout")
    p.set_defaults(func=cmd_reproduce)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except InputError as exc:
        sys.stderr.write(f"error: {str(exc).splitlines()[0]}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    except SystemExit as exc:  # argparse --help / --version
        return int(exc.code or 0)
    except Exception as exc:  # noqa: BLE001 - the contract: exit 1 with the error and where
        tb = traceback.extract_tb(exc.__traceback__)
        where = f"{Path(tb[-1].filename).name}:{tb[-1].lineno} in {tb[-1].name}" if tb else "?"
        sys.stderr.write(f"error: {exc.__class__.__name__}: {exc} (at {where})\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
