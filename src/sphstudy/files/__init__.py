"""Case files: atomic, sealed netCDF."""
