"""TAL: the task-level assembly language compiler and command line."""
__version__ = "0.1.0"
