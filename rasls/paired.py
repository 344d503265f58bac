"""``python -m rasls.paired runs=[<evaluation>,...] [reference=frontier] [out=<dir>]``: every
method against a reference method, episode by episode, over one or several evaluations.

``runs`` are output folders of :mod:`rasls.evaluate` (or their ``episodes.csv`` files) that ran
the same scenes with the same seeds and settings: for instance one with the baselines and the
first policies, and another with a policy trained later. Their episodes are joined (an episode
that two of them hold must agree, and is counted once), and each method other than
``reference`` is compared with it on the episodes both ran (:mod:`rasls.evaluation.paired`):
success and mean time with their 95 % intervals over policies and episodes, and the paired
differences in time and success with theirs. A run written ``<dir>@<name>`` has its learned
method compared under ``name``: a probe's policy, evaluated as ``rasls``, beside (or, with
``reference=rasls``, against) the ``rasls`` seeds of another evaluation; ``<dir>@<name>/<policy>``
also labels its policy, so that one design's seeds, evaluated one at a time, join as the
policies of one method (``a@rasls_budget/seed0,b@rasls_budget/seed1``). Prints the table; with
``out``, also writes ``paired.md`` and ``paired.json`` there.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from rasls.config import require
from rasls.structured import EXIT_USAGE, command


@dataclass
class PairedArgs:
    """The keys of ``python -m rasls.paired``."""

    runs: list[str] = field(default_factory=list)
    """Evaluation folders of rasls.evaluate (or their episodes.csv files) to join; <dir>@<name>
    compares that evaluation's learned method under name, <dir>@<name>/<policy> also labels its
    policy."""
    reference: str = "frontier"
    """The method every other one is compared with."""
    out: str = ""
    """Folder for paired.md and paired.json (empty: print only)."""

    def __post_init__(self) -> None:
        require(len(self.runs) > 0, "PairedArgs", "runs",
                "must name at least one evaluation folder, as runs=[<dir>,...]", self.runs)


@command(PairedArgs, "rasls.paired", __doc__)
def main(args: PairedArgs) -> int:
    from rasls.evaluation.paired import (
        join_episodes,
        paired_comparison,
        paired_markdown,
        write_paired,
    )

    paths, variants = zip(*(run.rpartition("@")[::2] if "@" in run else (run, None)
                            for run in args.runs), strict=True)
    try:
        records = join_episodes(paths, variants)
        comparison = paired_comparison(records, args.reference)
    except ValueError as err:
        print(f"rasls.paired: {err}", file=sys.stderr)
        return EXIT_USAGE
    print(paired_markdown(comparison, args.reference), end="")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        table, data = write_paired(out, comparison, args.reference, runs=args.runs)
        print(f"wrote {table}, {data}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
