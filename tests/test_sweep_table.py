"""The rows of a sweep in Parquet (sim/sweep/table.py): parts that never replace one another,
and a consolidation that keeps one row per point. Made-up rows, no simulation."""

from __future__ import annotations

import pyarrow.parquet as pq

from twmm_wbc.sim.sweep import table
from twmm_wbc.sim.sweep.spec import parse_spec


def small_spec():
    return parse_spec({"base": "exp1", "axes": [{"path": "plant.payload",
                                                  "values": [0.0, 0.1, 0.2, 0.3]}]})  # fmt: skip


def row(point: int, status: str = "balanced", t_end: float = 1.0) -> dict:
    return {"point": point, "seed": 0, "plant.payload": 0.1 * point, "status": status,
            "t_end": t_end}  # fmt: skip


def test_two_writers_on_one_folder_never_write_over_each_others_parts(tmp_path):
    sch = table.schema(small_spec())
    first = table.RowWriter(tmp_path, sch)
    second = table.RowWriter(tmp_path, sch)  # both see no part: both would pick part 0
    assert first._next == second._next == 0
    first.add(row(0))
    first.flush()
    second.add(row(1))
    second.flush()
    first.add(row(2))
    first.flush()
    parts = sorted((tmp_path / "parts").glob("part-*.parquet"))
    assert [p.name for p in parts] == ["part-00000.parquet", "part-00001.parquet",
                                       "part-00002.parquet"]  # fmt: skip
    assert [pq.read_table(p).column("point").to_pylist() for p in parts] == [[0], [1], [2]]
    assert not list((tmp_path / "parts").glob(".*"))  # no staging file left
    assert table.done_points(tmp_path) == {0, 1, 2}


def test_a_duplicated_point_consolidates_to_one_row_the_first_written(tmp_path):
    sch = table.schema(small_spec())
    pq.write_table(table.to_table([row(0), row(1)], sch), tmp_path / table.ROWS)
    writer = table.RowWriter(tmp_path, sch)
    writer.add(row(2, t_end=2.0))
    writer.add(row(1, status="fallen"))  # point 1 again: a second run of it
    writer.flush()
    writer.add(row(3))
    writer.add(row(2, status="fallen", t_end=0.5))  # and point 2, in a later part
    writer.flush()
    assert len(table.read_rows(tmp_path)) == 4
    merged, duplicates = table.consolidate(tmp_path, sch)
    assert duplicates == [1, 2]
    rows = merged.to_pylist()
    assert [r["point"] for r in rows] == [0, 1, 2, 3]
    # the first row written of each point: point 1 from rows.parquet, point 2 from part 0
    assert [r["status"] for r in rows] == ["balanced"] * 4
    assert rows[2]["t_end"] == 2.0
    assert pq.read_table(tmp_path / table.ROWS).to_pylist() == rows
    assert not (tmp_path / "parts").exists()
    # consolidating again changes nothing and finds no duplicate
    again, duplicates = table.consolidate(tmp_path, sch)
    assert duplicates == [] and again.to_pylist() == rows


def test_parts_are_merged_in_the_order_they_were_written_past_part_99999(tmp_path):
    sch = table.schema(small_spec())
    parts = tmp_path / "parts"
    parts.mkdir()
    pq.write_table(table.to_table([row(0, t_end=9.0)], sch), parts / "part-99999.parquet")
    pq.write_table(table.to_table([row(0, t_end=1.0)], sch), parts / "part-100000.parquet")
    merged, duplicates = table.consolidate(tmp_path, sch)
    assert duplicates == [0] and merged.column("t_end").to_pylist() == [9.0]
