"""docs/robot.md's topic table is topics.TOPICS, and docs/foxglove-layout.json is
osl_lite/record/layout.py's output, naming only recorded topics and step columns."""

import json
import re

from emulator_harness import ROOT

from osl_lite.record import topics
from osl_lite.record.layout import LAYOUT_FILE, layout_text
from osl_lite.steplog import COLUMNS


def test_the_topic_table_in_docs_robot_md_is_the_recorders():
    text = (ROOT / "docs" / "robot.md").read_text()
    table = text.split("<!-- record-topics -->")[1].split("<!-- /record-topics -->")[0]
    rows = [line for line in table.strip().splitlines()[2:]]
    documented = []
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        documented.append((cells[0].strip("`"), cells[1].strip("`"), cells[2]))
    assert documented == [(t.name, t.schema, t.rate) for t in topics.TOPICS]


def _strings(node):
    if isinstance(node, dict):
        for key, value in node.items():
            yield key
            yield from _strings(value)
    elif isinstance(node, list):
        for value in node:
            yield from _strings(value)
    elif isinstance(node, str):
        yield node


def test_the_layout_file_is_the_generators_and_names_what_is_recorded():
    assert LAYOUT_FILE.read_text() == layout_text(), "python -m osl_lite.record.layout"
    names = {t.name for t in topics.TOPICS}
    paths = [s for s in _strings(json.loads(layout_text())) if s.startswith("/")]
    assert paths
    for path in paths:
        topic, _, field = path.partition(".")
        assert topic in names, path
        if topic == topics.STEP:
            assert field in COLUMNS, path
    panels = re.findall(r'"panelType": "(\w+)"', layout_text())
    assert sorted(panels) == ["Image", "Plot", "Plot", "Plot", "StateTransitions", "ThreeDee"]
