"""``python -m sphstudy`` is the ``sphstudy`` command (and the one a study's jobs run). A ``run``
goes to the warm server when $SPHSTUDY_SERVER names one that takes it (sphstudy.server)."""
import os
import sys

from .server import forward

status = forward(sys.argv[1:])
if status is None:
    from .cli import main

    status = main()
sys.stdout.flush()
sys.stderr.flush()
# Every file is closed and every output renamed into place by now; skipping the interpreter's
# teardown of numba, scipy and netCDF4 saves 0.1-0.2 s of each study job (benchmarks/job_overhead.py).
os._exit(status)
