"""Drawing figures leaves the process's matplotlib backend alone (notebooks keep theirs).

Each module draws on a :class:`matplotlib.figure.Figure`; none may call ``matplotlib.use`` or
load pyplot, whose import picks and locks a backend.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

SCRIPT = textwrap.dedent("""
    import sys
    from pathlib import Path

    import matplotlib
    import numpy as np

    out = Path(sys.argv[1])
    before = matplotlib.get_backend()

    from rasls import report
    from rasls.env.render import render_episode
    from rasls.evaluation.summary import plot_coverage
    from rasls.mapping.cells import FREE, UNKNOWN
    from rasls.mapping.grid import GridGeometry
    from rasls.training.curves import plot_learning_curve

    summary = {"m": {"coverage_per_step": [0.1, 0.5], "coverage_per_step_std": [0.0, 0.1]}}
    plot_coverage(summary, out / "coverage.png")
    history = [{"frames": 1, "episode_coverage": 0.2, "loss_qvalue": 1.0, "alpha": 0.5},
               {"frames": 2, "episode_coverage": 0.4, "loss_qvalue": 0.5, "alpha": 0.4}]
    plot_learning_curve(history, [], out / "curve.png")
    report.plot_fig7({"coverage": {"m": np.array([[0.1, 0.3], [0.2, 0.4]])},
                      "length": {"m": np.array([[9.0, 7.0], [8.0, 6.0]])}}, out / "fig7.png", 1)
    belief = np.full((40, 40), UNKNOWN, np.uint8)
    belief[10:30, 10:30] = FREE
    render_episode(belief, np.zeros_like(belief), GridGeometry(0.0, 0.0, 0.05, 40, 40),
                   np.array([[0.8, 0.8], [1.2, 1.0]]), np.array([[0.8, 0.8]]),
                   out / "episode.png")
    print(before, matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
""")


def test_drawing_keeps_the_backend_and_never_loads_pyplot(tmp_path: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "svg"}  # a backend none of the modules would pick
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    before, after, pyplot_loaded = done.stdout.split()
    assert before == after == "svg"
    assert pyplot_loaded == "False"
    for name in ("coverage.png", "curve.png", "fig7.png", "episode.png"):
        assert (tmp_path / name).read_bytes().startswith(b"\x89PNG")
