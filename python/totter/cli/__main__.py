"""``python -m totter.cli``: the same as the ``totter`` command."""

from totter.cli.app import main

main()
