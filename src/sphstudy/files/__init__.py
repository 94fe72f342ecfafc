"""Files: atomic, sealed netCDF case files, the checks of output paths, a case file's summary."""
