"""Robot I/O: the OpenCR over DYNAMIXEL Protocol 2.0, the sensor board, the WindSonic.

Pure codecs and models (bytes in, values out, no I/O): dynamixel, opencr, opencr_slave,
odometry, framing, sensor_protocol (generated), windsonic, safety. `transport` is the only
module that imports `serial`. Above it: dxl_master (transactions), sensor_board (the
sample stream), robot_backend (the loop's backend), robot_run (one search and every way
it stops), sdnotify (systemd), emulator (the robot on pseudo-terminals), bench_serial.
"""
