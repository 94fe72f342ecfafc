"""SPH itself: kernels, Laplacians (pair weights, the consistent one), the lattice and its ghost images, the neighbour search, the fast product."""
