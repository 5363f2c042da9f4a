"""The numba core: lattice, equation of state, ghosts, neighbours, right-hand side, RK4, run loop."""
