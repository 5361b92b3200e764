"""`log.csv` on resume: rows after the checkpoint's step go, and so does a row cut short."""

from kazakami.io.steplog import COLUMNS, StepLog, read_log


def _row(step):
    return {c: step if c == "step" else (0.5 if c == "time" else 0) for c in COLUMNS}


def test_resume_drops_later_rows_and_a_row_cut_short_by_a_kill(tmp_path):
    path = tmp_path / "log.csv"
    log = StepLog(path)
    for step in (1, 2, 3, 125):
        log.write(_row(step))
    log.close()
    text = path.read_text()
    path.write_text(text[: text.rindex("125") + 2])  # killed while writing row 125: "12"
    StepLog(path, resume_after_step=100).close()
    assert read_log(path)["step"] == [1, 2, 3]
    StepLog(path, resume_after_step=2).close()
    assert read_log(path)["step"] == [1, 2]
