"""The ``sphstudy`` command: ``main`` is the installed entry point and what ``python -m sphstudy``
(the one a study's jobs run) runs.

Ctrl-C while the command starts (importing numba, scipy and the package takes about a second,
before ``cli.main`` handles it) ends it as ``cli.main`` would: one line, status 128 + SIGINT.
Hence the CLI is imported here, inside the handler, not by the entry point's own import. A user's
broken scene (``common.parameters.SceneEntryPointError``, raised while the scene registry is built
on import) is one line and status 2, as bad input.
"""
import signal
import sys


def main():
    """Run the command line (``cli.main``) on ``sys.argv``; its exit status."""
    try:
        from .cli import main as command_line

        return command_line()
    except KeyboardInterrupt:
        print("sphstudy: interrupted while starting; nothing written", file=sys.stderr)
        return 128 + signal.SIGINT
    except ImportError as error:
        from .common.parameters import SceneEntryPointError  # its module imported before the scenes

        if not isinstance(error, SceneEntryPointError):
            raise
        print(f"sphstudy: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
