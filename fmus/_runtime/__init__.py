"""Code that runs inside the FMUs only.

The build copies these modules, with plant/, motor/ and controller/, into one private package
per FMU (``resources/_acrobike_<Model>/``); their relative imports refer to that package.
They are not importable from the project itself, except ``outputs``, which needs nothing of it.
"""
