"""Run `tal` in-process, as the console script would, and capture what it prints."""
from tal.cli import main


def run_cli(argv, capsys):
    """(exit code, stdout, stderr) of `tal ARGV`."""
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err
