"""Robot I/O: the OpenCR over DYNAMIXEL Protocol 2.0, the sensor board, the WindSonic.

Every module here is pure (bytes in, values out) except `transport`, the only one that
imports `serial`.
"""
