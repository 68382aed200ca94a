"""agrilogic.eval.records.csv_text and the per-trial table on hostile files: a binary file, a UTF-16 export,
a NUL, a 200 KB cell and a non-integer target are each one InputError naming file:line (exit 2 from
'agrilogic report --table'), never a csv.Error or UnicodeDecodeError (exit 3)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.cli import main
from agrilogic.errors import InputError
from agrilogic.eval.records.csv_text import MAX_CELL_CHARS, read_rows
from agrilogic.eval.records.table import load_table

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
BROKEN = FIXTURES / "broken"
GOOD = FIXTURES / "good.csv"


def _with_first_cell(tmp_path: Path, value: str) -> Path:
    header, row, *_ = GOOD.read_text(encoding="utf-8").splitlines()
    cells = row.split(",")
    path = tmp_path / "t.csv"
    path.write_text(header + "\n" + ",".join([value, *cells[1:]]) + "\n", encoding="utf-8")
    return path


def test_rows_come_with_their_line_numbers() -> None:
    rows = list(read_rows(GOOD))
    assert [n for n, _ in rows] == [1, 2, 3, 4, 5]
    assert rows[4][1][-1] == 'unnecessary push, "quoted" note'


@pytest.mark.parametrize(("name", "where", "says"), [
    ("utf16.csv", "utf16.csv:1", "not UTF-8 text (byte 0xff) (a UTF-16 file? save it as UTF-8)"),
    ("binary.csv", "binary.csv:2", "not UTF-8 text (byte 0x80)"),
    ("nul_cell.csv", "nul_cell.csv:2", "cell 1 contains a NUL character"),
    ("bad_target.csv", "bad_target.csv:2:target_ref", "expected an object id (a 32-bit integer) or empty, got 'abc'"),
    ("big_target.csv", "big_target.csv:2:target_pred", "got '1180591620717411303424'"),
])
def test_hostile_tables_are_one_input_error(name: str, where: str, says: str) -> None:
    with pytest.raises(InputError) as info:
        load_table(BROKEN / name)
    message = info.value.one_line()
    assert message.startswith(str(BROKEN / where) + ": "), message
    assert says in message


def test_a_200kb_cell_is_malformed_csv(tmp_path: Path) -> None:
    with pytest.raises(InputError) as info:
        load_table(_with_first_cell(tmp_path, "x" * 200_000))
    assert info.value.where.endswith("t.csv:2") and "field larger than field limit" in info.value.problem


def test_cells_are_bounded_at_max_cell_chars(tmp_path: Path) -> None:
    assert load_table(_with_first_cell(tmp_path, "x" * MAX_CELL_CHARS))[0].trial_id == "x" * MAX_CELL_CHARS
    with pytest.raises(InputError, match=f"cell 1 is longer than {MAX_CELL_CHARS} characters"):
        load_table(_with_first_cell(tmp_path, "x" * (MAX_CELL_CHARS + 1)))


def test_target_ids_are_canonical_integers(tmp_path: Path) -> None:
    text = GOOD.read_text(encoding="utf-8").replace("a,harvest,harvest,true,true,3,3,",
                                                    "a,harvest,harvest,true,true, 03 ,-0,")
    path = tmp_path / "t.csv"
    path.write_text(text, encoding="utf-8")
    first = load_table(path)[0]
    assert (first.target_ref, first.target_pred) == ("3", "0")


@pytest.mark.parametrize("name", ["utf16.csv", "binary.csv", "nul_cell.csv", "bad_target.csv"])
def test_report_table_exits_2_with_one_line(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["report", "--table", str(BROKEN / name), "--out", str(tmp_path), "--no-plots"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("agrilogic: error: ")
