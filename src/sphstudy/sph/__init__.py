"""SPH itself: kernels (their numpy and compiled forms), Laplacians (pair weights, the consistent
one and its moment test), the lattice and its ghost images, the neighbour search, the fast
product."""
