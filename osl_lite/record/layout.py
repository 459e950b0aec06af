"""The Foxglove layout of a run (docs/foxglove-layout.json), built with foxglove.layouts.

    3D (follows base_link): the scene, the trajectory, the laser, the maps
    camera: /camera/image with its boxes
    plots: MQ-3 and its threshold [counts]; wind speed [m/s]; downwind direction [deg]
    behaviour over time (state transitions of /osl/step.behaviour)

`python -m osl_lite.record.layout` writes the file; tests/test_record_docs.py checks it
is this module's output and names only recorded topics and step columns.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import foxglove.layouts as fl

from osl_lite.record import topics
from osl_lite.record.recorder import BASE

LAYOUT_FILE = Path(__file__).resolve().parents[2] / "docs" / "foxglove-layout.json"
THREE_D_TOPICS = (
    topics.SCENE,
    topics.TRAJECTORY,
    topics.LASER,
    topics.BAYES_MAP,
    topics.PLUME,
    topics.TRUE_SOURCE,
)


def _plot(title: str, *columns: str) -> fl.PlotPanel:
    series = [fl.PlotSeries(value=f"{topics.STEP}.{c}", label=c) for c in columns]
    return fl.PlotPanel(title=title, config=fl.PlotConfig(paths=series, show_legend=True))


def layout() -> fl.Layout:
    three_d = fl.ThreeDeePanel(
        title="arena",
        config=fl.ThreeDeeConfig(
            follow_tf=BASE,
            topics={t: fl.BaseRendererBaseSettings(visible=True) for t in THREE_D_TOPICS},
        ),
    )
    camera = fl.ImagePanel(
        title="camera",
        config=fl.ImageConfig(
            image_mode=fl.ImageModeConfig(
                image_topic=topics.IMAGE,
                annotations={topics.BOXES: fl.ImageAnnotationSettings(visible=True)},
            )
        ),
    )
    behaviour = fl.StateTransitionsPanel(
        title="behaviour",
        config=fl.StateTransitionsConfig(
            paths=[fl.StateTransitionsSeries(value=f"{topics.STEP}.behaviour", label="behaviour")]
        ),
    )
    plots = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(content=_plot("MQ-3 [counts]", "mq3_adc", "threshold_adc")),
            fl.SplitItem(content=_plot("wind speed [m/s]", "wind_speed_mps")),
            fl.SplitItem(content=_plot("downwind direction [deg]", "downwind_deg")),
            fl.SplitItem(content=behaviour),
        ],
    )
    left = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(proportion=2, content=three_d), fl.SplitItem(content=camera)],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[
                fl.SplitItem(proportion=3, content=left),
                fl.SplitItem(proportion=2, content=plots),
            ],
        )
    )


def layout_text() -> str:
    """The layout file's text: indented JSON, one trailing newline."""
    data: Any = json.loads(layout().to_json())
    return json.dumps(data, indent=2) + "\n"


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else LAYOUT_FILE
    target.write_text(layout_text())
    print(f"wrote {target}")
