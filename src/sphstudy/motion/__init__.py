"""Material that moves: flows, neighbour lists of moving particles, their right-hand sides and
disorder; the grid schemes; remeshing and shifting."""
