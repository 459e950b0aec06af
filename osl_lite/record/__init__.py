"""Runs recorded as MCAP, served live to Foxglove, and replayed through the controller.

| module      | what                                                              |
|-------------|-------------------------------------------------------------------|
| topics.py   | every topic: name, schema, rate, what (docs/robot.md's table)     |
| frames.py   | a SensorFrame as JSON and back, exactly                           |
| steps.py    | the per-step message: the step log's columns                      |
| scene.py    | the arena, fans, source and trajectory as SceneUpdates            |
| recorder.py | the channels, the MCAP file and the live server; the robot's hook |
| sim.py      | the simulator's recorder: the plume and the true source besides   |
| reader.py   | a run.mcap read back (a cut one up to its last chunk)             |
| replay.py   | the recorded frames through a fresh controller, open loop         |
| address.py  | `--foxglove [HOST:]PORT`                                          |
| layout.py   | the Foxglove layout, docs/foxglove-layout.json                    |

foxglove-sdk (the `foxglove` extra) is imported by recorder.py, scene.py, sim.py and
layout.py only, and only the command-line's --record / --foxglove import them: the robot runs
without it. reader.py and replay.py need the `mcap` reader.
"""
