"""How a plan is found: the grid program, the solver, the search's stages and
the evaluation of a plan on any grid, and the runner of independent solves
(docs/method.md §4)."""
