"""The machine: plans, the cell model, robots, devices, emulators, simulation, control.

Nothing here imports the compiler package `tal`.
"""
