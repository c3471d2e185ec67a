"""Studies on Ray: a tiny study (2 variants x 1 seed, 2 iterations) on a local Ray instance, resumable."""

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow

SPEC = """task: jump
out: {out}
iterations: 2
budget_s: 600
seeds: [0]
set: {{env.num_envs: 32, runner.num_steps_per_env: 8, runner.save_interval: 1}}
eval: {{every: 1, episodes: 8, final_episodes: 8, seed: 999, threshold: 0.8}}
variants:
  efgcl: {{set: {{method: efgcl}}}}
  baseline: {{set: {{method: baseline}}}}
"""


def _study(spec, *extra):
    return subprocess.run(
        [sys.executable, "-m", "efgcl_train.study", str(spec), "--runner", "ray", "--jobs", "2", *extra],
        capture_output=True,
        text=True,
        timeout=900,
    )


def test_ray_runs_a_tiny_study_and_resumes(tmp_path):
    out = tmp_path / "OUT"
    spec = tmp_path / "tiny.yaml"
    spec.write_text(SPEC.format(out=out))
    proc = _study(spec)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    for variant in ("efgcl", "baseline"):
        run = out / f"{variant}_s0"
        assert (run / "done.json").exists(), (run / "train.log").read_text()[-3000:]
        assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_1.pt", "model_2.pt", "model_latest.pt"]
        assert json.loads((run / "config.json").read_text())["method"] == variant
        # Ray's worker runs at nice 15; as root here, the run is put back at the study's priority, and says so
        assert "this run at the study's nice 0" in (run / "train.log").read_text()
    assert proc.stdout.count("submitted") == 2 and proc.stdout.count("finished") == 2
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["variants"]) == {"efgcl", "baseline"}
    assert list(out.glob("*.png"))
    # done runs are not submitted again; the report is rebuilt from the evaluation cache
    again = _study(spec)
    assert again.returncode == 0 and "submitted" not in again.stdout, again.stdout[-2000:]
