"""tools/mean_table_error.py: the table of the jets' field against their formula."""

from __future__ import annotations

import re


def test_a_finer_table_is_nearer_the_formula(load_tool, capsys):
    tool = load_tool("mean_table_error")
    assert tool.main(["fusion-laminar-v3", "--subcells", "3,12"]) == 0
    out = capsys.readouterr().out
    rms = [float(v) for v in re.findall(r"error rms ([0-9.]+)", out)]
    assert len(rms) == 2 and 0.0 < rms[1] < rms[0]
    assert "n  12 (2.1 cm cells" in out


def test_it_refuses_what_it_cannot_measure_in_one_line(load_tool, capsys):
    tool = load_tool("mean_table_error")
    assert tool.main(["fusion-laminar-v9"]) == 2
    assert tool.main(["fusion-laminar-v1"]) == 2  # no meander
    assert tool.main(["fusion-laminar-v3", "--subcells", "0"]) == 2
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and all(line.startswith("mean_table_error: ") for line in lines)
