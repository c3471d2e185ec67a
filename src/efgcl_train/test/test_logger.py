"""The training logger on its own: CSV rows, their resume, tensorboard scalars and the progress line."""

import csv

from efgcl_train.logger import CSV_FIELDS, TrainingLogger


def _row(iteration, success=0.5):
    row = {k: 0 for k in CSV_FIELDS}
    row.update(iteration=iteration, wall_s=12.3 * iteration, steps_per_s=4096.0, episodes=64, mean_return=1.5)
    row["success_rate"] = "" if success is None else success
    return row


def test_rows_resume_from_the_checkpoint_and_scalars_and_line_are_written(tmp_path, capsys):
    log = TrainingLogger(tmp_path, "jump/efgcl", verbose=True)
    log.open(0)
    for it in (1, 2, 3):
        log.log(_row(it), {"/reward/height": 0.25}, 0.5, 0.75, advanced=it == 2)
    log.close()
    line = capsys.readouterr().out.splitlines()[1]
    assert line.startswith("[jump/efgcl] it    2 |") and "success  0.50 (  64 ep)" in line and "alpha 0.75*" in line
    # a run killed after iteration 3 whose last checkpoint is iteration 2 resumes there: row 3 goes
    log = TrainingLogger(tmp_path, "jump/efgcl", verbose=False)
    log.open(2)
    log.log(_row(3, success=None), {}, None, 0.75, advanced=False)
    log.close()
    with open(tmp_path / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["iteration"] for r in rows] == ["1", "2", "3"] and rows[-1]["success_rate"] == ""
    assert capsys.readouterr().out == ""  # not verbose: no line
    assert len(list((tmp_path / "tb").glob("events.out.tfevents*"))) == 2


def test_without_a_folder_it_writes_no_file(tmp_path, capsys):
    log = TrainingLogger(None, "backflip/baseline", verbose=True)
    log.open(0)
    log.log(_row(1, success=None), {"/reward/x": 1.0}, None, 1.0, advanced=False)
    log.close()
    assert "success   -   (  64 ep)" in capsys.readouterr().out and not list(tmp_path.iterdir())
