"""Integrators. One engine (fixed-step RK4 with located switching crossings), compiled once
per model by :mod:`gearsweep.solvers.codegen`; :mod:`gearsweep.solvers.point` is the Python
entry point for one parameter point."""
