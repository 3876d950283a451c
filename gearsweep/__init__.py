"""gearsweep: batch studies of nonlinear gear dynamics (bifurcation, Lyapunov exponents,
stochastic backlash) from YAML study files."""

__version__ = "0.1.0"
