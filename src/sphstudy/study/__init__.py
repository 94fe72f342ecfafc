"""The study: configs (read strictly), the table, the grid optimum and its refinement, the
analysis frames and the figures, a case file's report for `sphstudy info`."""
