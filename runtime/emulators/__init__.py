"""The two devices emulated over ptys or loopback TCP, with byte timing and
fault injection, around a pluggable world (world.World). Start both with
cell.EmulatedCell, or from the command line with `tal emulate`.
"""
