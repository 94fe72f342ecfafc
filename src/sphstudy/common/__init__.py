"""What every layer uses: the parameters' declarations and CaseError, numba's cache folder, worker processes and threads, progress lines, versions."""
