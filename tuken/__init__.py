"""tuken: adaptive torque control of a diesel engine for transient test cycles.

A reproduction of T. Tuken's 1991 Iowa State dissertation and a toolkit for
what it does: continuous-time identification by Poisson moment functionals,
RST pole-zero placement, the EPA heavy-duty transient cycle and its
validation statistics, and a simulated engine-dynamometer test cell.
"""
__version__ = "0.1.0"
