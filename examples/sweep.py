"""A small sweep: random scenes of the paper robot at two obstacle densities, into a folder of rows."""

import tempfile

from mobman_pin.sweep import SceneSpec, run_sweep, summary

if __name__ == "__main__":  # the workers are spawned processes: they import this file, and must not sweep again
    out = tempfile.mkdtemp(prefix="mobman-sweep-")  # a real study keeps its folder: a rerun skips the rows done
    result = run_sweep(scenes=4, out=out, spec=SceneSpec(duration=20.0), densities=(0.05, 0.15), workers=2)
    print(result.ran, "runs in", round(result.elapsed, 1), "s into", result.folder)
    print(summary(result.rows, by=("density",))[["density", "n", "converged"]].to_string(index=False))
