"""The ``sphstudy`` command: ``main`` is the installed entry point and what ``python -m sphstudy``
(the one a study's jobs run) runs.

Ctrl-C while the command starts (importing numba, scipy and the package takes about a second,
before ``cli.main`` handles it) ends it as ``cli.main`` would: one line, status 128 + SIGINT.
Hence the CLI is imported here, inside the handler, not by the entry point's own import. So is a
user's broken scene (``scenes.SceneEntryPointError``, raised while the scene registry is built on
import): one line, status 2, as bad input.
"""
import signal
import sys

# The class of a broken user's scene, by name: the module defining it (sphstudy.scenes) is the one
# whose import failed, so it cannot be imported again here to compare classes.
SCENE_ERROR = "sphstudy.scenes.SceneEntryPointError"


def main():
    """Run the command line (``cli.main``) on ``sys.argv``; its exit status."""
    try:
        from .cli import main as command_line

        return command_line()
    except KeyboardInterrupt:
        print("sphstudy: interrupted while starting; nothing written", file=sys.stderr)
        return 128 + signal.SIGINT
    except ImportError as error:
        if not _broken_scene(error):
            raise
        print(f"sphstudy: {error}", file=sys.stderr)
        return 2


def _broken_scene(error):
    """Whether ``error`` is a SceneEntryPointError (or of a subclass of it)."""
    return any(f"{cls.__module__}.{cls.__qualname__}" == SCENE_ERROR for cls in type(error).__mro__)


if __name__ == "__main__":
    sys.exit(main())
