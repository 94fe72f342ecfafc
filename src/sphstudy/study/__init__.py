"""The study: configs, the table, the grid optimum and its refinement, figures."""
