"""Robot I/O, one room per device, and the run loop that ties them together.

- opencr/: the OpenCR over DYNAMIXEL Protocol 2.0 (codec, control table, master, odometry)
- sensor_board/: the Arduino sensor board (framing, generated protocol, link)
- lds02/: the LDS-02 laser (packet decoder, revolution assembly, link)
- windsonic/: the WindSonic wired directly (line codec, link)

At the top: transport (the only module that imports `serial`), latest (the latest-value
link the three streaming devices share), safety (every way a search stops), sdnotify
(systemd), params (typed I/O settings), task (what the run needs of its site),
run_records (one folder per run), robot_backend (the loop's backend over the devices),
robot_run (one search on the robot) and commission (the devices checked, the MQ-3's
clean-air baseline for the site file, osl_lite/site.py). The robot's geometry is in
`osl_lite.robot_geometry`. The emulated robot lives in `osl_lite.emulator`, because it
drives the simulator; `osl_lite.hw` never imports `osl_lite.sim` (tests/test_imports.py).
"""
