"""``shipcrane gains tune SPEC``: gains searched to hold every target under model error, validated on held-out draws.

    shipcrane gains tune SPEC [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume | --overwrite]

Every run goes through the sweep engine (``tuning.stages``), each stage in
its own sweep folder DIR/STAGE (design, refine-N, held-out); the result is
DIR/tune.md, DIR/tune.json and one gain file per payload in DIR/gains/,
which a scenario selects with ``gains: file``: never a default. Exit
codes: :data:`TUNE_EXIT_CODES`.
"""

from __future__ import annotations

import re
from pathlib import Path

from shipcrane_drake.cli.arguments import add_cluster_arguments, add_command, add_overwrite_argument, exit_codes, local_workers
from shipcrane_drake.cli.staged_outputs import check_staged_out, remove_staged_outputs
from shipcrane_drake.engine.cluster import open_client
from shipcrane_drake.tuning.spec import bundled_tunings, load_tune_spec
from shipcrane_drake.tuning.tune import GAINS_DIR, NO_FEASIBLE, REPORT_FILE, RESULT_FILE, run_tuning

EXIT_INTERRUPTED = 130
EXIT_NO_FEASIBLE = 3
TUNE_OUTPUTS = (RESULT_FILE, REPORT_FILE)
TUNE_STAGE_FOLDER = re.compile(r"(design|held-out|refine-[0-9]+)")

TUNE_EXIT_CODES = exit_codes(
    (0, "done: DIR/tune.md, tune.json and a gain file per payload in DIR/gains/ (held-out P in tune.md)"),
    (2, "bad input: a problem of the spec (its field and line named) or of the options, or a --out that holds "
        "files (without --resume or --overwrite)"),
    (3, "no candidate met every hard constraint (margin floor, actuator limits, estimator loop gain, runaway "
        "stops): DIR/tune.md lists each candidate and why; no gain file is written"),
    (130, "interrupted (Ctrl-C): every finished run is kept; --resume finishes the tuning"),
)


def add_tune_command(sub) -> None:
    tune = add_command(sub, "tune", "search gains that hold every target over model-error draws (through the sweep "
                                    "engine); validate on held-out draws; DIR/tune.md", TUNE_EXIT_CODES)
    tune.add_argument("spec", metavar="SPEC", help="a tuning spec (.yaml) or a bundled one's name "
                                                   f"({', '.join(sorted(bundled_tunings())) or 'none bundled'})")
    tune.add_argument("--out", metavar="DIR", help="output folder (default: out/tunings/NAME)")
    add_cluster_arguments(tune)
    tune.add_argument("--resume", action="store_true", help="finish the tuning in --out")
    add_overwrite_argument(tune, "an earlier tuning's outputs there (tune.md, tune.json, gains/ and the stage "
                                 "folders) are removed first, and only those (other files are kept)")
    tune.set_defaults(func=run_tune_command)


def remove_tuning_outputs(out_dir: Path) -> list[Path]:
    """An earlier tuning's outputs in ``out_dir``, and only those (tune.md, tune.json, gains/*.yaml, the stage
    folders' sweep files and records); folders left empty are removed."""
    return remove_staged_outputs(out_dir, TUNE_OUTPUTS, TUNE_STAGE_FOLDER, sub_folders=((GAINS_DIR, ("*.yaml",)),))


def run_tune_command(args) -> int:
    workers = local_workers(args)
    spec, path, data = load_tune_spec(args.spec)
    out_dir = Path(args.out or Path("out") / "tunings" / spec.name)
    check_staged_out(out_dir, args.resume, args.overwrite, "tuning")
    if args.overwrite:
        remove_tuning_outputs(out_dir)
    print(f"gains tune {spec.name}: {spec.gains.kind} over {len(spec.gains.parameters)} variable(s), "
          f"{spec.search.samples} + {spec.search.refine} candidate(s) on {spec.draws.search.samples} search draw(s), "
          f"validated on {spec.draws.held_out.samples} held-out draw(s); results in {out_dir}")
    try:
        with open_client(workers, args.scheduler) as client:
            document = run_tuning(spec, path, data, out_dir, client, resume=args.resume or args.overwrite,
                                  workers=workers)
    except KeyboardInterrupt:
        print(f"shipcrane: interrupted; `shipcrane gains tune {args.spec} --out {out_dir} --resume` finishes it")
        return EXIT_INTERRUPTED
    if document["outcome"] != "tuned":
        print(f"{NO_FEASIBLE}; see {out_dir / REPORT_FILE} (no gain file written)")
        return EXIT_NO_FEASIBLE
    best, held = document["best"], document["held_out"]
    line = (f"tuned: P(every target) {best['search']['holding']}/{best['search']['draws']} on the search draws, "
            f"{held['tuned']['holding']}/{held['tuned']['draws']} on the held-out draws")
    if held["base"] is not None:
        line += f" (base gains {held['base']['holding']}/{held['base']['draws']})"
    print(line)
    print(f"wrote {out_dir / REPORT_FILE} and " + ", ".join(str(out_dir / e["file"]) for e in document["gain_files"])
          + " (select one with `--set diagram.gains=file --set diagram.gain_file=FILE`; no default changes)")
    return 0
