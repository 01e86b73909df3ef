"""The tolerances of time and step arithmetic, defined once for every block and path."""

#: Two instants closer than this are the same instant: a push's edge, the end of a window, two
#: time grids. [s]
TIME_TOL = 1e-9
#: A ratio of steps (sub-steps in a step, sample instants in a step, a step over the base step)
#: within this relative distance of an integer is that integer. [1]
RATIO_TOL = 1e-9
