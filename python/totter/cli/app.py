"""The ``totter`` command: the commands, each in a module of its own, registered here.

evolve (``evolve.py``), experiment run / resume / list (``experiment.py``), report,
replay, bench, serve, play-in-browser and sprint: each module parses its options, calls
the domain below and prints what it did (with its progress display); this module only
names them, with their examples.

Every user error (bad flag value, unknown preset, arm or parameter, a bad store, a missing
gait file, ...) ends the command with one ``error: ...`` line on stderr and exit status 2,
no traceback: the group the commands run in is that boundary, once for all of them
(:class:`~totter.cli.errors.OneLineErrorGroup`). Human text goes to stderr;
machine-readable output (``--json``) is one JSON line at the end of stdout. Options keep
one name across commands (``--seconds``, ``--video``, ``--out`` a file, ``--dir`` a
folder); old names are hidden aliases for one release.
"""

from __future__ import annotations

import typer

from totter.cli.bench import bench
from totter.cli.common import epilog
from totter.cli.errors import OneLineErrorGroup
from totter.cli.evolve import evolve
from totter.cli.experiment import experiment_list, experiment_resume, experiment_run
from totter.cli.helpstyle import TotterCommand, TotterGroup
from totter.cli.play_in_browser import play_in_browser
from totter.cli.replay import replay
from totter.cli.report import report
from totter.cli.serve import serve
from totter.cli.sprint import sprint
from totter.cli.train_policy import train_policy

app = typer.Typer(
    name="totter",
    help="Evolve QWOP gaits with genetic algorithms on a native QWOP simulator.\n\n"
    "Every command writes its human text on stderr; --json ends stdout with one JSON line.",
    epilog=epilog(
        "totter evolve --representation keystroke --evaluations 1000 --out best.json",
        "totter replay best.json --video run.gif",
        "totter experiment run paper --dir runs/paper && totter report runs/paper",
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
    cls=OneLineErrorGroup,
)
experiment_app = typer.Typer(
    help="Run, resume and list studies (named arms x trials from TOML).",
    epilog=epilog(
        "totter experiment list paper",
        "totter experiment run paper --trials 5 --dir runs/paper",
        "totter experiment resume runs/paper",
    ),
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
    cls=TotterGroup,
)
app.add_typer(experiment_app, name="experiment")


app.command(
    cls=TotterCommand,
    epilog=epilog(
        "totter evolve --representation keystroke --evaluations 1000 --seed 7 --out best.json",
        "totter evolve --algorithm cellular --init random --population 25 --json",
        "totter evolve --config my-trial.toml --seed 3",
        "totter evolve --evaluator browser --init random --evaluations 200 --dir runs/web",
        "totter evolve --evaluator browser --page qwop --url URL --init random --dir runs/qwop",
        "totter evolve --representation bitmask-duration --start-from runs/sprint1/run.json "
        "--seconds 100",
    ),
)(evolve)

experiment_app.command(
    cls=TotterCommand,
    name="run",
    epilog=epilog(
        "totter experiment run paper",
        "totter experiment run paper --trials 2 --evaluations 200 --dir runs/quick",
        "totter experiment run my-study.toml --workers 4 --experiments 1,3",
        "totter experiment run paper --scheduler tcp://SCHEDULER-HOST:8786",
        "totter experiment run paper --scheduler local --workers 2",
    ),
)(experiment_run)

experiment_app.command(
    cls=TotterCommand,
    name="resume",
    epilog=epilog(
        "totter experiment resume runs/paper-20240101-120000",
        "totter experiment resume runs/quick --workers 1",
        "totter experiment resume runs/quick --scheduler tcp://SCHEDULER-HOST:8786",
    ),
)(experiment_resume)

experiment_app.command(
    cls=TotterCommand,
    name="list",
    epilog=epilog("totter experiment list", "totter experiment list paper"),
)(experiment_list)

app.command(
    cls=TotterCommand,
    epilog=epilog(
        "totter report runs/paper-20240101-120000",
        "totter report runs/quick --json",
        "totter report runs/quick --dir reports/quick",
    ),
)(report)

app.command(
    cls=TotterCommand,
    epilog=epilog(
        "totter replay best.json",
        "totter replay best.json --video run.gif --stride 2",
        "totter replay best.json --video run.mp4 --seconds 20 --json",
        "totter replay polished.json --ghost best-run.json --video race.gif",
    ),
)(replay)


app.command(
    cls=TotterCommand,
    epilog=epilog("totter bench", "totter bench --gaits 500 --evaluations 300 --json"),
)(bench)

app.command("serve", cls=TotterCommand)(serve)
app.command("play-in-browser", cls=TotterCommand)(play_in_browser)
app.command(
    "sprint",
    cls=TotterCommand,
    epilog=epilog(
        "totter sprint --seed 1 --minutes 10 --dir runs/sprint1",
        "totter sprint --method archive --seed 2 --updates 5000000 --dir runs/a2 --json",
        "totter sprint --dir runs/sprint1 --param width=64 --param lookaheads=8",
        "totter sprint --seed 1 --first --dir runs/first1",
        "totter sprint --method polish --start-from runs/sprint1/run.json --minutes 30 "
        "--dir runs/polish1",
        "totter replay runs/polish1/run.json --ghost runs/sprint1/run.json --video race.gif",
    ),
)(sprint)


app.command(
    "train-policy",
    cls=TotterCommand,
    epilog=epilog(
        "totter train-policy --minutes 60 --seed 1 --out policy.json",
        "totter train-policy --minutes 2 --hidden 32 --out tiny.json --dir runs/tiny",
        "python benchmarks/policies.py --policy policy.json --starts 200 --seed 5 --json",
        "totter replay policy.json --video policy.gif",
    ),
)(train_policy)


def main() -> None:
    """Entry point of the ``totter`` script."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
