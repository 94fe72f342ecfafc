"""What every layer uses: the parameters' declarations and CaseError, numba's cache folder (and
the stored stability limits), worker processes and threads, signals, progress lines, versions."""
