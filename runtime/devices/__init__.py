"""The cell's serial devices: the SIR-1 controller and the Astek FS6-120A.

Per device a pure protocol module (sir1_protocol, astek_protocol: encode,
parse, and the byte formats in their docstrings) and a pyserial driver (sir1,
astek) on serial_line; typed errors in errors; what comes from the robot model
in sir1_model. The emulators (runtime.emulators) speak the same protocol
modules.
"""
